"""ss2d-vision: the RoboCup SS2D visual sensor, a pymunk field and RL envs for active vision.

``import ss2d_env`` registers ``SS2DVision-v0`` with Gymnasium (also reachable as
``"ss2d_env:SS2DVision-v0"``); :func:`parallel_env` builds the PettingZoo env.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

__version__ = "0.1.0"
__all__ = ["parallel_env", "__version__"]

if "SS2DVision-v0" not in registry:  # idempotent registration
    register(id="SS2DVision-v0", entry_point="ss2d_env.envs.vision_env:SS2DVisionEnv",
             disable_env_checker=False)


def parallel_env(*args, **kwargs):
    """PettingZoo ParallelEnv of all 22 players (see ``ss2d_env.envs.parallel_env``)."""
    from .envs.parallel_env import parallel_env as _make

    return _make(*args, **kwargs)
