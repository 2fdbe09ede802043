"""ss2d-vision: the RoboCup SS2D visual sensor, a pymunk field and RL envs for active vision.

``import ss2d_env`` makes ``gym.make("SS2DVision-v0")`` work (also reachable as
``"ss2d_env:SS2DVision-v0"``); :func:`parallel_env` builds the PettingZoo env. Importing the
package (or its simulation core, ``ss2d_env.core``) does not import Gymnasium: the ids are
registered when Gymnasium is, or at once if it already is.
"""

from __future__ import annotations

import sys

__version__ = "0.2.0"
__all__ = ["parallel_env", "env", "raw_env", "register_envs", "__version__"]


def register_envs() -> None:
    """Register ``SS2DVision-v0`` with Gymnasium now (imports Gymnasium; idempotent)."""
    from .envs.registration import register_envs as _register

    _register()


class _RegisterAfterGymnasium:
    """A one-shot import hook: once ``gymnasium`` has been imported, register our ids.

    It only wraps the loader of the top-level ``gymnasium`` module; it removes itself after the
    first use, so nothing else is slowed down or changed.
    """

    def find_spec(self, name, path=None, target=None):
        if name != "gymnasium":
            return None
        sys.meta_path.remove(self)
        import importlib.util

        spec = importlib.util.find_spec(name)
        if spec is None or spec.loader is None:
            return spec
        loader = spec.loader
        exec_module = loader.exec_module

        def exec_and_register(module):
            exec_module(module)
            register_envs()

        loader.exec_module = exec_and_register
        return spec


if "gymnasium" in sys.modules:
    register_envs()
elif not any(isinstance(f, _RegisterAfterGymnasium) for f in sys.meta_path):
    sys.meta_path.insert(0, _RegisterAfterGymnasium())


def parallel_env(*args, **kwargs):
    """PettingZoo ParallelEnv of all 22 players (see ``ss2d_env.envs.parallel_env``)."""
    from .envs.parallel_env import parallel_env as _make

    return _make(*args, **kwargs)


def env(*args, **kwargs):
    """PettingZoo AEC env (the parallel env through ``parallel_to_aec``; see ``ss2d_env.envs.parallel_env.env``)."""
    from .envs.parallel_env import env as _make

    return _make(*args, **kwargs)


def raw_env(*args, **kwargs):
    """PettingZoo AEC env without the order-enforcing wrapper (``ss2d_env.envs.parallel_env.raw_env``)."""
    from .envs.parallel_env import raw_env as _make

    return _make(*args, **kwargs)
