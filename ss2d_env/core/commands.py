"""Player commands for one cycle and rcssserver's formulas to execute them.

Arrays cover the 22 players in object order (left_1..11, right_1..11). Angles given to
commands are degrees relative to the body (dash/kick direction) or moments (turn,
turn_neck), as in the rcssserver protocol; results are global-frame radians/metres.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .fastmath import clip
from .params import ServerParams

__all__ = ["turn_neck_to", "Commands", "NONE", "DASH", "TURN", "KICK", "CATCH", "TACKLE", "dash_accel",
           "dash_cost", "dash_direction", "dash_effect", "kick_accel", "turn_amount", "kickable", "catch_reach",
           "tackle_fail_probability", "tackle_accel", "catch_probability"]

NONE, DASH, TURN, KICK, CATCH, TACKLE = 0, 1, 2, 3, 4, 5
N_PLAYERS = 22


def _zeros():
    return np.zeros(N_PLAYERS)


@dataclass
class Commands:
    """One cycle of commands for all 22 players (units as in the rcssserver protocol).

    ``kind``: NONE/DASH/TURN/KICK/CATCH/TACKLE. ``power``: dash/kick power [-100, 100], turn
    moment [deg] or tackle direction [deg, relative to the body]. ``direction``: dash/kick/catch
    direction relative to the body [deg]; for a tackle, 1 = the foul flag (``(tackle DIR on)``).
    ``neck``: turn_neck moment [deg]. ``view``: requested view width (0/1/2) or -1 = unchanged.
    """

    kind: np.ndarray = field(default_factory=lambda: np.zeros(N_PLAYERS, dtype=np.int8))
    power: np.ndarray = field(default_factory=_zeros)
    direction: np.ndarray = field(default_factory=_zeros)
    neck: np.ndarray = field(default_factory=_zeros)
    view: np.ndarray = field(default_factory=lambda: np.full(N_PLAYERS, -1, dtype=np.int8))


def _dir_rate(p: ServerParams, dir_deg: np.ndarray) -> np.ndarray:
    """Rcssserver's dash direction rate (``back_dash_rate`` 0.7, ``side_dash_rate`` 0.4, forward 1), in [0, 1]."""
    back, side = p.back_dash_rate, p.side_dash_rate
    a = np.abs(dir_deg)
    rate = np.where(a > 90.0, back - (back - side) * (1.0 - (a - 90.0) / 90.0),
                    side + (1.0 - side) * (1.0 - a / 90.0))
    return np.clip(rate, 0.0, 1.0)


def dash_direction(p: ServerParams, dir_deg) -> np.ndarray:
    """The dash direction the server uses [deg].

    Clipped to [min_dash_angle, max_dash_angle] and rounded to a multiple of ``dash_angle_step``
    (rcssserver 19 ``leg.cpp``, C ``rint``: half to even; a step of 0 keeps any direction).
    """
    d = clip(np.asarray(dir_deg, dtype=np.float64), p.min_dash_angle, p.max_dash_angle)
    if p.dash_angle_step > 1e-10:
        d = p.dash_angle_step * np.rint(d / p.dash_angle_step)
    return d


def dash_cost(p: ServerParams, power, stamina=None, extra_stamina=None) -> tuple[np.ndarray, np.ndarray]:
    """(effective power, stamina consumed) of dashes, rcssserver 19's two-leg rule.

    The power is clipped to [min_dash_power, max_dash_power] (v19: 0..100, no backward dash);
    each leg consumes ``power / 2`` forward (``|power|`` backward), the sum is capped by
    ``stamina + extra_stamina`` (no cap when ``stamina`` is None); the effective power is the
    consumption forward and ``-consumption / 2`` backward.
    """
    power = clip(np.asarray(power, dtype=np.float64), p.min_dash_power, p.max_dash_power)
    need = np.where(power < 0.0, -2.0 * power, power)
    if stamina is not None:
        extra = p.extra_stamina if extra_stamina is None else extra_stamina
        need = np.minimum(need, np.asarray(stamina, dtype=np.float64) + extra)
    eff = np.where(power < 0.0, -need / 2.0, need)
    return eff, need


def dash_accel(p: ServerParams, body: np.ndarray, power: np.ndarray, dir_deg: np.ndarray,
               effort: np.ndarray | float = 1.0, *, dash_power_rate=None, stamina=None, extra_stamina=None,
               y=None, side=None) -> np.ndarray:
    """Acceleration (N, 2) [m/cycle^2] of dashes: ``effort * power * dir_rate * dash_power_rate``.

    rcssserver 19 (``Player::applyDashEffect``, ``Leg::calcDashAccel``): the power of
    :func:`dash_cost` (clipped to ``min_dash_power`` 0 .. 100 and, when ``stamina`` is given,
    capped by ``stamina + extra_stamina``), the direction of :func:`dash_direction` relative to
    ``body`` [rad], the direction rate of the side/back dash rates; ``dash_power_rate`` per
    player (default the type-0 value of ``p``); with ``y`` [m] and ``side`` (0 left, 1 right)
    given, a player at y < 0 is slowed by ``slowness_on_top_for_*_team``. Both legs get the same
    power and direction, so the body does not turn. Clipped to ``player_accel_max``.
    """
    return dash_effect(p, body, power, dir_deg, effort, dash_power_rate=dash_power_rate, stamina=stamina,
                       extra_stamina=extra_stamina, y=y, side=side)[0]


def dash_effect(p: ServerParams, body: np.ndarray, power: np.ndarray, dir_deg: np.ndarray,
                effort: np.ndarray | float = 1.0, *, dash_power_rate=None, stamina=None, extra_stamina=None,
                y=None, side=None) -> tuple[np.ndarray, np.ndarray]:
    """(acceleration (N, 2) [m/cycle^2], stamina consumed (N,)) of dashes: :func:`dash_accel` and :func:`dash_cost`."""
    d = dash_direction(p, dir_deg)
    eff_power, cost = dash_cost(p, power, stamina, extra_stamina)
    rate = p.dash_power_rate if dash_power_rate is None else dash_power_rate
    mag = np.abs(effort * eff_power * _dir_rate(p, d) * rate)
    if y is not None and side is not None:
        slow = np.where(np.asarray(side) == 0, p.slowness_on_top_for_left_team, p.slowness_on_top_for_right_team)
        mag = np.where(np.asarray(y) < 0.0, mag / slow, mag)
    mag = np.minimum(mag, p.player_accel_max)
    ang = body + np.deg2rad(d)
    mag = np.where(eff_power < 0.0, -mag, mag)
    return np.stack([mag * np.cos(ang), mag * np.sin(ang)], axis=-1), cost


def turn_amount(p: ServerParams, moment_deg: np.ndarray, speed: np.ndarray,
                rng: np.random.Generator, *, inertia_moment=None) -> np.ndarray:
    """Actual turn [rad]: moment * (1 + U(-rand, rand)) / (1 + inertia_moment * |v|).

    ``inertia_moment`` per player (default type 0's from ``p``); ``speed`` [m/cycle] before the step.
    """
    moment = clip(moment_deg, p.minmoment, p.maxmoment)
    noise = 1.0 + rng.uniform(-p.player_rand, p.player_rand, np.shape(moment))
    inertia = p.inertia_moment if inertia_moment is None else inertia_moment
    return np.deg2rad(moment * noise / (1.0 + inertia * speed))


def kickable(p: ServerParams, dist: np.ndarray, *, kickable_margin=None, player_size=None) -> np.ndarray:
    """Ball within player_size + ball_size + kickable_margin [m] (the type's margin and size when given)."""
    margin = p.kickable_margin if kickable_margin is None else kickable_margin
    size = p.player_size if player_size is None else player_size
    return dist <= size + p.ball_size + margin


def catch_probability(p: ServerParams, goalie_pos, body: float, dir_deg: float, ball_pos,
                      stretch: float = 1.0) -> float:
    """The chance that a goalie's catch toward ``dir_deg`` [deg, relative to the body] holds (``goalieCatch``).

    The direction is clipped to [min_catch_angle, max_catch_angle]; the ball, in the frame of the
    catch direction, must lie in the rectangle ``0 <= x <= l_max``, ``|y| <= catchable_area_w / 2``
    with ``l_max = l + delta``, ``delta = catchable_area_l * (stretch - 1)`` (the goalie type's
    ``catchable_area_l_stretch``): inside ``x <= l - delta`` the chance is ``catch_probability``,
    beyond it falls linearly to 0 at ``l_max``; outside the rectangle it is 0.
    """
    ang = body + np.deg2rad(float(clip(dir_deg, p.min_catch_angle, p.max_catch_angle)))
    rel = np.asarray(ball_pos, dtype=np.float64) - np.asarray(goalie_pos, dtype=np.float64)
    c, s = np.cos(-ang), np.sin(-ang)
    x, y = rel[0] * c - rel[1] * s, rel[0] * s + rel[1] * c
    delta = p.catchable_area_l * (stretch - 1.0)
    l_max, l_min = p.catchable_area_l + delta, p.catchable_area_l - delta
    half_w = p.catchable_area_w / 2.0
    if not (0.0 <= x <= l_max and abs(y) <= half_w):
        return 0.0
    if x <= l_min:
        return float(p.catch_probability)
    return float(min(max(p.catch_probability - p.catch_probability * (x - l_min) / (l_max - l_min), 0.0), 1.0))


def catch_reach(p: ServerParams) -> float:
    """Distance [m] within which a goalie catches: the far corner of its catchable area."""
    return float(np.hypot(p.catchable_area_l, p.catchable_area_w / 2.0))


def kick_accel(p: ServerParams, player_pos, body, ball_pos, ball_vel, power, dir_deg,
               rng: np.random.Generator, *, kickable_margin=None, kick_rand=None, kick_power_rate=None,
               player_size=None, clip_accel: bool = True) -> np.ndarray:
    """Ball acceleration [m/cycle^2] of one kick, rcssserver's effective power and kick noise.

    ``eff = power * kick_power_rate * (1 - 0.25 * dir_diff / pi - 0.25 * gap / kickable_margin)``
    with ``gap`` the ball-player distance minus both radii; noise
    ``polar(U(0, kick_rand * power/100 * (pos_rate + speed_rate)), U(-pi, pi))``. The power is
    clipped to [minpower, maxpower] (a negative power kicks backwards), the direction to
    [minmoment, maxmoment] [deg]. The kicker's type constants come as keywords (default type 0).
    The server sums the kicks of a cycle and clips the ball's acceleration once
    (``ball_accel_max``): pass ``clip_accel=False`` and clip the sum (:class:`~.field.Field` does).
    """
    margin = p.kickable_margin if kickable_margin is None else kickable_margin
    krand = p.kick_rand if kick_rand is None else kick_rand
    rate = p.kick_power_rate if kick_power_rate is None else kick_power_rate
    size = p.player_size if player_size is None else player_size
    power = float(clip(power, p.minpower, p.maxpower))
    dir_deg = float(clip(dir_deg, p.minmoment, p.maxmoment))
    rel = np.asarray(ball_pos) - np.asarray(player_pos)
    dist = float(np.hypot(*rel))
    gap = dist - size - p.ball_size
    dir_diff = abs(float(np.angle(np.exp(1j * (np.arctan2(rel[1], rel[0]) - body)))))
    eff = power * rate * (1.0 - 0.25 * dir_diff / np.pi - 0.25 * gap / margin)
    ang = body + np.deg2rad(dir_deg)
    accel = np.array([eff * np.cos(ang), eff * np.sin(ang)])
    pos_rate = 0.5 + 0.25 * (dir_diff / np.pi + gap / margin)
    speed_rate = 0.5 + 0.5 * float(np.hypot(*ball_vel)) / (p.ball_speed_max * p.ball_decay)
    max_rand = krand * (power / p.maxpower) * (pos_rate + speed_rate)
    r = rng.uniform(min(0.0, max_rand), max(0.0, max_rand))
    th = rng.uniform(-np.pi, np.pi)
    accel += (r * np.cos(th), r * np.sin(th))
    if clip_accel:
        norm = float(np.hypot(*accel))
        if norm > p.ball_accel_max:
            accel *= p.ball_accel_max / norm
    return accel


def tackle_fail_probability(p: ServerParams, player_pos, body, ball_pos, *, foul: bool = False) -> float:
    """Rcssserver's tackle failure probability ``(|x| / dist)^e + (|y| / tackle_width)^e``.

    ``(x, y)`` is the ball in the tackler's body frame [m]; ``dist`` is ``tackle_dist`` in front
    (x > 0) and ``tackle_back_dist`` behind (0 in v19: a tackle backwards always fails, returns
    1); ``e`` is ``tackle_exponent`` (``foul_exponent`` for a foul tackle while an opponent can
    kick the ball). A value >= 1 means the tackle fails for sure.
    """
    rel = np.asarray(ball_pos, dtype=np.float64) - np.asarray(player_pos, dtype=np.float64)
    c, s = np.cos(-body), np.sin(-body)
    x, y = rel[0] * c - rel[1] * s, rel[0] * s + rel[1] * c
    dist = p.tackle_dist if x > 0.0 else p.tackle_back_dist
    if abs(dist) <= 1e-5:
        return 1.0
    e = p.foul_exponent if foul else p.tackle_exponent
    return float((abs(x) / dist) ** e + (abs(y) / p.tackle_width) ** e)


def tackle_accel(p: ServerParams, player_pos, body, ball_pos, ball_vel, angle_deg, fail_probability,
                 rng: np.random.Generator, *, kick_rand=None) -> np.ndarray:
    """Ball acceleration [m/cycle^2] of a successful tackle (protocol >= 12, rcssserver ``Player::tackle``).

    ``eff = (max_back_tackle_power + (max_tackle_power - max_back_tackle_power) * (1 - |angle| / pi))
    * tackle_power_rate * (1 - 0.5 * |ball angle from body| / pi)`` towards ``body + angle``
    (``angle`` clipped to [minmoment, maxmoment] deg); noise ``polar(U(0, kick_rand *
    tackle_rand_factor * (pos_rate + speed_rate)), U(-pi, pi))`` with ``pos_rate = 0.5 + 0.5 *
    (1 - fail_probability)``. The ball's acceleration is clipped with the other pushes (Field).
    """
    krand = p.kick_rand if kick_rand is None else kick_rand
    angle = np.deg2rad(float(clip(angle_deg, p.minmoment, p.maxmoment)))
    rel = np.asarray(ball_pos, dtype=np.float64) - np.asarray(player_pos, dtype=np.float64)
    ball_dir = abs(float(np.angle(np.exp(1j * (np.arctan2(rel[1], rel[0]) - body)))))
    eff = (p.max_back_tackle_power + (p.max_tackle_power - p.max_back_tackle_power) * (1.0 - abs(angle) / np.pi))
    eff *= p.tackle_power_rate * (1.0 - 0.5 * ball_dir / np.pi)
    ang = body + angle
    accel = np.array([eff * np.cos(ang), eff * np.sin(ang)])
    pos_rate = 0.5 + 0.5 * (1.0 - fail_probability)
    speed_rate = 0.5 + 0.5 * float(np.hypot(*ball_vel)) / (p.ball_speed_max * p.ball_decay)
    max_rand = krand * p.tackle_rand_factor * (pos_rate + speed_rate)
    r = rng.uniform(0.0, max_rand)
    th = rng.uniform(-np.pi, np.pi)
    return accel + (r * np.cos(th), r * np.sin(th))


def kick_power_for(p: ServerParams, player_pos, body, ball_pos, ball_vel, target_vel, *, kickable_margin=None,
                   kick_power_rate=None, player_size=None):
    """Kick (power, dir_deg relative to body) giving the ball ``target_vel`` if possible (the kicker's type)."""
    margin = p.kickable_margin if kickable_margin is None else kickable_margin
    kpr = p.kick_power_rate if kick_power_rate is None else kick_power_rate
    size = p.player_size if player_size is None else player_size
    need = np.asarray(target_vel, dtype=float) - np.asarray(ball_vel, dtype=float)
    rel = np.asarray(ball_pos) - np.asarray(player_pos)
    dist = float(np.hypot(*rel))
    gap = max(0.0, dist - size - p.ball_size)
    dir_diff = abs(float(np.angle(np.exp(1j * (np.arctan2(rel[1], rel[0]) - body)))))
    rate = kpr * (1.0 - 0.25 * dir_diff / np.pi - 0.25 * gap / margin)
    power = min(p.maxpower, float(np.hypot(*need)) / max(rate, 1e-6))
    direction = np.rad2deg(np.angle(np.exp(1j * (np.arctan2(need[1], need[0]) - body))))
    return power, direction


def turn_neck_to(wanted_deg, neck_rad):
    """The turn_neck moment [deg] that brings the neck to ``wanted_deg`` [deg, relative to the body].

    ``neck_rad`` is the current neck angle [rad, relative to the body]; the moment is ``wanted -
    current``; the server clips it to [minneckmoment, maxneckmoment] and the neck to
    [minneckang, maxneckang].
    """
    return wanted_deg - np.rad2deg(neck_rad)
