"""Stamina, effort, recovery and capacity as rcssserver 19 updates them (``Player::updateStamina``).

Per cycle the server first takes each dash's consumption (``commands.dash_cost``: the power
forward, twice its size backward, capped by ``stamina + extra_stamina``) and, after the
movement, calls the update below once for every player:

1. stamina <= ``recover_dec_thr * stamina_max``: recovery falls by ``recover_dec`` (not below
   ``recover_min``);
2. stamina <= ``effort_dec_thr * stamina_max``: effort falls by ``effort_dec`` (not below the
   type's ``effort_min``);
3. stamina >= ``effort_inc_thr * stamina_max``: effort rises by ``effort_inc`` (not above the
   type's ``effort_max``);
4. the gain is ``min(recovery * stamina_inc_max_of_type, stamina_max - stamina)``, at most the
   remaining ``capacity`` (when ``stamina_capacity`` >= 0), and is taken from the capacity.

At the kick-off of each half every player recovers fully (``Player::recoverAll``): stamina
``stamina_max``, recovery 1, effort the type's ``effort_max``, capacity ``stamina_capacity``.
All arrays are per object (23,) or any common shape; the ball's entries are carried along.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .params import ServerParams

__all__ = ["StaminaState", "update_stamina", "recover_all"]


@dataclass
class StaminaState:
    """Per-player stamina, effort, recovery and capacity arrays.

    stamina [0, stamina_max], effort [effort_min, effort_max] of the type, recovery
    [recover_min, 1], capacity (stamina left to recover this half; unused when
    ``stamina_capacity`` < 0).
    """

    stamina: np.ndarray
    effort: np.ndarray
    recovery: np.ndarray
    capacity: np.ndarray

    def copy(self) -> StaminaState:
        """An independent copy."""
        return StaminaState(self.stamina.copy(), self.effort.copy(), self.recovery.copy(), self.capacity.copy())


def recover_all(p: ServerParams, effort_max: np.ndarray) -> StaminaState:
    """The full recovery at each half's kick-off, for players whose types have ``effort_max``."""
    effort_max = np.asarray(effort_max, dtype=np.float64)
    return StaminaState(stamina=np.full(effort_max.shape, float(p.stamina_max)),
                        effort=effort_max.copy(), recovery=np.ones(effort_max.shape),
                        capacity=np.full(effort_max.shape, float(p.stamina_capacity)))


def update_stamina(p: ServerParams, s: StaminaState, stamina_inc_max, effort_min, effort_max) -> None:
    """One end-of-cycle update of ``s`` in place (the rules of the module doc), per the players' types."""
    thr = p.stamina_max
    low_rec = s.stamina <= p.recover_dec_thr * thr
    rec = np.where(low_rec & (s.recovery > p.recover_min), s.recovery - p.recover_dec, s.recovery)
    s.recovery = np.where(low_rec, np.maximum(rec, p.recover_min), rec)
    low_eff = s.stamina <= p.effort_dec_thr * thr
    eff = np.where(low_eff & (s.effort > effort_min), s.effort - p.effort_dec, s.effort)
    eff = np.where(low_eff, np.maximum(eff, effort_min), eff)
    high = s.stamina >= p.effort_inc_thr * thr
    s.effort = np.where(high & (eff < effort_max), np.minimum(eff + p.effort_inc, effort_max), eff)
    inc = np.minimum(s.recovery * stamina_inc_max, p.stamina_max - s.stamina)
    if p.stamina_capacity >= 0.0:
        inc = np.minimum(inc, s.capacity)
    s.stamina = np.minimum(s.stamina + inc, p.stamina_max)
    if p.stamina_capacity >= 0.0:
        s.capacity = np.maximum(s.capacity - inc, 0.0)
