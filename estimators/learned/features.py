"""CYRUS's inputs and targets, in the observer's own frame (no torch here).

Per object (ball, teammates 1..11, opponents 1..11 — teammates first, so one model serves both
sides): ``[x/52.5, y/34, pos_count/30, vx/3, vy/3, vel_count/30, body/180deg, body_count/30]``.
The own frame mirrors the right team's world (``x, y -> -x, -y``, body + 180 deg) so that every
observer attacks +x. Counts are clipped at 30 (librcsc forgets at 30); never-seen objects have
zeros for position/velocity/body and counts at 30/30.
"""

from __future__ import annotations

import numpy as np

from ss2d_env.core.constants import own_order as _own_order

from ..base import COUNT_MAX, Observation

__all__ = ["N_FEATURES", "SCALE", "own_order", "features", "features_from_replay", "targets_from_truth",
           "to_world"]

N_FEATURES = 8
SCALE = np.array([52.5, 34.0])  # [m] position normalisation (half pitch)
_LEFT = np.asarray(_own_order(1))
_RIGHT = np.asarray(_own_order(12))


def own_order(observer: int) -> np.ndarray:
    """Object permutation to the own order (ball, teammates, opponents) for an observer 1..22."""
    return _LEFT if observer <= 11 else _RIGHT


def _sign(observer: int) -> float:
    return 1.0 if observer <= 11 else -1.0


def features_from_replay(pos, vel, body, counts, observer: int) -> np.ndarray:
    """(..., 23, 8) float32 inputs from tracker arrays (..., 23, 2) / (..., 4, 23) in world order."""
    order = own_order(observer)
    s = _sign(observer)
    pc = np.minimum(counts[..., 0, :], 30)
    vc = np.minimum(counts[..., 2, :], 30)
    bc = np.minimum(counts[..., 3, :], 30)
    known = counts[..., 0, :] < COUNT_MAX
    vknown = counts[..., 2, :] < COUNT_MAX
    bknown = counts[..., 3, :] < COUNT_MAX
    x = np.where(known, pos[..., 0] * s, 0.0) / SCALE[0]
    y = np.where(known, pos[..., 1] * s, 0.0) / SCALE[1]
    vx = np.where(vknown, vel[..., 0] * s, 0.0) / 3.0
    vy = np.where(vknown, vel[..., 1] * s, 0.0) / 3.0
    b = body if s > 0 else body + np.pi
    b = np.where(bknown, np.angle(np.exp(1j * b)), 0.0) / np.pi
    f = np.stack([x, y, pc / 30.0, vx, vy, vc / 30.0, b, bc / 30.0], axis=-1)
    return np.take(f, order, axis=-2).astype(np.float32)


def features(obs: Observation) -> np.ndarray:
    """(23, 8) float32 inputs of one observation."""
    counts = np.stack([obs.pos_count, obs.pos_count, obs.vel_count, obs.body_count])
    pos = np.nan_to_num(obs.pos)
    vel = np.nan_to_num(obs.vel)
    return features_from_replay(pos, vel, obs.body, counts, obs.observer)


def targets_from_truth(truth_pos: np.ndarray, observer: int) -> np.ndarray:
    """(..., 23, 2) float32 normalised true positions in the own order and frame."""
    t = truth_pos * _sign(observer) / SCALE
    return np.take(t, own_order(observer), axis=-2).astype(np.float32)


def to_world(pred: np.ndarray, observer: int) -> np.ndarray:
    """Own-order, normalised (23, 2) predictions back to world order and metres."""
    out = np.empty_like(pred, dtype=np.float64)
    out[own_order(observer)] = pred * SCALE * _sign(observer)
    return out
