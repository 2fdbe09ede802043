"""The HELIOS (librcsc) world model between sightings, as ESTIMATION_NOTES.md describes it.

Players: a sighting sets the position; the velocity comes from dist_chg/dir_chg when sent, else
from the displacement since a sighting 1-2 cycles ago (within 40 m, capped at the reachable
speed, times player_decay), else it is unknown. Unseen, a player moves on with constant velocity
and **no decay** while ``vel_count < 5``, then stays; at ``pos_count >= 30`` it is forgotten
(kept where it was, with a large error). A remembered player expected inside the current cone
(5 deg margin for teammates, 1 deg for opponents) but not seen becomes a ghost; after two such
sees and ``pos_count >= 10`` it is erased (kept in place, error large). The ball moves on with
``vel *= ball_decay`` each unseen cycle. Units: metres, metres/cycle, radians, global frame.

Hearing (``Observation.heard_pos`` ..., librcsc's ``PlayerObject::updateByHear`` and
``BallObject::updateByHear``), applied after the sightings of the cycle: a heard player's
position replaces the belief if it was last *seen* 2 or more cycles ago, or 1 or more and it is
believed beyond 20 m (an unknown player is created there); its velocity is kept, its ghost
count cleared. The ball's heard position (and velocity, if heard) replaces the belief when the
heard item is a pass and the ball's velocity was not seen this cycle (the position only if the
ball was not seen either); or ``pos_count >= 5``; or ``pos_count >= 2`` and the heard position
is more than ``0.05 * sender_to_ball + 1`` m away or the sender is nearer the ball than 0.95 x
the listener; or ``pos_count > 0``, the ball believed beyond ``visible_distance`` and the sender
within ``visible_distance - 1`` of it. After a replacement ``pos_count`` is 1 and grows by one a
cycle until the next sighting (this estimator's own count, used for forgetting, ghosts and the
error; the observation's counts are the tracker's, sight only). Not modelled: librcsc's "no
change after the listener's own kick" and ghost-ball rules (no command or ball-ghost input).
With no heard input the behaviour is the sight-only one, unchanged.
"""

from __future__ import annotations

import numpy as np

from ss2d_env.core.params import ServerParams
from ss2d_env.core.sensor import half_cone_rad

from .base import COUNT_MAX, Observation, WorldEstimate

__all__ = ["Helios"]

_FORGET = 30
_BIG = 50.0  # [m] error of a forgotten / erased player
_HEAR_FAR = 20.0  # [m] beyond this a player last seen 1 cycle ago takes a heard position
_NO_SENDER = 100000.0 ** 0.5  # [m] librcsc's sender-to-ball distance when the sender is not known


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
        self.heard_cycle = np.full(23, -2 * COUNT_MAX)  # cycle of the last heard replacement
        self.cycle = -1

    def _pos_count(self, obs: Observation) -> np.ndarray:
        """The pos_count librcsc would have: the tracker's (sight) count, or the count since a heard replacement."""
        return np.minimum(obs.pos_count, self.cycle - self.heard_cycle + 1)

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
        pos_count = self._pos_count(obs)
        players_move = moving & ~ball & (self.vel_count < 5) & (pos_count < _FORGET)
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
            self.erased |= (self.ghost >= 2) & (pos_count >= 10) & ~ball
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
        if obs.heard_pos is not None:
            self._hear(obs, seen)
            pos_count = self._pos_count(obs)
        # the observer's own slot is exact
        self.pos[me] = obs.pos[me]
        self.vel[me] = np.nan_to_num(obs.vel[me])
        self.known[me] = True
        de = obs.dist_error if obs.dist_error is not None else np.zeros(23)
        reach = np.where(ball, p.ball_speed_max * 0.3, p.player_speed_max)
        self.err = np.where(self.known, de + reach * np.minimum(pos_count, COUNT_MAX), np.inf)
        self.err[((pos_count >= _FORGET) | self.erased) & self.known] = _BIG
        self.err[me] = 0.0

    def _hear(self, obs: Observation, seen: np.ndarray) -> None:
        """Apply this cycle's heard positions (players, then the ball) as librcsc does."""
        me, now = obs.observer, self.cycle
        heard = np.isfinite(obs.heard_pos).all(axis=1)
        heard[me] = False
        self_pos = obs.self_pos
        for j in np.nonzero(heard[1:])[0] + 1:
            seen_count = now - self.last_seen_cycle[j]
            far = np.hypot(*(self.pos[j] - self_pos)) > _HEAR_FAR
            self.ghost[j] = 0
            if not self.known[j] or seen_count >= 2 or (seen_count > 0 and far):
                if not self.known[j]:
                    self.vel[j] = 0.0
                    self.vel_count[j] = COUNT_MAX
                self.pos[j] = obs.heard_pos[j]
                self.known[j] = True
                self.erased[j] = False
                self.heard_cycle[j] = now
        if heard[0]:
            self._hear_ball(obs, seen)

    def _hear_ball(self, obs: Observation, seen: np.ndarray) -> None:
        """The ball by hearing, as librcsc's ``BallObject::updateByHear`` (no kick or ghost-ball rule)."""
        hp, hv = obs.heard_pos[0], obs.heard_vel[0] if obs.heard_vel is not None else np.full(2, np.nan)
        has_vel = bool(np.isfinite(hv).all())
        if not self.known[0]:
            self.pos[0], self.vel[0] = hp, (hv if has_vel else 0.0)
            self.known[0], self.heard_cycle[0] = True, self.cycle
            self.vel_count[0] = 1 if has_vel else COUNT_MAX
            return
        pos_count = int(self._pos_count(obs)[0])
        sender = int(obs.heard_from[0]) if obs.heard_from is not None else -1
        to_ball = (float(np.hypot(*(self.pos[sender] - self.pos[0])))
                   if sender > 0 and self.known[sender] else _NO_SENDER)
        from_self = float(np.hypot(*(self.pos[0] - obs.self_pos)))
        diff = float(np.hypot(*(hp - self.pos[0])))
        vel_seen = bool(seen[0]) and obs.vel_count[0] == 0
        if obs.heard_pass and has_vel and not vel_seen:
            if not seen[0]:
                self.pos[0] = hp
                self.heard_cycle[0] = self.cycle
            self.vel[0], self.vel_count[0] = hv, 1
            return
        vis = self.p.visible_distance
        if (pos_count >= 5 or (pos_count >= 2 and (diff > to_ball * 0.05 + 1.0 or to_ball < from_self * 0.95))
                or (pos_count > 0 and from_self > vis and to_ball < vis - 1.0)):
            self.pos[0] = hp
            self.heard_cycle[0] = self.cycle
            if has_vel:
                self.vel[0], self.vel_count[0] = hv, 1

    def predict(self) -> WorldEstimate:
        """Believed positions; never-seen objects are missing (NaN, error inf)."""
        pos = np.where(self.known[:, None], self.pos, np.nan)
        return WorldEstimate(pos, np.where(self.known[:, None], self.vel, np.nan), self.err.copy())
