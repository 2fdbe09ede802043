"""Small numpy helpers for the per-cycle hot path (np.clip's Python wrapper costs ~3 us)."""

from __future__ import annotations

import numpy as np

__all__ = ["clip", "wrap_angle"]


def clip(x, lo, hi):
    """``min(max(x, lo), hi)`` elementwise (NaN propagates like np.clip)."""
    return np.minimum(np.maximum(x, lo), hi)


def wrap_angle(a):
    """Angle(s) [rad] to [-pi, pi) with one modulo (for decisions, not for sensor tokens)."""
    return (a + np.pi) % (2.0 * np.pi) - np.pi
