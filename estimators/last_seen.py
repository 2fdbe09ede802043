"""The last-seen estimator: an unseen object stays where it was last seen (CYRUS's baseline)."""

from __future__ import annotations

import numpy as np

from .base import COUNT_MAX, Observation, WorldEstimate

__all__ = ["LastSeen"]


class LastSeen:
    """Believed position = the tracker's last seen position; never seen = missing (NaN)."""

    def __init__(self) -> None:
        self._obs: Observation | None = None

    def reset(self, *, params=None, seed: int | None = None) -> None:
        """Forget everything."""
        self._obs = None

    def update(self, obs: Observation) -> None:
        """Remember this cycle's slots."""
        self._obs = obs

    def predict(self) -> WorldEstimate:
        """Positions (23, 2) [m]; error grows with pos_count by the players' reach per cycle."""
        if self._obs is None:
            return WorldEstimate(np.full((23, 2), np.nan), np.full((23, 2), np.nan), np.full(23, np.inf))
        o = self._obs
        err = np.where(o.pos_count >= COUNT_MAX, np.inf, 0.6 * o.pos_count)
        return WorldEstimate(o.pos.copy(), o.vel.copy(), err)
