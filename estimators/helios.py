"""The HELIOS (librcsc) world model between sightings, as ESTIMATION_NOTES.md describes it.

Players: a sighting sets the position; the velocity comes from dist_chg/dir_chg when sent, else
from the displacement since a sighting 1-2 cycles ago (within 40 m, capped at the reachable
speed, times player_decay), else it is unknown. Unseen, a player moves on with constant velocity
and **no decay** while ``vel_count < 5``, then stays; at ``pos_count >= 30`` it is forgotten
(kept where it was, with a large error). A remembered player expected inside the current cone
(5 deg margin for teammates, 1 deg for opponents) but not seen becomes a ghost; after two such
sees and ``pos_count >= 10`` it is erased (kept in place, error large). The ball moves on with
``vel *= ball_decay`` each unseen cycle. Units: metres, metres/cycle, radians, global frame.
"""

from __future__ import annotations

import numpy as np

from ss2d_env.core.params import ServerParams
from ss2d_env.core.sensor import half_cone_rad

from .base import COUNT_MAX, Observation, WorldEstimate

__all__ = ["Helios"]

_FORGET = 30
_BIG = 50.0  # [m] error of a forgotten / erased player


class Helios:
    """librcsc-style dead reckoning, one instance per observer."""

    def __init__(self) -> None:
        self.reset(params=ServerParams())

    def reset(self, *, params: ServerParams | None = None, seed: int | None = None) -> None:
        """Forget the previous game."""
        self.p = params or ServerParams()
        self.pos = np.zeros((23, 2))
        self.vel = np.zeros((23, 2))
        self.vel_count = np.full(23, COUNT_MAX)
        self.known = np.zeros(23, bool)
        self.last_seen_pos = np.zeros((23, 2))
        self.last_seen_cycle = np.full(23, -COUNT_MAX)
        self.ghost = np.zeros(23, int)
        self.erased = np.zeros(23, bool)
        self.err = np.full(23, np.inf)
        self.cycle = -1

    def update(self, obs: Observation) -> None:
        """Advance one cycle with the observer's slots."""
        p = self.p
        self.cycle = obs.cycle
        seen = obs.seen.copy()
        me = obs.observer
        team = np.r_[-1, np.zeros(11, int), np.ones(11, int)]
        my_team = 0 if me <= 11 else 1
        # ---- unseen: dead reckoning
        moving = ~seen & self.known
        ball = np.zeros(23, bool)
        ball[0] = True
        players_move = moving & ~ball & (self.vel_count < 5) & (obs.pos_count < _FORGET)
        self.pos[players_move] += self.vel[players_move]
        if moving[0]:
            self.pos[0] += self.vel[0]
            self.vel[0] *= p.ball_decay
        self.vel_count = np.minimum(self.vel_count + 1, COUNT_MAX)
        # ---- ghosts: expected in the cone, not seen
        if obs.saw:
            rel = self.pos - obs.self_pos
            ang = np.angle(np.exp(1j * (np.arctan2(rel[:, 1], rel[:, 0]) - obs.face)))
            margin = np.where(team == my_team, np.deg2rad(5.0), np.deg2rad(1.0))
            inside = (np.abs(ang) < half_cone_rad(obs.view_width, p) - margin) & self.known & ~seen & ~ball
            inside[me] = False
            self.ghost[inside] += 1
            self.erased |= (self.ghost >= 2) & (obs.pos_count >= 10) & ~ball
        # ---- seen: positions and velocities
        idx = np.nonzero(seen)[0]
        for j in idx:
            new = obs.pos[j]
            gap = self.cycle - self.last_seen_cycle[j]
            if obs.vel_count[j] == 0 and not np.isnan(obs.vel[j]).any():
                self.vel[j] = obs.vel[j]
                self.vel_count[j] = 0
            elif j == 0 and 1 <= gap <= 3 and self.known[j]:
                d = p.ball_decay
                k = gap
                scale = d ** k / sum(d ** i for i in range(k))
                self.vel[j] = (new - self.last_seen_pos[j]) * scale
                self.vel_count[j] = gap
            elif j > 0 and 1 <= gap <= 2 and self.known[j] and np.hypot(*(new - obs.self_pos)) < 40.0:
                v = (new - self.last_seen_pos[j]) / gap
                speed = np.hypot(*v)
                cap = p.player_speed_max * (1.0 + p.player_rand)
                if speed > cap:
                    v *= cap / speed
                self.vel[j] = v * p.player_decay
                self.vel_count[j] = gap
            else:
                self.vel[j] = 0.0
                self.vel_count[j] = COUNT_MAX
            self.pos[j] = new
            self.last_seen_pos[j] = new
            self.last_seen_cycle[j] = self.cycle
            self.known[j] = True
            self.ghost[j] = 0
            self.erased[j] = False
        # the observer's own slot is exact
        self.pos[me] = obs.pos[me]
        self.vel[me] = np.nan_to_num(obs.vel[me])
        self.known[me] = True
        de = obs.dist_error if obs.dist_error is not None else np.zeros(23)
        reach = np.where(ball, p.ball_speed_max * 0.3, p.player_speed_max)
        self.err = np.where(self.known, de + reach * np.minimum(obs.pos_count, COUNT_MAX), np.inf)
        self.err[((obs.pos_count >= _FORGET) | self.erased) & self.known] = _BIG
        self.err[me] = 0.0

    def predict(self) -> WorldEstimate:
        """Believed positions; never-seen objects are missing (NaN, error inf)."""
        pos = np.where(self.known[:, None], self.pos, np.nan)
        return WorldEstimate(pos, np.where(self.known[:, None], self.vel, np.nan), self.err.copy())
