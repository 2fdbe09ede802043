"""Compiled twins of pure command formulas on the match's hot path (``commands.dash_effect``).

``dash_effect_all`` computes, for the 23 objects at once, exactly the formula of
:func:`~.commands.dash_effect` with every per-player argument given (the call ``Match._execute``
makes): the v19 two-leg power and consumption, the direction rounded to ``dash_angle_step``
(C ``rint``: half to even), the side/back direction rate, effort, the type's dash power rate, the
slowness on top, ``player_accel_max``. The numpy function stays the reference (and the path when
numba is off); cos/sin are libm's here, numpy may use SIMD versions: the two agree to the last
bit or two (tested).
"""

from __future__ import annotations

import numpy as np

from .kernels import njit

__all__ = ["dash_effect_all"]


@njit(cache=True, nogil=True, error_model="numpy")
def dash_effect_all(body, power, dir_deg, effort, dash_power_rate, stamina, extra_stamina, y, side,
                    min_dash_power, max_dash_power, min_dash_angle, max_dash_angle, dash_angle_step,
                    back_dash_rate, side_dash_rate, slow_left, slow_right, accel_max):  # pragma: no cover
    """(accel (N, 2) [m/cycle^2], stamina consumed (N,)): :func:`~.commands.dash_effect` for N players."""
    n = body.shape[0]
    accel = np.empty((n, 2))
    cost = np.empty(n)
    for i in range(n):
        d = min(max(dir_deg[i], min_dash_angle), max_dash_angle)
        if dash_angle_step > 1e-10:
            d = dash_angle_step * np.rint(d / dash_angle_step)
        pw = min(max(power[i], min_dash_power), max_dash_power)
        need = -2.0 * pw if pw < 0.0 else pw
        need = min(need, stamina[i] + extra_stamina[i])
        eff = -need / 2.0 if pw < 0.0 else need
        cost[i] = need
        a = abs(d)
        if a > 90.0:
            rate = back_dash_rate - (back_dash_rate - side_dash_rate) * (1.0 - (a - 90.0) / 90.0)
        else:
            rate = side_dash_rate + (1.0 - side_dash_rate) * (1.0 - a / 90.0)
        rate = min(max(rate, 0.0), 1.0)
        mag = abs(effort[i] * eff * rate * dash_power_rate[i])
        if y[i] < 0.0:
            mag = mag / (slow_left if side[i] == 0 else slow_right)
        mag = min(mag, accel_max)
        ang = body[i] + np.deg2rad(d)
        if eff < 0.0:
            mag = -mag
        accel[i, 0] = mag * np.cos(ang)
        accel[i, 1] = mag * np.sin(ang)
    return accel, cost
