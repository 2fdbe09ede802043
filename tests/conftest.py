"""Shared fixtures: data slices in tests/data, the full recordings when ../shared is present."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

HERE = Path(__file__).parent
DATA = HERE / "data"
SHARED = Path(os.environ.get("SS2D_SHARED_DATA", HERE.parent.parent / "shared" / "data"))


def shared_file(*parts: str) -> Path:
    """A file of ../shared/data, or skip (the slices in tests/data cover the same checks)."""
    path = SHARED.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"full recording not present: {path}")
    return path


@pytest.fixture(params=["compiled", "reference"])
def talk_path(request, monkeypatch):
    """Run a talk/hearing test on the compiled kernels and on the numpy reference (``audio_kernels.ENABLED``)."""
    from ss2d_env.core import audio_kernels as ak

    if request.param == "compiled":
        if not ak.AVAILABLE:
            pytest.skip("numba not installed or SS2D_KERNELS=numpy")
    else:
        monkeypatch.setattr(ak, "ENABLED", False)
    return request.param
