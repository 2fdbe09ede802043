"""CYRUS's LSTM, stateful: the (h, c) state is carried from cycle to cycle (one LSTM step each).

Trained on consecutive chunks of cycles with the state carried through the chunk (see
``estimators.learned.train``), so one step per cycle at run time is exactly what it learned.
"""

from __future__ import annotations

import torch

from .stateful import LearnedEstimator

__all__ = ["LSTMEstimator"]


class LSTMEstimator(LearnedEstimator):
    """``make_estimator("lstm", checkpoint=PATH)``."""

    kind = "lstm"

    def _step(self, x: torch.Tensor) -> torch.Tensor:
        out, self._state = self.model(x[None, None], self._state)
        return out[0, 0]
