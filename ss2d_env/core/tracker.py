"""The world model of every observer: sightings -> 23 slots with librcsc-style counters.

Slots follow the object order (ball, left_1..11, right_1..11). A slot holds the last seen
global position [m], velocity [m/cycle] and body [rad] and the counters ``pos_count``,
``seen_pos_count``, ``vel_count``, ``body_count`` (cycles since that information was last
refreshed, capped at 1000 like librcsc). It does no extrapolation: that is the estimators' job.

Seen distances are un-quantised with librcsc's table rule (interval midpoint, half-width as
error) and directions added to the observer's head direction. Players seen without a uniform
number (and anonymous close ``(P)`` or team-less ``(p)``, any team) are associated to the
nearest remembered slot of their
team (any team for ``(P)``) within librcsc's ``checkTeamPlayer`` gate
``player_speed_max * (1 + player_rand) * pos_count + 3 + 2 * dist_error`` [m] (speed reach,
2 m heard error, 1 m self error); never-seen slots only take sightings that match no
remembered player (librcsc keeps those as unknown players; a slot without a position is the
closest we have), and a sighting that matches nothing and finds no such slot is dropped.
The default ``association="sequential"`` assigns in message order as librcsc does;
``"global"`` assigns nearest pairs first (order-free). Measured on simulated games: 64-65 % vs
66-67 % of numberless sightings given their true identity (docs/tracker.md).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from . import kernels
from .constants import COUNT_MAX
from .kernels import TrackedObservers, TrackerState, TrackRules
from .params import ServerParams
from .see_message import SeeBatch
from .sensor import CLOSE

__all__ = ["Tracker", "TrackerState", "TrackRules", "TrackedObservers", "unquantize_distance", "COUNT_MAX",
           "ASSOCIATIONS"]

# COUNT_MAX (the counters' cap: a slot never seen has pos_count COUNT_MAX [cycles]) is defined in constants.py
N_OBJECTS = 23
ASSOCIATIONS = ("global", "sequential")
_TEAM = np.r_[-1, np.zeros(11, int), np.ones(11, int)]


@lru_cache(maxsize=8)
def _unquantize_table(qstep: float) -> np.ndarray:
    """The compiled update's lookup of seen distances (``kernels.unquantize_table``), once per step size."""
    table = kernels.unquantize_table(qstep)
    table.setflags(write=False)
    return table
# which slot may take a numberless sighting at message column j (seen "p TeamX" players)
_TEAM_OK = (_TEAM[None, :] == _TEAM[:, None]) & (_TEAM[:, None] >= 0)
_PLAYER_SLOTS = _TEAM >= 0
_HEAR_FAR = 20.0  # [m] librcsc: a player last seen 1 cycle ago takes a heard position beyond this


def _team_shown(s) -> np.ndarray:
    return s.team if s.team is not None else np.ones(s.kind.shape, dtype=bool)


def _state_field(name: str, doc: str) -> property:
    """A Tracker attribute that is field ``name`` of its TrackerState (assignable)."""
    def get(self):
        return getattr(self._state, name)

    def put(self, value):
        self.state = self._state._replace(**{name: value})

    return property(get, put, doc=doc)


def unquantize_distance(seen, qstep: float):
    """Librcsc's table: (midpoint, half-width) [m] of true distances that print as ``seen``."""
    seen = np.asarray(seen, dtype=np.float64)
    lo = np.exp((np.rint(np.log(np.maximum(seen - 0.05, 1e-10)) / qstep) - 0.5) * qstep)
    hi = np.exp((np.rint(np.log(seen + 0.049999) / qstep) + 0.49999) * qstep)
    lo = np.where(seen - 0.05 <= 0.0, 0.0, lo)
    return (lo + hi) * 0.5, (hi - lo) * 0.5


class Tracker:
    """Slots for the observers ``observers`` (object indices); row r belongs to observers[r]."""

    def __init__(self, params: ServerParams, observers: np.ndarray, *, association: str = "sequential") -> None:
        if association not in ASSOCIATIONS:
            raise ValueError(f"association must be one of {ASSOCIATIONS}, got {association!r}")
        self.params = params
        self.association = association
        self.observers = np.asarray(observers, dtype=np.int64)
        k = len(self.observers)
        self._row_lut = np.full(N_OBJECTS, -1, dtype=np.int64)
        self._row_lut[self.observers] = np.arange(k)
        self._state = TrackerState(
            pos=np.zeros((k, N_OBJECTS, 2)),
            vel=np.zeros((k, N_OBJECTS, 2)),
            body=np.zeros((k, N_OBJECTS)),
            dist_error=np.zeros((k, N_OBJECTS)),
            # pos_count, seen_pos_count, vel_count, body_count in one block: one op per tick
            counts=np.full((4, k, N_OBJECTS), COUNT_MAX, dtype=np.int32),
            seen=np.zeros((k, N_OBJECTS), dtype=bool),
            ident=np.zeros((k, N_OBJECTS), dtype=bool),
        )
        self._state_tuple = tuple(self._state)
        self._gate_speed = params.player_speed_max * (1.0 + params.player_rand)
        table = _unquantize_table(float(params.quantize_step)) if kernels.AVAILABLE else np.zeros((3, 1))
        self._rules = {a: tuple(TrackRules(params.quantize_step, self._gate_speed, _TEAM, COUNT_MAX,
                                           a == "sequential", table)) for a in ASSOCIATIONS}
        self._last_assignment = None
        self._ar = np.arange(k)

    @property
    def state(self) -> TrackerState:
        """The slot arrays (:class:`TrackerState`); the attributes pos, vel, ... are its fields."""
        return self._state

    @state.setter
    def state(self, value: TrackerState) -> None:
        self._state = TrackerState(*value)
        self._state_tuple = tuple(self._state)

    pos = _state_field("pos", "(K, 23, 2) last seen position [m], global frame")
    vel = _state_field("vel", "(K, 23, 2) last seen velocity [m/cycle], global frame")
    body = _state_field("body", "(K, 23) last seen body angle [rad], global frame")
    dist_error = _state_field("dist_error", "(K, 23) half-width of the last seen distance's interval [m]")
    counts = _state_field("counts", "(4, K, 23) int32 pos, seen_pos, vel, body counts [cycles]")
    seen = _state_field("seen", "(K, 23) bool: seen in this cycle's see")
    ident = _state_field("ident", "(K, 23) bool: the last sighting showed the unum")
    pos_count = property(lambda self: self.counts[0], doc="(K, 23) cycles since last seen")
    seen_pos_count = property(lambda self: self.counts[1], doc="(K, 23) cycles since last seen")
    vel_count = property(lambda self: self.counts[2], doc="(K, 23) cycles since a velocity")
    body_count = property(lambda self: self.counts[3], doc="(K, 23) cycles since a body angle")

    @property
    def last_assignment(self):
        """Diagnostics of the latest update, or None.

        (rows (K,), slot (K, 23) per (see row, message column), -1 for none; anonymous (K, 23)
        bool, the sightings that were associated).
        """
        last = self._last_assignment
        if last is not None and len(last) == 4:  # from the compiled path: build the mask now
            rows, slot, kind, ident = last
            last = self._last_assignment = (rows, slot, (kind != 0) & ~ident & (np.arange(N_OBJECTS) > 0))
        return last

    def rows(self, observer_index: np.ndarray) -> np.ndarray:
        """Tracker rows of the given observer object indices."""
        rows = self._row_lut[np.asarray(observer_index, dtype=np.int64)]
        if (rows < 0).any():
            raise ValueError(f"not tracked observers: {np.asarray(observer_index)[rows < 0].tolist()}")
        return rows

    def tick(self) -> None:
        """Start of a cycle: every counter grows by one (capped), nothing is 'seen' yet."""
        st = self._state
        if kernels.AVAILABLE and st.counts.flags.c_contiguous and st.seen.flags.c_contiguous:
            kernels.tracker_tick(st.counts, st.seen, COUNT_MAX)
            return
        np.minimum(st.counts + 1, COUNT_MAX, out=st.counts)
        st.seen[:] = False

    def set_self(self, pos: np.ndarray, vel: np.ndarray, body: np.ndarray) -> None:
        """Exact self pose (the documented default): observers' own slots are always fresh."""
        if kernels.AVAILABLE:
            st = self._state
            kernels.tracker_set_self(st.pos, st.vel, st.body, st.counts, st.ident, self.observers,
                                     np.asarray(pos, dtype=np.float64), np.asarray(vel, dtype=np.float64),
                                     np.asarray(body, dtype=np.float64))
            return
        r, o = self._ar, self.observers
        self.pos[r, o] = pos[o]
        self.vel[r, o] = vel[o]
        self.body[r, o] = body[o]
        self.counts[:, r, o] = 0
        self.ident[r, o] = True

    def update(self, batch: SeeBatch, self_pos: np.ndarray, self_vel: np.ndarray,
               face: np.ndarray) -> None:
        """Fold one see of K observers into their slots.

        ``self_pos``/``self_vel``: (K, 2) observer pose used to globalise [m, m/cycle];
        ``face``: (K,) head direction (body + neck) [rad], global frame.
        """
        s = batch.movables
        k = s.kind.shape[0]
        if k == 0:
            return
        rows = self.rows(batch.observer_index)
        if kernels.AVAILABLE:
            slot = np.empty(s.kind.shape, dtype=np.int64)
            # the structs as plain tuples, the fast numba dispatch (see kernels' docstring):
            # TrackedObservers(rows, index, pos, vel, face) and SightingArrays
            observers = (rows, np.asarray(batch.observer_index, np.int64), np.ascontiguousarray(self_pos, np.float64),
                         np.ascontiguousarray(self_vel, np.float64), np.asarray(face, np.float64))
            kernels.track_update(observers, tuple(s.arrays()), self._state_tuple, self._rules[self.association], slot)
            self._last_assignment = (rows, slot, s.kind, s.ident)  # the mask is built when asked for
            return
        vis = s.kind != 0
        avg, err = unquantize_distance(np.where(vis, s.dist, 1.0), self.params.quantize_step)
        gdir = np.deg2rad(np.where(vis, s.dir, 0.0)) + face[:, None]
        cos_g, sin_g = np.cos(gdir), np.sin(gdir)
        gx = self_pos[:, 0:1] + avg * cos_g
        gy = self_pos[:, 1:2] + avg * sin_g
        ident = s.ident & vis
        ident[:, 0] = vis[:, 0]  # the ball is the ball, (B) included
        slot = np.where(ident, np.arange(N_OBJECTS)[None, :], -1)
        anon = vis & ~ident
        if anon.any():
            taken = ident.copy()
            ar = np.arange(k)
            taken[ar, batch.observer_index] = True
            taken[:, 0] = True
            close = (s.kind == CLOSE) | ~_team_shown(s)  # any player slot may take it
            if self.association == "global":
                self._associate_global(rows, anon, close, gx, gy, taken, slot)
            else:
                self._associate_sequential(rows, anon, close, gx, gy, taken, slot)
        self._last_assignment = (rows, slot, anon)
        rr, jj = np.nonzero(slot >= 0)
        tgt = slot[rr, jj]
        row = rows[rr]
        self.pos[row, tgt, 0] = gx[rr, jj]
        self.pos[row, tgt, 1] = gy[rr, jj]
        self.dist_error[row, tgt] = err[rr, jj]
        self.counts[0:2, row, tgt] = 0
        self.seen[row, tgt] = True
        self.ident[row, tgt] = ident[rr, jj]
        chg = s.chg[rr, jj]
        if chg.any():
            r2, j2 = rr[chg], jj[chg]
            a = avg[r2, j2]
            c, sn = cos_g[r2, j2], sin_g[r2, j2]
            dchg = s.dist_chg[r2, j2]
            wchg = np.deg2rad(s.dir_chg[r2, j2]) * a
            # librcsc: vel = rotate((dist_chg, dir_chg[rad] * dist), global_dir) + own velocity
            vx = dchg * c - wchg * sn + self_vel[r2, 0]
            vy = dchg * sn + wchg * c + self_vel[r2, 1]
            self.vel[row[chg], tgt[chg], 0] = vx
            self.vel[row[chg], tgt[chg], 1] = vy
            self.counts[2, row[chg], tgt[chg]] = 0
        if s.body_dir is not None:
            bd = s.body_dir[rr, jj]
            hb = ~np.isnan(bd)
            if hb.any():
                self.body[row[hb], tgt[hb]] = np.deg2rad(bd[hb]) + face[rr[hb]]
                self.counts[3, row[hb], tgt[hb]] = 0

    def _gates(self, rows):
        pc = self.counts[0, rows]
        return pc, self._gate_speed * pc + 3.0 + 2.0 * self.dist_error[rows]

    def _associate_global(self, rows, anon, close, gx, gy, taken, slot) -> None:
        """Nearest pairs first, all observers at once; slots claimed twice go to the nearer."""
        pc, gate = self._gates(rows)
        r, j = np.nonzero(anon)  # the P anonymous sightings
        spos = self.pos[rows[r]]  # (P, 23, 2)
        dist = np.hypot(spos[:, :, 0] - gx[r, j][:, None], spos[:, :, 1] - gy[r, j][:, None])
        base = np.where(close[r, j][:, None], _PLAYER_SLOTS[None, :], _TEAM_OK[j])
        in_gate = base & (dist <= gate[r]) & (pc[r] < COUNT_MAX)
        pending = np.ones(len(r), dtype=bool)
        for _ in range(8):
            idx = np.nonzero(pending)[0]
            cost = np.where(in_gate[idx] & ~taken[r[idx]], dist[idx], np.inf)
            pick = np.argmin(cost, axis=1)
            best = cost[np.arange(len(idx)), pick]
            live = np.isfinite(best)
            if not live.any():
                break
            idx, pick, best = idx[live], pick[live], best[live]
            key = r[idx] * N_OBJECTS + pick
            order = np.lexsort((best, key))  # per claimed (observer, slot): nearest sighting first
            first = order[np.r_[True, key[order][1:] != key[order][:-1]]]
            win, wslot = idx[first], pick[first]
            slot[r[win], j[win]] = wslot
            taken[r[win], wslot] = True
            pending[win] = False
            if len(win) == len(idx):  # no double claims left: everyone got a slot
                break
        if pending.any():
            left = np.zeros_like(anon)
            left[r[pending], j[pending]] = True
            full_base = np.zeros(anon.shape + (N_OBJECTS,), dtype=bool)
            full_base[r, j] = base
            self._fallback(left, full_base, taken, pc, slot)

    def _associate_sequential(self, rows, anon, close, gx, gy, taken, slot) -> None:
        """Librcsc's order: sightings in message order, each to its nearest free slot in the gate."""
        pc, gate = self._gates(rows)
        spos = self.pos[rows]
        dist = np.hypot(spos[:, None, :, 0] - gx[:, :, None], spos[:, None, :, 1] - gy[:, :, None])
        base = anon[:, :, None] & np.where(close[:, :, None], _PLAYER_SLOTS[None, None, :], _TEAM_OK[None])
        in_gate = base & (dist <= gate[:, None, :]) & (pc[:, None, :] < COUNT_MAX)
        for j in np.nonzero(anon.any(axis=0))[0]:
            r = np.nonzero(anon[:, j])[0]
            cost = np.where(in_gate[r, j] & ~taken[r], dist[r, j], np.inf)
            pick = np.argmin(cost, axis=1)
            ok = np.isfinite(cost[np.arange(len(r)), pick])
            slot[r[ok], j] = pick[ok]
            taken[r[ok], pick[ok]] = True
            if (~ok).any():
                sub = np.zeros_like(anon)
                sub[r[~ok], j] = True
                self._fallback(sub, base, taken, pc, slot)

    @staticmethod
    def _fallback(pending, base, taken, pc, slot) -> None:
        """No remembered slot in the gate: a never-seen slot it may take, else none.

        librcsc keeps such a sighting as an unknown player instead of forcing it onto a known
        one; here it fills a slot that has no position yet, or is dropped.
        """
        for a, b in zip(*np.nonzero(pending)):
            free = base[a, b] & ~taken[a] & (pc[a] >= COUNT_MAX)
            if free.any():
                choice = int(np.argmax(free))
                slot[a, b] = choice
                taken[a, choice] = True

    def hear(self, observer_index: int, heard_pos: np.ndarray, heard_vel: np.ndarray | None = None) -> np.ndarray:
        """Fold one cycle's heard teammate messages of one observer into its slots, as librcsc does.

        ``heard_pos`` (23, 2) [m, global] the positions heard this cycle (NaN where nothing was
        heard; the ball's row and the observer's own are ignored: the ball's heard rule is the
        estimators'), ``heard_vel`` (23, 2) [m/cycle] or None. librcsc's
        ``PlayerObject::updateByHear``: a heard position replaces the slot's position when the
        player was last *seen* 2 or more cycles ago (``seen_pos_count >= 2``), or 1 cycle ago and
        it is beyond 20 m; ``pos_count`` then becomes 1 (``seen_pos_count`` keeps counting
        sightings only), so the next numberless sighting near it is associated with a gate
        centred on the heard position. Call after :meth:`update` of the same cycle (librcsc
        applies hearing after the see). Returns the (23,) mask of replaced slots.
        """
        return self.hear_many(np.array([observer_index]), np.asarray(heard_pos, dtype=np.float64)[None],
                              None if heard_vel is None else np.asarray(heard_vel, dtype=np.float64)[None])[0]

    def hear_many(self, observer_index: np.ndarray, heard_pos: np.ndarray, heard_vel: np.ndarray | None = None
                  ) -> np.ndarray:
        """:meth:`hear` for several observers at once: ``heard_pos`` (M, 23, 2), ``heard_vel`` (M, 23, 2) or None.

        Returns the (M, 23) mask of replaced slots. Compiled (``audio_kernels.tracker_hear``) unless
        the kernels are off.
        """
        from . import audio_kernels  # here: Tracker owns only its hearing's use of it

        obs = np.asarray(observer_index, dtype=np.int64)
        r = self.rows(obs)
        hp = np.asarray(heard_pos, dtype=np.float64)
        if audio_kernels.ENABLED and hp.shape == (len(obs), N_OBJECTS, 2):
            return self._hear_compiled(obs, r, hp, heard_vel)
        heard = np.isfinite(hp).all(axis=2)
        heard[:, 0] = False
        heard[np.arange(len(obs)), obs] = False
        if not heard.any():
            return heard
        me = self.pos[r, obs]  # (M, 2) the observers' own positions
        spc = self.counts[1][r]
        far = np.hypot(hp[..., 0] - me[:, None, 0], hp[..., 1] - me[:, None, 1]) > _HEAR_FAR
        ok = heard & ((spc >= 2) | ((spc > 0) & far))
        rr, jj = np.nonzero(ok)
        row = r[rr]
        self.pos[row, jj] = hp[rr, jj]
        self.counts[0, row, jj] = 1
        self.dist_error[row, jj] = 0.0
        if heard_vel is not None:
            hv = np.asarray(heard_vel, dtype=np.float64)[rr, jj]
            v_ok = np.isfinite(hv).all(axis=1)
            self.vel[row[v_ok], jj[v_ok]] = hv[v_ok]
            self.counts[2, row[v_ok], jj[v_ok]] = 1
        return ok

    def _hear_compiled(self, obs, rows, hp, heard_vel) -> np.ndarray:
        from . import audio_kernels

        hp = np.ascontiguousarray(hp)
        hv = hp if heard_vel is None else np.ascontiguousarray(heard_vel, dtype=np.float64)
        if hv.shape != hp.shape:
            raise ValueError(f"heard_vel must have heard_pos's shape {hp.shape}, got {hv.shape}")
        ok = np.zeros((len(obs), N_OBJECTS), dtype=bool)
        st = self._state
        audio_kernels.tracker_hear(rows, obs, hp, hv, heard_vel is not None, st.pos, st.vel,
                                   st.counts, st.dist_error, ok)
        return ok

    def known(self) -> np.ndarray:
        """(K, 23) True where the slot has ever been filled (pos_count < COUNT_MAX)."""
        return self.counts[0] < COUNT_MAX

    def forget_players(self) -> None:
        """Forget every other player (librcsc clears its player lists before a kick-off and after a goal).

        All player slots but each observer's own become never seen (every counter COUNT_MAX, no
        identity); the ball's slot is kept.
        """
        st = self._state
        own = self.counts[:, self._ar, self.observers].copy()
        st.counts[:, :, 1:] = COUNT_MAX
        st.counts[:, self._ar, self.observers] = own
        keep = st.ident[self._ar, self.observers].copy()
        st.ident[:, 1:] = False
        st.ident[self._ar, self.observers] = keep
        st.seen[:, 1:] = False
