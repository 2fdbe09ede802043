"""CYRUS's DNN: one cycle's 23 x 8 inputs -> all 23 positions (small default, paper size by config)."""

from __future__ import annotations

import torch

from .stateful import LearnedEstimator

__all__ = ["DNNEstimator"]


class DNNEstimator(LearnedEstimator):
    """``make_estimator("dnn", checkpoint=PATH)``."""

    kind = "dnn"

    def _step(self, x: torch.Tensor) -> torch.Tensor:
        return self.model(x[None])[0]
