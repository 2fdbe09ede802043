"""Action wrappers for SB3 algorithms that need other action spaces."""

from __future__ import annotations

import numpy as np

__all__ = ['FlatViewNeck']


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
