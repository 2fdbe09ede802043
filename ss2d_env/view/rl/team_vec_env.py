"""One team of the PettingZoo env as an SB3 VecEnv: every player is one slot of a shared policy.

Written before the parallel env had ``parallel_action="multidiscrete"``; SuperSuit's
``pettingzoo_env_to_vec_env_v1`` on that action does the same (``docs/examples/supersuit_ppo.py``),
this one also keeps the team's episodes in step and needs no extra package. Slot ``k`` is player
``<team>_{k+1}``; the policy's ``MultiDiscrete([3, N])`` action (width, one of N neck angles in
``linspace(-90, 90, N)`` deg) is translated into the parallel env's Dict action. All players end
their episode together (truncation); the VecEnv then resets the match, as SB3 expects.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from ss2d_env.envs.common import neck_targets
from ss2d_env.envs.parallel_env import SS2DVisionParallelEnv

__all__ = ["TeamVecEnv"]


class TeamVecEnv(VecEnv):
    """The 11 players of ``team`` of :class:`SS2DVisionParallelEnv` as 11 VecEnv slots."""

    def __init__(self, config: dict | None = None, *, team: str = "left", neck_bins: int = 5,
                 seed: int | None = None) -> None:
        if team not in ("left", "right"):
            raise ValueError(f"team must be 'left' or 'right', got {team!r}")
        if not isinstance(neck_bins, int) or neck_bins < 2:
            raise ValueError(f"neck_bins must be an int >= 2, got {neck_bins!r}")
        self.env = SS2DVisionParallelEnv(config, parallel_agents=team)
        self.names = list(self.env.possible_agents)
        self.necks = neck_targets(neck_bins)
        super().__init__(len(self.names), self.env.observation_space(self.names[0]),
                         spaces.MultiDiscrete([3, neck_bins]))
        self._next_seed = seed
        self._actions = None

    def _stack(self, obs: dict) -> np.ndarray:
        return np.stack([obs[a] for a in self.names])

    def reset(self) -> np.ndarray:
        """A new match (seeded once by ``seed()`` or the constructor, then by the env's stream)."""
        obs, _ = self.env.reset(seed=self._next_seed)
        self._next_seed = None
        return self._stack(obs)

    def seed(self, seed: int | None = None):
        """Seed the next reset (all slots share one match)."""
        self._next_seed = seed
        return [seed] * self.num_envs

    def step_async(self, actions: np.ndarray) -> None:
        """Translate the (11, 2) actions into the parallel env's Dict actions."""
        a = np.asarray(actions)
        if a.shape != (self.num_envs, 2) or not np.issubdtype(a.dtype, np.integer):
            raise ValueError(f"actions must be {self.num_envs} x 2 integers (width, neck bin), got shape {a.shape} "
                             f"dtype {a.dtype}")
        if (a[:, 0] < 0).any() or (a[:, 0] > 2).any() or (a[:, 1] < 0).any() or (a[:, 1] >= len(self.necks)).any():
            raise ValueError(f"actions outside MultiDiscrete([3, {len(self.necks)}]): {a.tolist()}")
        self._actions = {n: {"view_width": int(w), "neck": np.array([self.necks[int(k)]], dtype=np.float32)}
                         for n, (w, k) in zip(self.names, a)}

    def step_wait(self):
        """One cycle; on the common episode end, terminal observations and a reset."""
        obs, rew, term, trunc, info = self.env.step(self._actions)
        o = self._stack(obs)
        r = np.array([rew[a] for a in self.names], dtype=np.float32)
        done = np.array([term[a] or trunc[a] for a in self.names])
        infos = [{"weighted_error": info[a]["weighted_error"]} for a in self.names]
        if done.all():
            for k in range(self.num_envs):
                infos[k]["terminal_observation"] = o[k]
                infos[k]["TimeLimit.truncated"] = bool(trunc[self.names[k]])
            o = self.reset()
        return o, r, done, infos

    def close(self) -> None:
        """Close the parallel env."""
        self.env.close()

    def get_attr(self, attr_name, indices=None):
        """An attribute of the (one, shared) parallel env per slot."""
        return [getattr(self.env, attr_name)] * len(self._indices(indices))

    def set_attr(self, attr_name, value, indices=None) -> None:
        """Set an attribute of the shared parallel env."""
        setattr(self.env, attr_name, value)

    def env_method(self, method_name, *args, indices=None, **kwargs):
        """Call a method of the shared parallel env."""
        return [getattr(self.env, method_name)(*args, **kwargs)] * len(self._indices(indices))

    def env_is_wrapped(self, wrapper_class, indices=None):
        """No gymnasium wrappers here."""
        return [False] * len(self._indices(indices))

    def _indices(self, indices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        return [indices] if isinstance(indices, int) else list(indices)
