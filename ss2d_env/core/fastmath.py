"""Small numpy helpers for the per-cycle hot path (np.clip's Python wrapper costs ~3 us)."""

from __future__ import annotations

import numpy as np

__all__ = ["clip"]


def clip(x, lo, hi):
    """``min(max(x, lo), hi)`` elementwise (NaN propagates like np.clip)."""
    return np.minimum(np.maximum(x, lo), hi)
