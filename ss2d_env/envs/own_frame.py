"""Normalised observations in the agent's own frame, for learning (``OwnFrameObservation``).

The envs' raw observation (``envs.common.observe``) is in the global rcssserver frame with raw
scales: positions to +-200 m, counts to 1000, and the right team's players see a world that is
mirrored from the left team's. librcsc (and CYRUS's models) work in the own frame instead: every
player attacks +x. :func:`own_frame` maps a raw observation there:

* the own frame: for a right-team agent, x, y, vx, vy -> -x, -y, -vx, -vy and body -> body + pi
  (wrapped to [-pi, pi)); the neck is relative to the body and stays;
* the object rows are reordered ball, teammates 1..11, opponents 1..11 (the raw order is ball,
  left 1..11, right 1..11), so that one policy serves both sides;
* scales: positions / (52.5, 34) m, velocities / 3 m/cycle (self: / 1.05), angles / pi, counts
  (pos_count, vel_count, body_count) clipped at 30 cycles and / 30 (librcsc forgets at 30),
  ``since_see`` / 3; flags and shares stay in [0, 1]. Every entry then lies in [-4, 4].

The raw observation stays the env's default (the shipped view policies were trained on it).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from ..core.constants import own_order
from .common import OBJECT_FEATURES, OBS_SIZE, SELF_FEATURES

__all__ = ["own_frame", "OwnFrameObservation", "OWN_FRAME_BOUND"]

OWN_FRAME_BOUND = 4.0  # every own-frame entry lies in [-4, 4]
_NS, _NO = len(SELF_FEATURES), len(OBJECT_FEATURES)
_RIGHT = np.asarray(own_order(12))  # ball, right 1..11 (mates), left 1..11
_SELF_SCALE = np.array([52.5, 34.0, 1.05, 1.05, np.pi, np.pi, 1, 1, 1, 1, 3, 1, 1])
_OBJ_SCALE = np.array([52.5, 34.0, 3.0, 3.0, np.pi, 30.0, 30.0, 30.0, 1, 1, 1])


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def own_frame(obs: np.ndarray, agent: int) -> np.ndarray:
    """The raw observation ``obs`` (``OBS_SIZE``,) of object ``agent`` (1..22) in its own frame, normalised."""
    obs = np.asarray(obs, dtype=np.float64)
    if obs.shape != (OBS_SIZE,):
        raise ValueError(f"observation must have shape ({OBS_SIZE},), got {obs.shape}")
    if not 1 <= int(agent) <= 22:
        raise ValueError(f"agent must be an object index 1..22, got {agent!r}")
    right = int(agent) > 11
    me = obs[:_NS].copy()
    objs = obs[_NS:].reshape(23, _NO).copy()
    known = objs[:, 10] > 0
    if right:
        me[0:4] *= -1.0
        me[4] = _wrap(me[4] + np.pi)
        objs[:, 0:4] *= -1.0
        objs[:, 4] = np.where(known, _wrap(objs[:, 4] + np.pi), 0.0)
        objs = objs[_RIGHT]
    objs[:, 5:8] = np.minimum(objs[:, 5:8], 30.0)
    out = np.concatenate([me / _SELF_SCALE, (objs / _OBJ_SCALE).ravel()])
    return np.clip(out, -OWN_FRAME_BOUND, OWN_FRAME_BOUND).astype(np.float32)


class OwnFrameObservation(gym.ObservationWrapper):
    """``SS2DVision-v0`` with :func:`own_frame` observations: ``OwnFrameObservation(gym.make("SS2DVision-v0"))``."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        if getattr(env.observation_space, "shape", None) != (OBS_SIZE,):
            raise ValueError(f"OwnFrameObservation wraps an SS2DVision-v0 env (observation shape ({OBS_SIZE},)), "
                             f"got {env.observation_space}")
        self.observation_space = gym.spaces.Box(-OWN_FRAME_BOUND, OWN_FRAME_BOUND, shape=(OBS_SIZE,),
                                                dtype=np.float32)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        """The own-frame, normalised observation of the env's agent."""
        return own_frame(observation, self.env.unwrapped._agent)
