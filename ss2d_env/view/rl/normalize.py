"""Observation normalisation of saved view policies, as plain JSON (no pickle).

The training scripts train behind SB3's ``VecNormalize``; the running mean and variance of the
observation are written beside the policy ``X.zip`` as ``X.normalize.json`` so that a saved
policy acts on raw observations of ``SS2DVision-v0`` (:class:`ss2d_env.view.policies.SB3Policy`
applies them).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ...io.atomic import atomic_write_text

__all__ = ['normalizer_path', 'ObsNormalizer', 'save_normalizer']


def normalizer_path(policy_zip: str | Path) -> Path:
    """Where the normaliser of ``X.zip`` lives: ``X.normalize.json``."""
    return Path(policy_zip).with_suffix(".normalize.json")


class ObsNormalizer:
    """``clip((obs - mean) / sqrt(var + eps), -clip, clip)``, as VecNormalize does it."""

    def __init__(self, mean, var, clip_obs: float = 10.0, epsilon: float = 1e-8) -> None:
        self.mean = np.asarray(mean, dtype=np.float64)
        self.var = np.asarray(var, dtype=np.float64)
        if self.mean.shape != self.var.shape or self.mean.ndim != 1:
            raise ValueError(f"normaliser mean/var must be equal 1-D arrays, got {self.mean.shape}, {self.var.shape}")
        if not (np.isfinite(self.mean).all() and np.isfinite(self.var).all() and (self.var >= 0).all()):
            raise ValueError("normaliser mean/var must be finite, var >= 0")
        self.clip_obs, self.epsilon = float(clip_obs), float(epsilon)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Normalised float32 observation(s)."""
        z = (np.asarray(obs, dtype=np.float64) - self.mean) / np.sqrt(self.var + self.epsilon)
        return np.clip(z, -self.clip_obs, self.clip_obs).astype(np.float32)

    @classmethod
    def load(cls, path: str | Path) -> ObsNormalizer:
        """From a ``.normalize.json`` file; a clear error if it is missing or corrupt."""
        path = Path(path)
        try:
            d = json.loads(path.read_text())
            return cls(d["mean"], d["var"], d.get("clip_obs", 10.0), d.get("epsilon", 1e-8))
        except FileNotFoundError:
            raise
        except (json.JSONDecodeError, KeyError, TypeError) as exc:
            raise ValueError(f"{path}: corrupt observation normaliser ({exc})") from None


def save_normalizer(vec_normalize, path: str | Path) -> None:
    """Write a VecNormalize's observation statistics as JSON (atomically)."""
    rms = vec_normalize.obs_rms
    atomic_write_text(Path(path), json.dumps({"mean": rms.mean.tolist(), "var": rms.var.tolist(),
                                              "clip_obs": float(vec_normalize.clip_obs),
                                              "epsilon": float(vec_normalize.epsilon)}))
