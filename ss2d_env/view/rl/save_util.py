"""Saving SB3 models: through a temp file and a rename, never half-written."""

from __future__ import annotations

from pathlib import Path

from ...io.atomic import atomic_write

__all__ = ['save_model']


def save_model(model, path: str | Path) -> None:
    """``model.save`` to ``path`` (a ``.zip``) through a temp file and a rename: never half-written."""
    atomic_write(Path(path), model.save)
