"""Gymnasium registration of the ss2d-vision envs (entry-point strings: registering builds nothing)."""

from __future__ import annotations

__all__ = ["ENV_IDS", "register_envs"]

ENV_IDS = {"SS2DVision-v0": "ss2d_env.envs.vision_env:SS2DVisionEnv"}


def register_envs() -> None:
    """Register every id of :data:`ENV_IDS` with Gymnasium (idempotent)."""
    from gymnasium.envs.registration import register, registry

    for env_id, entry_point in ENV_IDS.items():
        if env_id not in registry:
            register(id=env_id, entry_point=entry_point, disable_env_checker=False)
