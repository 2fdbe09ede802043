"""Stateful step inference for the learned estimators: one cycle in, one estimate out."""

from __future__ import annotations

import collections

import numpy as np
import torch

from ..base import COUNT_MAX, Observation, WorldEstimate
from .checkpoint import load_checkpoint, resolve_checkpoint
from .features import features, to_world

__all__ = ["LearnedEstimator"]


class LearnedEstimator:
    """Base of dnn/lstm/joint: load a checkpoint, keep the per-game state, step per cycle.

    ``checkpoint``: ``NAME`` / ``NAME.safetensors`` written by ``ss2d train``, or ``"pretrained"``
    (the shipped, simulation-only checkpoint of this kind: ``checkpoint.PRETRAINED_DIR``). The observer's own
    slot and never-seen objects are not the model's business: its own pose is exact, and a
    never-seen object keeps the model's guess (often the formation's place).
    """

    kind = ""

    def __init__(self, checkpoint=None, *, threads: int | None = None) -> None:
        if checkpoint is None:
            raise ValueError(f"estimator {self.kind!r} needs a checkpoint: make_estimator({self.kind!r}, "
                             "checkpoint=PATH); train one with `ss2d train`")
        checkpoint = resolve_checkpoint(checkpoint, self.kind)
        self.model, self.cfg, self.info = load_checkpoint(checkpoint)
        if self.cfg.kind != self.kind:
            raise ValueError(f"checkpoint {checkpoint} holds a {self.cfg.kind!r} model, not {self.kind!r}")
        if threads:
            torch.set_num_threads(threads)
        self.reset()

    def reset(self, *, params=None, seed: int | None = None) -> None:
        """Clear the recurrent state / window of the previous game."""
        self._state = None
        self._window: collections.deque = collections.deque(maxlen=max(1, self.cfg.window))
        self._pred = None
        self._obs: Observation | None = None

    @torch.no_grad()
    def update(self, obs: Observation) -> None:
        """One cycle: features in, the model's estimate stored."""
        x = torch.from_numpy(features(obs))
        self._obs = obs
        self._pred = self._step(x).numpy()

    def _step(self, x: torch.Tensor) -> torch.Tensor:  # (23, 8) -> (23, 2)
        raise NotImplementedError

    def predict(self) -> WorldEstimate:
        """Positions in the world frame [m]; the observer's own slot exact."""
        if self._obs is None:
            return WorldEstimate(np.zeros((23, 2)), np.zeros((23, 2)), np.full(23, np.inf))
        pos = to_world(self._pred, self._obs.observer)
        me = self._obs.observer
        pos[me] = self._obs.pos[me]
        err = np.where(self._obs.pos_count >= COUNT_MAX, np.inf, 0.3 + 0.5 * np.minimum(self._obs.pos_count, 30))
        err[me] = 0.0
        return WorldEstimate(pos, np.zeros((23, 2)), err)
