"""The world model of every observer: sightings -> 23 slots with librcsc-style counters.

Slots follow the object order (ball, left_1..11, right_1..11). A slot holds the last seen
global position [m], velocity [m/cycle] and body [rad] and the counters ``pos_count``,
``seen_pos_count``, ``vel_count``, ``body_count`` (cycles since that information was last
refreshed, capped at 1000 like librcsc). It does no extrapolation: that is the estimators' job.

Seen distances are un-quantised with librcsc's table rule (interval midpoint, half-width as
error) and directions added to the observer's head direction. Players seen without a uniform
number are associated, in message order, to the nearest remembered slot of their team within
``player_speed_max * (1 + player_rand) * pos_count + 3 + 2 * dist_error`` (librcsc's
``checkTeamPlayer`` gate: speed reach + heard error 2 m + self error 1 m); with no slot in the
gate, the stalest free slot of that team is taken.
"""

from __future__ import annotations

import numpy as np

from .params import ServerParams
from .see_message import SeeBatch
from .sensor import CLOSE, SEEN

__all__ = ["Tracker", "unquantize_distance", "COUNT_MAX"]

COUNT_MAX = 1000
N_OBJECTS = 23


def unquantize_distance(seen, qstep: float):
    """librcsc's table: (midpoint, half-width) [m] of true distances that print as ``seen``."""
    seen = np.asarray(seen, dtype=np.float64)
    lo = np.exp((np.rint(np.log(np.maximum(seen - 0.05, 1e-10)) / qstep) - 0.5) * qstep)
    hi = np.exp((np.rint(np.log(seen + 0.049999) / qstep) + 0.49999) * qstep)
    lo = np.where(seen - 0.05 <= 0.0, 0.0, lo)
    return (lo + hi) * 0.5, (hi - lo) * 0.5


class Tracker:
    """Slots for ``n_observers`` observers (rows ordered like ``observers``, object indices)."""

    def __init__(self, params: ServerParams, observers: np.ndarray) -> None:
        self.params = params
        self.observers = np.asarray(observers, dtype=np.int64)
        k = len(self.observers)
        self._row_of = {int(o): r for r, o in enumerate(self.observers)}
        self.pos = np.zeros((k, N_OBJECTS, 2))
        self.vel = np.zeros((k, N_OBJECTS, 2))
        self.body = np.zeros((k, N_OBJECTS))
        self.dist_error = np.zeros((k, N_OBJECTS))
        self.pos_count = np.full((k, N_OBJECTS), COUNT_MAX, dtype=np.int32)
        self.seen_pos_count = np.full((k, N_OBJECTS), COUNT_MAX, dtype=np.int32)
        self.vel_count = np.full((k, N_OBJECTS), COUNT_MAX, dtype=np.int32)
        self.body_count = np.full((k, N_OBJECTS), COUNT_MAX, dtype=np.int32)
        self.seen = np.zeros((k, N_OBJECTS), dtype=bool)  # seen in this cycle's see
        self.ident = np.zeros((k, N_OBJECTS), dtype=bool)  # last sighting showed the unum
        self._team = np.r_[-1, np.zeros(11, int), np.ones(11, int)]
        self._gate_speed = params.player_speed_max * (1.0 + params.player_rand)

    def rows(self, observer_index: np.ndarray) -> np.ndarray:
        """Tracker rows of the given observer object indices."""
        return np.array([self._row_of[int(o)] for o in observer_index], dtype=np.int64)

    def tick(self) -> None:
        """Start of a cycle: every counter grows by one (capped), nothing is 'seen' yet."""
        for c in (self.pos_count, self.seen_pos_count, self.vel_count, self.body_count):
            np.minimum(c + 1, COUNT_MAX, out=c)
        self.seen[:] = False

    def set_self(self, pos: np.ndarray, vel: np.ndarray, body: np.ndarray) -> None:
        """Exact self pose (the documented default): observers' own slots are always fresh."""
        r = np.arange(len(self.observers))
        o = self.observers
        self.pos[r, o] = pos[o]
        self.vel[r, o] = vel[o]
        self.body[r, o] = body[o]
        for c in (self.pos_count, self.seen_pos_count, self.vel_count, self.body_count):
            c[r, o] = 0
        self.ident[r, o] = True

    def update(self, batch: SeeBatch, self_pos: np.ndarray, self_vel: np.ndarray,
               face: np.ndarray) -> None:
        """Fold one see of K observers into their slots.

        ``self_pos``/``self_vel``: (K, 2) observer pose used to globalise [m, m/cycle];
        ``face``: (K,) head direction (body + neck) [rad], global frame.
        """
        rows = self.rows(batch.observer_index)
        if len(rows) == 0:
            return
        q = self.params.quantize_step
        face_deg = np.rad2deg(face)[:, None]
        # --- ball (slot 0)
        b = batch.ball
        bk = b.kind[:, 0] != 0
        if bk.any():
            self._store(rows, np.zeros(len(rows), int), bk, b.dist[:, 0], b.dir[:, 0],
                        b.dist_chg[:, 0], b.dir_chg[:, 0], None, self_pos, self_vel, face_deg[:, 0], q)
        # --- players
        s = batch.players
        vis = s.kind != 0
        if not vis.any():
            return
        avg, err = unquantize_distance(np.where(vis, s.dist, 1.0), q)
        gdir = np.deg2rad(np.where(vis, s.dir, 0.0) + face_deg)
        gx = self_pos[:, 0:1] + avg * np.cos(gdir)
        gy = self_pos[:, 1:2] + avg * np.sin(gdir)
        slot = np.full(vis.shape, -1, dtype=np.int64)
        ident = s.ident & vis
        slot[ident] = (np.nonzero(ident)[1] + 1)
        taken = np.zeros((len(rows), N_OBJECTS), dtype=bool)
        rr, jj = np.nonzero(ident)
        taken[rr, jj + 1] = True
        taken[np.arange(len(rows)), batch.observer_index] = True
        taken[:, 0] = True
        anon = vis & ~ident
        if anon.any():
            pc = self.pos_count[rows]
            gate = self._gate_speed * pc + 3.0 + 2.0 * self.dist_error[rows]
            spos = self.pos[rows]
            for j in np.nonzero(anon.any(axis=0))[0]:
                r = np.nonzero(anon[:, j])[0]
                close = s.kind[r, j] == CLOSE
                team = 0 if j < 11 else 1
                allowed = ~taken[r]
                team_ok = np.where(close[:, None], True, self._team[None, :] == team)
                allowed &= team_ok
                dx = spos[r, :, 0] - gx[r, j][:, None]
                dy = spos[r, :, 1] - gy[r, j][:, None]
                dist = np.hypot(dx, dy)
                in_gate = allowed & (dist <= gate[r])
                cost = np.where(in_gate, dist, np.inf)
                pick = np.argmin(cost, axis=1)
                none = ~np.isfinite(cost[np.arange(len(r)), pick])
                if none.any():
                    stale = np.where(allowed, pc[r], -1)
                    alt = np.argmax(stale, axis=1)
                    alt = np.where(stale[np.arange(len(r)), alt] >= 0, alt, -1)
                    pick = np.where(none, alt, pick)
                ok = pick >= 0
                slot[r[ok], j] = pick[ok]
                taken[r[ok], pick[ok]] = True
        rr, jj = np.nonzero(slot >= 0)
        tgt = slot[rr, jj]
        row = rows[rr]
        self.pos[row, tgt, 0] = gx[rr, jj]
        self.pos[row, tgt, 1] = gy[rr, jj]
        self.dist_error[row, tgt] = err[rr, jj]
        self.pos_count[row, tgt] = 0
        self.seen_pos_count[row, tgt] = 0
        self.seen[row, tgt] = True
        self.ident[row, tgt] = ident[rr, jj]
        chg = s.chg[rr, jj]
        if chg.any():
            a, g = avg[rr, jj][chg], gdir[rr, jj][chg]
            dchg, wchg = s.dist_chg[rr, jj][chg], np.deg2rad(s.dir_chg[rr, jj][chg]) * a
            vx = dchg * np.cos(g) - wchg * np.sin(g) + self_vel[rr[chg], 0]
            vy = dchg * np.sin(g) + wchg * np.cos(g) + self_vel[rr[chg], 1]
            self.vel[row[chg], tgt[chg]] = np.stack([vx, vy], axis=1)
            self.vel_count[row[chg], tgt[chg]] = 0
        if s.body_dir is not None:
            hb = ~np.isnan(s.body_dir[rr, jj])
            if hb.any():
                self.body[row[hb], tgt[hb]] = np.deg2rad(s.body_dir[rr, jj][hb] + face_deg[rr[hb], 0])
                self.body_count[row[hb], tgt[hb]] = 0

    def _store(self, rows, slots, mask, dist, direction, dist_chg, dir_chg, body, self_pos, self_vel,
               face_deg, q) -> None:
        r = rows[mask]
        sl = slots[mask]
        avg, err = unquantize_distance(dist[mask], q)
        g = np.deg2rad(direction[mask] + face_deg[mask])
        self.pos[r, sl, 0] = self_pos[mask, 0] + avg * np.cos(g)
        self.pos[r, sl, 1] = self_pos[mask, 1] + avg * np.sin(g)
        self.dist_error[r, sl] = err
        self.pos_count[r, sl] = 0
        self.seen_pos_count[r, sl] = 0
        self.seen[r, sl] = True
        self.ident[r, sl] = True
        has = ~np.isnan(dist_chg[mask])
        if has.any():
            a, gg = avg[has], g[has]
            dchg, w = dist_chg[mask][has], np.deg2rad(dir_chg[mask][has]) * a
            sv = self_vel[mask][has]
            self.vel[r[has], sl[has], 0] = dchg * np.cos(gg) - w * np.sin(gg) + sv[:, 0]
            self.vel[r[has], sl[has], 1] = dchg * np.sin(gg) + w * np.cos(gg) + sv[:, 1]
            self.vel_count[r[has], sl[has]] = 0

    def known(self) -> np.ndarray:
        """(K, 23) True where the slot has ever been filled (pos_count < COUNT_MAX)."""
        return self.pos_count < COUNT_MAX
