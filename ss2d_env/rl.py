"""Pieces shared by the view-policy training scripts (experiments/train_view_*.py).

Observation normalisation: the scripts train behind SB3's ``VecNormalize``; the running mean
and variance of the observation are written beside the policy ``X.zip`` as ``X.normalize.json``
(plain numbers, no pickle), so that a saved policy acts on raw observations of ``SS2DVision-v0``
(``ss2d_env.policies.SB3Policy`` applies them).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .io.atomic import atomic_write_text

__all__ = ["ObsNormalizer", "save_normalizer", "normalizer_path", "env_kwargs", "SaveNormalizerOnBest",
           "fixed_seed_eval_callback", "new_run_dir", "learn_and_save", "FlatViewNeck"]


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


def env_kwargs(episode_cycles: int, neck_bins: int, estimator: str, *, ball_weight: float = 2.0,
               near_ball_sigma: float = 20.0) -> dict:
    """``gym.make`` keyword arguments of SS2DVision-v0 for the training scripts."""
    return {"config": {"match": {"max_cycles": episode_cycles}, "neck_bins": neck_bins, "estimator": estimator,
                       "ball_weight": ball_weight, "near_ball_sigma": near_ball_sigma}}


def SaveNormalizerOnBest(run: Path):  # noqa: N802  (a factory of an SB3 callback class instance)
    """An SB3 callback for EvalCallback(callback_on_new_best=...): saves the best model's normaliser."""
    from stable_baselines3.common.callbacks import BaseCallback

    class _Save(BaseCallback):
        def _on_step(self) -> bool:
            vn = self.model.get_vec_normalize_env()
            if vn is not None:
                save_normalizer(vn, normalizer_path(run / "best_model.zip"))
            return True

    return _Save()


def fixed_seed_eval_callback(eval_env, seed: int, **kwargs):
    """An SB3 EvalCallback that replays the same held-out games (``seed``) at every evaluation.

    SB3's own callback resets the eval env without a seed, so each evaluation would score other
    games and the "best" model would be the luckiest draw, not the best policy.
    """
    from stable_baselines3.common.callbacks import EvalCallback

    class _FixedSeedEval(EvalCallback):
        def _on_step(self) -> bool:
            if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
                self.eval_env.seed(seed)
            return super()._on_step()

    return _FixedSeedEval(eval_env, **kwargs)


def new_run_dir(out: str | Path, algo: str, seed: int, args) -> Path:
    """``OUT/SS2DVision-v0__<algo>__<seed>__<time>`` with ``args.json`` (CleanRL's run naming)."""
    import dataclasses
    import time

    run = Path(out) / f"SS2DVision-v0__{algo}__{seed}__{int(time.time())}"
    run.mkdir(parents=True, exist_ok=True)
    atomic_write_text(run / "args.json", json.dumps(dataclasses.asdict(args), indent=1))
    return run


def learn_and_save(model, run: Path, eval_env, *, eval_seed: int, eval_freq: int, eval_episodes: int,
                   total_timesteps: int, progress: bool) -> dict:
    """Train with CSV (+TensorBoard if installed) logs and fixed-seed evaluations; save the policies.

    Writes ``best_model.zip`` (+ normaliser) at each new best evaluation, ``final_model.zip``
    (+ normaliser) at the end, ``eval/evaluations.npz`` and ``result.json`` (wall time, steps,
    best mean evaluation reward = minus the summed weighted error of an episode).
    """
    import time

    from stable_baselines3.common.logger import configure

    formats = ["csv"]
    try:
        import tensorboard  # noqa: F401

        formats.append("tensorboard")
    except ImportError:
        pass
    model.set_logger(configure(str(run / "logs"), formats))
    callback = fixed_seed_eval_callback(eval_env, eval_seed, best_model_save_path=str(run),
                                        log_path=str(run / "eval"), eval_freq=max(1, eval_freq // model.n_envs),
                                        n_eval_episodes=eval_episodes, deterministic=True,
                                        callback_on_new_best=SaveNormalizerOnBest(run), verbose=0)
    t0 = time.time()
    model.learn(total_timesteps=total_timesteps, callback=callback, progress_bar=progress)
    model.save(run / "final_model")
    vn = model.get_vec_normalize_env()
    if vn is not None:
        save_normalizer(vn, normalizer_path(run / "final_model.zip"))
    result = {"wall_s": time.time() - t0, "timesteps": int(model.num_timesteps),
              "best_mean_reward": float(callback.best_mean_reward)}
    atomic_write_text(run / "result.json", json.dumps(result, indent=1))
    return result


def FlatViewNeck(env):  # noqa: N802  (a wrapper factory: gymnasium is imported lazily)
    """Wrap a ``MultiDiscrete([3, N])`` SS2DVision-v0 as ``Discrete(3 N)`` (DQN needs one Discrete).

    Action ``a`` means width ``a // N`` and neck bin ``a % N``.
    """
    import gymnasium as gym

    class _Flat(gym.ActionWrapper):
        def __init__(self, env):
            super().__init__(env)
            nvec = getattr(env.action_space, "nvec", ())
            if len(nvec) != 2 or nvec[0] != 3:
                raise ValueError(f"FlatViewNeck needs MultiDiscrete([3, N]), got {env.action_space}")
            self.n_neck = int(nvec[1])
            self.action_space = gym.spaces.Discrete(3 * self.n_neck)

        def action(self, action):
            return np.array(divmod(int(action), self.n_neck), dtype=np.int64)

    return _Flat(env)
