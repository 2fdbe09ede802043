"""Online adaptation of a learned estimator during a game, from re-sightings (``dnn_online``).

The seed paper's future work: a model trained on some teams meets a new opponent whose formation
it does not know. Each time a player is seen again after ``min_gap`` or more cycles unseen, the
model's last estimate of it (made the cycle before, before the sighting) is compared with the
sighting: that difference is the model's error on this player in this game. A per-player bias
[m, world frame] follows those errors (exponential average, weight ``rate`` per re-sighting) and is
added to the model's later estimates of that player, in proportion to how long it has been unseen
(``min(pos_count, ramp) / ramp``: a fresh sighting is kept as it is). The ball is never adapted.

A trust gate guards against a model that does not know the opponents at all: at each
re-sighting the distance of the sighting to the model's estimate and to the slot's last position
(what ``last_seen`` says) are averaged per player the same way (the slot's starts at 1 m, the
model's at ``prior_model_error`` = 1.5 m: a player the model has not yet been checked on is
trusted at ``(1 / 1.5)^4`` = 0.20); the estimate is ``slot + g (model + bias - slot)`` with
``g = min(1, (e_slot / e_model)^4)``: 1 while the model does at least as well as the slot,
falling fast when it does worse (1.2x: 0.48, 2x: 0.06). With the 1.5 m prior the shipped dnn
keeps its real-game gain (the same table to 0.01 m as with 1 m) and against a team style it never
saw it is within 0.003 m of ``last_seen`` at every pos_count (docs/sim2real.md).

A built-in name (``--estimators dnn_online``) that wraps the ``dnn`` checkpoint (it is not trained
itself: ``trainable_estimators()`` leaves it out): ``make_estimator("dnn_online",
checkpoint=PATH_OR_PRETRAINED)``; with ``--checkpoint-dir DIR`` it reads ``DIR/dnn_online`` if there
is one, else ``DIR/dnn``; ``--checkpoint-dir pretrained`` runs the shipped dnn.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..base import COUNT_MAX, Observation, WorldEstimate
from .dnn import DNNEstimator

__all__ = ["OnlineDNNEstimator"]


class OnlineDNNEstimator(DNNEstimator):
    """``dnn`` plus a per-player bias learnt from re-sightings during the game (module docstring)."""

    def __init__(self, checkpoint=None, *, threads: int | None = None, rate: float = 0.2, min_gap: int = 3,
                 ramp: int = 10, prior_model_error: float = 1.5) -> None:
        if checkpoint is not None and str(checkpoint) != "pretrained":
            p = Path(checkpoint)
            if p.name == "dnn_online" and not p.with_suffix(".safetensors").exists():
                checkpoint = p.with_name("dnn")
        if not (0.0 < rate <= 1.0) or min_gap < 1 or ramp < 1:
            raise ValueError(f"need 0 < rate <= 1, min_gap >= 1, ramp >= 1; got {rate}, {min_gap}, {ramp}")
        if not (np.isfinite(prior_model_error) and prior_model_error > 0):
            raise ValueError(f"prior_model_error must be a finite number > 0 [m], got {prior_model_error!r}")
        self.rate, self.min_gap, self.ramp = float(rate), int(min_gap), int(ramp)
        self.prior_model_error = float(prior_model_error)
        super().__init__(checkpoint, threads=threads)

    def reset(self, *, params=None, seed: int | None = None) -> None:
        """A new game: the biases are forgotten."""
        super().reset(params=params, seed=seed)
        self.bias = np.zeros((23, 2))
        self.resightings = np.zeros(23, dtype=np.int64)
        # [m] averaged re-sighting errors of the model and of the slot (the model starts distrusted)
        self.err_model = np.full(23, self.prior_model_error)
        self.err_slot = np.ones(23)
        self._last_slot: np.ndarray | None = None
        self._last_pos: np.ndarray | None = None
        self._last_count: np.ndarray | None = None

    def update(self, obs: Observation) -> None:
        """Learn from this cycle's re-sightings (against last cycle's estimate), then step the model."""
        if self._last_pos is not None:
            back = (obs.pos_count == 0) & (self._last_count >= self.min_gap - 1) & (self._last_count < COUNT_MAX)
            back[0] = back[obs.observer] = False
            back &= np.isfinite(obs.pos).all(axis=1) & np.isfinite(self._last_pos).all(axis=1)
            back &= np.isfinite(self._last_slot).all(axis=1)
            if back.any():
                err = obs.pos[back] - self._last_pos[back]
                self.bias[back] += self.rate * (err - self.bias[back])
                self.resightings[back] += 1
                e_model = np.hypot(*err.T)
                e_slot = np.hypot(*(obs.pos[back] - self._last_slot[back]).T)
                self.err_model[back] += self.rate * (e_model - self.err_model[back])
                self.err_slot[back] += self.rate * (e_slot - self.err_slot[back])
        super().update(obs)
        self._last_pos = DNNEstimator.predict(self).pos.copy()  # the model's own estimate: its errors are learnt
        self._last_count = obs.pos_count.copy()
        self._last_slot = obs.pos.copy()

    def trust(self) -> np.ndarray:
        """(23,) the gate ``g``: how far the estimate goes from the slot towards the adapted model."""
        return np.minimum(1.0, (self.err_slot / np.maximum(self.err_model, 1e-6)) ** 4)

    def predict(self) -> WorldEstimate:
        """The model's estimate plus each player's bias, weighted by how long it has been unseen, gated by trust."""
        est = super().predict()
        if self._obs is None:
            return est
        w = np.minimum(self._obs.pos_count, self.ramp) / self.ramp
        w[0] = w[self._obs.observer] = 0.0
        w[self._obs.pos_count >= COUNT_MAX] = 0.0
        adapted = est.pos + w[:, None] * self.bias
        g = self.trust()
        g[0] = g[self._obs.observer] = 1.0
        slot = self._obs.pos
        ok = np.isfinite(slot).all(axis=1)
        pos = np.where(ok[:, None], slot + g[:, None] * (adapted - np.where(ok[:, None], slot, 0.0)), adapted)
        return WorldEstimate(pos, est.vel, est.error)
