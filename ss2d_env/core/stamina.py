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

from .kernels import AVAILABLE as KERNELS
from .kernels import njit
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
    """One end-of-cycle update of ``s`` in place (the rules of the module doc), per the players' types.

    The four arrays of ``s`` are replaced, never written in place. 1-D float
    arrays of one length go through the compiled twin (:func:`_update_compiled`, the same
    arithmetic); anything else, or ``SS2D_KERNELS=numpy``, through :func:`update_stamina_numpy`.
    """
    if KERNELS and _one_length(s.stamina, s.effort, s.recovery, s.capacity, stamina_inc_max, effort_min, effort_max):
        s.stamina, s.effort, s.recovery, s.capacity = _update_compiled(
            s.stamina, s.effort, s.recovery, s.capacity, stamina_inc_max, effort_min, effort_max, _rules(p))
        return
    update_stamina_numpy(p, s, stamina_inc_max, effort_min, effort_max)


_RULES: dict[int, tuple] = {}  # id(params) -> (params, the kernel's scalars): ServerParams is frozen


def _rules(p: ServerParams) -> tuple:
    got = _RULES.get(id(p))
    if got is None or got[0] is not p:
        if len(_RULES) > 64:
            _RULES.clear()
        got = _RULES[id(p)] = (p, (float(p.stamina_max), float(p.recover_dec_thr), float(p.recover_dec),
                                   float(p.recover_min), float(p.effort_dec_thr), float(p.effort_dec),
                                   float(p.effort_inc_thr), float(p.effort_inc), float(p.stamina_capacity)))
    return got[1]


def _one_length(first, *others) -> bool:
    """All 1-D float64 numpy arrays of the first one's length (what the compiled twin takes)."""
    if type(first) is not np.ndarray or first.ndim != 1 or first.dtype != np.float64:
        return False
    shape = first.shape
    for a in others:
        if type(a) is not np.ndarray or a.shape != shape or a.dtype != np.float64:
            return False
    return True


def _update_py(stamina, effort, recovery, capacity, stamina_inc_max, effort_min, effort_max,
                     rules):  # pragma: no cover - compiled
    stamina_max, recover_dec_thr, recover_dec, recover_min, effort_dec_thr, effort_dec, effort_inc_thr, \
        effort_inc, stamina_capacity = rules
    n = stamina.shape[0]
    st_new, eff_new, rec_new, cap_new = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for i in range(n):
        st, rec, eff, cap = stamina[i], recovery[i], effort[i], capacity[i]
        if st <= recover_dec_thr * stamina_max:
            if rec > recover_min:
                rec = rec - recover_dec
            rec = max(rec, recover_min)
        if st <= effort_dec_thr * stamina_max:
            if eff > effort_min[i]:
                eff = eff - effort_dec
            eff = max(eff, effort_min[i])
        if st >= effort_inc_thr * stamina_max and eff < effort_max[i]:
            eff = min(eff + effort_inc, effort_max[i])
        inc = min(rec * stamina_inc_max[i], stamina_max - st)
        if stamina_capacity >= 0.0:
            inc = min(inc, cap)
            cap = max(cap - inc, 0.0)
        st_new[i], eff_new[i], rec_new[i], cap_new[i] = min(st + inc, stamina_max), eff, rec, cap
    return st_new, eff_new, rec_new, cap_new


# compiled under its own name; without numba the plain function (which mutation testing reaches)
_update_compiled = njit(cache=True, nogil=True, error_model="numpy")(_update_py)


def update_stamina_numpy(p: ServerParams, s: StaminaState, stamina_inc_max, effort_min, effort_max) -> None:
    """The reference of :func:`update_stamina` in numpy (any common shape)."""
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
