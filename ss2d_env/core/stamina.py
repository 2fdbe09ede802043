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
    st = s.stamina
    low = st <= p.recover_dec_thr * thr
    if low.any():
        rec = np.where(low & (s.recovery > p.recover_min), s.recovery - p.recover_dec, s.recovery)
        s.recovery = np.where(low, np.maximum(rec, p.recover_min), rec)
    low = st <= p.effort_dec_thr * thr
    eff = s.effort
    if low.any():
        eff = np.where(low & (eff > effort_min), eff - p.effort_dec, eff)
        eff = np.where(low, np.maximum(eff, effort_min), eff)
    high = (st >= p.effort_inc_thr * thr) & (eff < effort_max)
    if high.any():
        eff = np.where(high, np.minimum(eff + p.effort_inc, effort_max), eff)
    s.effort = eff
    inc = np.minimum(s.recovery * stamina_inc_max, p.stamina_max - st)
    if p.stamina_capacity >= 0.0:
        inc = np.minimum(inc, s.capacity)
        s.capacity = np.maximum(s.capacity - inc, 0.0)
    s.stamina = np.minimum(st + inc, p.stamina_max)
