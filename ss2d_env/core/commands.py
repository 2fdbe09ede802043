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

__all__ = ["turn_neck_to", "Commands", "NONE", "DASH", "TURN", "KICK", "CATCH", "dash_accel", "kick_accel",
           "turn_amount", "kickable", "catch_reach"]

NONE, DASH, TURN, KICK, CATCH = 0, 1, 2, 3, 4
N_PLAYERS = 22


def _zeros():
    return np.zeros(N_PLAYERS)


@dataclass
class Commands:
    """One cycle of commands for all 22 players (units as in the rcssserver protocol).

    ``kind``: NONE/DASH/TURN/KICK/CATCH. ``power``: dash/kick power [-100, 100] or turn moment
    [deg]. ``direction``: dash/kick/catch direction relative to the body [deg].
    ``neck``: turn_neck moment [deg]. ``view``: requested view width (0/1/2) or -1 = unchanged.
    """

    kind: np.ndarray = field(default_factory=lambda: np.zeros(N_PLAYERS, dtype=np.int8))
    power: np.ndarray = field(default_factory=_zeros)
    direction: np.ndarray = field(default_factory=_zeros)
    neck: np.ndarray = field(default_factory=_zeros)
    view: np.ndarray = field(default_factory=lambda: np.full(N_PLAYERS, -1, dtype=np.int8))


def _dir_rate(p: ServerParams, dir_deg: np.ndarray) -> np.ndarray:
    """Rcssserver's dash direction rate (back 0.7, side 0.4, forward 1)."""
    back, side = 0.7, 0.4
    a = np.abs(dir_deg)
    return np.where(a > 90.0, back - (back - side) * (1.0 - (a - 90.0) / 90.0),
                    side + (1.0 - side) * (1.0 - a / 90.0))


def dash_accel(p: ServerParams, body: np.ndarray, power: np.ndarray, dir_deg: np.ndarray,
               effort: np.ndarray | float = 1.0) -> np.ndarray:
    """Acceleration (N, 2) [m/cycle^2] of dashes: power * dash_power_rate * effort * dir_rate."""
    power = clip(power, p.minpower, p.maxpower)
    eff = np.abs(power) * p.dash_power_rate * effort * _dir_rate(p, dir_deg)
    eff = np.minimum(eff, p.player_accel_max)
    ang = body + np.deg2rad(np.where(power < 0.0, dir_deg + 180.0, dir_deg))
    return np.stack([eff * np.cos(ang), eff * np.sin(ang)], axis=-1)


def turn_amount(p: ServerParams, moment_deg: np.ndarray, speed: np.ndarray,
                rng: np.random.Generator) -> np.ndarray:
    """Actual turn [rad]: moment * (1 + U(-rand, rand)) / (1 + inertia_moment * |v|)."""
    moment = clip(moment_deg, p.minmoment, p.maxmoment)
    noise = 1.0 + rng.uniform(-p.player_rand, p.player_rand, np.shape(moment))
    return np.deg2rad(moment * noise / (1.0 + p.inertia_moment * speed))


def kickable(p: ServerParams, dist: np.ndarray) -> np.ndarray:
    """Ball within player_size + ball_size + kickable_margin [m]."""
    return dist <= p.player_size + p.ball_size + p.kickable_margin


def catch_reach(p: ServerParams) -> float:
    """Distance [m] within which a goalie catches: the far corner of its catchable area."""
    return float(np.hypot(p.catchable_area_l, p.catchable_area_w / 2.0))


def kick_accel(p: ServerParams, player_pos, body, ball_pos, ball_vel, power, dir_deg,
               rng: np.random.Generator) -> np.ndarray:
    """Ball acceleration [m/cycle^2] of one kick, rcssserver's effective power and kick noise.

    ``eff = power * kick_power_rate * (1 - 0.25 * dir_diff / pi - 0.25 * gap / kickable_margin)``
    with ``gap`` the ball-player distance minus both radii; noise
    ``polar(U(0, kick_rand * power/100 * (pos_rate + speed_rate)), U(-pi, pi))``.
    """
    power = float(clip(power, 0.0, p.maxpower))
    rel = np.asarray(ball_pos) - np.asarray(player_pos)
    dist = float(np.hypot(*rel))
    gap = max(0.0, dist - p.player_size - p.ball_size)
    dir_diff = abs(float(np.angle(np.exp(1j * (np.arctan2(rel[1], rel[0]) - body)))))
    eff = power * p.kick_power_rate * (1.0 - 0.25 * dir_diff / np.pi - 0.25 * gap / p.kickable_margin)
    ang = body + np.deg2rad(dir_deg)
    accel = np.array([eff * np.cos(ang), eff * np.sin(ang)])
    pos_rate = 0.5 + 0.25 * (dir_diff / np.pi + gap / p.kickable_margin)
    speed_rate = 0.5 + 0.5 * float(np.hypot(*ball_vel)) / (p.ball_speed_max * p.ball_decay)
    r = rng.uniform(0.0, p.kick_rand * (power / p.maxpower) * (pos_rate + speed_rate))
    th = rng.uniform(-np.pi, np.pi)
    accel += (r * np.cos(th), r * np.sin(th))
    norm = float(np.hypot(*accel))
    if norm > p.ball_accel_max:
        accel *= p.ball_accel_max / norm
    return accel


def kick_power_for(p: ServerParams, player_pos, body, ball_pos, ball_vel, target_vel):
    """Kick (power, dir_deg relative to body) giving the ball ``target_vel`` if possible."""
    need = np.asarray(target_vel, dtype=float) - np.asarray(ball_vel, dtype=float)
    rel = np.asarray(ball_pos) - np.asarray(player_pos)
    dist = float(np.hypot(*rel))
    gap = max(0.0, dist - p.player_size - p.ball_size)
    dir_diff = abs(float(np.angle(np.exp(1j * (np.arctan2(rel[1], rel[0]) - body)))))
    rate = p.kick_power_rate * (1.0 - 0.25 * dir_diff / np.pi - 0.25 * gap / p.kickable_margin)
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
