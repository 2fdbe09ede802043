"""CYRUS's LSTM, stateful: the (h, c) state is carried from cycle to cycle (one LSTM step each).

Trained on random 32-cycle chunks that start from a zero state (the first 4 cycles not scored);
at run time the state is carried through the whole game, one LSTM step per cycle. Truncated
back-propagation through whole games (state carried across chunks) was tried: with the same
epochs it was worse on held-out games (2.6-3.9 m vs 1.9-3.0 m by pos_count), so the simpler
chunked training stays.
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
