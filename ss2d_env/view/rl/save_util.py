"""Saving SB3 models: through a temp file and a rename, never half-written, plus the safe policy files."""

from __future__ import annotations

from pathlib import Path

from ...io.atomic import atomic_write
from .policy_file import export_zip

__all__ = ['save_model']


def save_model(model, path: str | Path) -> Path:
    """``model.save`` to ``path`` (a ``.zip``) atomically, then ``X.safetensors`` + ``X.policy.json`` beside it.

    The zip (SB3's format, with cloudpickled entries) is for resuming training from one's own
    runs; the safetensors pair is what ``ss2d view evaluate --policy`` should be given (nothing
    in it can execute). Returns the ``.safetensors`` path.
    """
    atomic_write(Path(path), model.save)
    return export_zip(path)
