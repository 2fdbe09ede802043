"""The joint estimator: a set transformer over the 23 slots across the last few cycles.

Not in any of the anchors (librcsc, CYRUS): it places every unseen object from all the others
at once — teammates, opponents, the ball and the formation structure — via attention.
"""

from __future__ import annotations

import torch

from .stateful import LearnedEstimator

__all__ = ["JointEstimator"]


class JointEstimator(LearnedEstimator):
    """``make_estimator("joint", checkpoint=PATH)``; keeps a ring buffer of the last frames."""

    kind = "joint"

    def _step(self, x: torch.Tensor) -> torch.Tensor:
        if not self._window:
            for _ in range(self._window.maxlen - 1):  # start of a game: repeat the first frame
                self._window.append(x)
        self._window.append(x)
        return self.model(torch.stack(list(self._window))[None])[0]
