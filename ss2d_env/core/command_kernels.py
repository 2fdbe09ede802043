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

# Each kernel is a plain function ``_name_py`` compiled under its public name: without numba (or with
# SS2D_KERNELS=numpy) the public name is the plain function, which mutation testing can reach.

__all__ = ["dash_effect_all", "body_commands", "count_commands"]

_DEG2RAD = np.pi / 180.0  # numpy deg2rad / rad2deg multiply by these
_RAD2DEG = 180.0 / np.pi


def _dash_effect_all_py(body, power, dir_deg, effort, dash_power_rate, stamina, extra_stamina, y, side,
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


dash_effect_all = njit(cache=True, nogil=True, error_model="numpy")(_dash_effect_all_py)


def _body_commands_py(kind, power, dir_deg, neck_moment, tackle_left, pos, vel, body, neck, turn_noise, inertia_moment,
                  effort, dash_power_rate, stamina, extra_stamina, side, turn_rules, dash_rules):  # pragma: no cover
    """One cycle's turn, dash and turn_neck for the N objects, as ``Match._execute`` does them in numpy.

    ``kind`` (N,) the commands (``commands.NONE``/DASH/TURN/...); an object with ``tackle_left``
    > 0 gets none (the tackle lockout). A turn of ``power`` [deg] (clipped to the moment range)
    turns ``body`` [rad] in place by ``moment * (1 + noise) / (1 + inertia_moment * |vel|)``,
    ``turn_noise`` holding one pre-drawn U(-player_rand, player_rand) per turner in object order.
    A dash is :func:`dash_effect_all`'s. ``turn_rules`` = (minmoment, maxmoment, minneckmoment,
    maxneckmoment, minneckang, maxneckang) [deg]; ``dash_rules`` = the 10 scalars of
    :func:`dash_effect_all` after ``side``.

    Returns (the commands after the lockout (N,), pushes (N, 2) [m/cycle^2], the new neck (N,)
    [rad, relative to the body; the ball's 0], the stamina after the dashes (N,), the player-ball
    distances (N - 1,) [m], the indices of the kickers, catchers and tacklers in object order).
    """
    n = kind.shape[0]
    minmoment, maxmoment, minneckmoment, maxneckmoment, minneckang, maxneckang = turn_rules
    kind_now = kind.copy()
    accel = np.zeros((n, 2))
    new_stamina = stamina.copy()
    new_neck = np.empty(n)
    dball = np.empty(n - 1)
    n_act = 0
    for i in range(n):
        if tackle_left[i] > 0:
            kind_now[i] = 0
        if kind_now[i] == 3 or kind_now[i] == 4 or kind_now[i] == 5:
            n_act += 1
    actors = np.empty(n_act, dtype=np.int64)
    a, cost = dash_effect_all(body, power, dir_deg, effort, dash_power_rate, stamina, extra_stamina, pos[:, 1],
                              side, dash_rules[0], dash_rules[1], dash_rules[2], dash_rules[3], dash_rules[4],
                              dash_rules[5], dash_rules[6], dash_rules[7], dash_rules[8], dash_rules[9])
    t, k = 0, 0
    for i in range(n):
        c = kind_now[i]
        if c == 2:
            speed = np.hypot(vel[i, 0], vel[i, 1])
            moment = min(max(power[i], minmoment), maxmoment)
            turned = body[i] + (moment * (1.0 + turn_noise[t]) / (1.0 + inertia_moment[i] * speed)) * _DEG2RAD
            body[i] = (turned + np.pi) % (2.0 * np.pi) - np.pi
            t += 1
        elif c == 1:
            accel[i, 0], accel[i, 1] = a[i, 0], a[i, 1]
            new_stamina[i] = max(0.0, stamina[i] - cost[i])
        elif c == 3 or c == 4 or c == 5:
            actors[k] = i
            k += 1
        deg = neck[i] * _RAD2DEG + min(max(neck_moment[i], minneckmoment), maxneckmoment)
        new_neck[i] = min(max(deg, minneckang), maxneckang) * _DEG2RAD
        if i > 0:
            dball[i - 1] = np.hypot(pos[i, 0] - pos[0, 0], pos[i, 1] - pos[0, 1])
    new_neck[0] = 0.0
    return kind_now, accel, new_neck, new_stamina, dball, actors


body_commands = njit(cache=True, nogil=True, error_model="numpy")(_body_commands_py)


def _count_commands_py(counts, kind, codes, code_cols, req_view, view_width, cv_col, neck_moment,
                   tn_col):  # pragma: no cover - compiled
    """Add one cycle's commands to the sense_body counters ``counts`` (N, C) in place.

    ``counts[i, code_cols[c]]`` + 1 where ``kind[i] == codes[c]``; ``counts[i, cv_col]`` + 1 where a
    width is requested (``req_view`` >= 0) that differs from ``view_width``; ``counts[i, tn_col]``
    + 1 where ``neck_moment`` is not 0 (what ``Match.step`` does in numpy without the kernels).
    """
    for i in range(kind.shape[0]):
        for c in range(codes.shape[0]):
            if kind[i] == codes[c]:
                counts[i, code_cols[c]] += 1
        if req_view[i] >= 0 and req_view[i] != view_width[i]:
            counts[i, cv_col] += 1
        if neck_moment[i] != 0.0:
            counts[i, tn_col] += 1


count_commands = njit(cache=True, nogil=True, error_model="numpy")(_count_commands_py)
