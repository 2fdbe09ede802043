"""CYRUS 2024's set estimator: the set of true positions consistent with every sighting.

After the CYRUS 2024 team description paper (arXiv 2406.05623, "predictive modelling and
intersection analysis"). For each object the estimator keeps the **set** of positions that are
consistent with what it has seen, and believes the set's centre (area centroid).

*A sighting* prints a quantised distance and a direction rounded to whole degrees relative to the
observer's face (``docs/sensor.md``). The true position is then in a sector of an annulus around
the observer: distance in librcsc's un-quantisation interval ``[mid - half, mid + half]``
(``ss2d_env.core.tracker.unquantize_distance``: 10.0 -> 9.9867 +- 0.4989 m, 20.1 -> 20.1106 +-
1.0047 m), direction within +-0.5 deg of the seen one (+ ``face_error_deg`` when the observer's
own face is not exact). The Observation does not carry the raw tokens: the tracker's position is
the interval's midpoint along the seen direction, so the sector is rebuilt from ``pos``, the
observer's position and ``dist_error`` (``rho = |pos - self| +- dist_error``, direction the
bearing of ``pos`` +- 0.5 deg), with a 1e-5 relative slack for librcsc's ``0.49999``.

*Between sightings* the set grows by what the object can reach in a cycle (a Minkowski sum with a
disc): players ``player_speed_max * (1 + player_rand)`` (``core/field.py``: the speed is clipped
to ``player_speed_max``, the movement noise is at most ``player_rand * |v|``); the ball, with a
velocity seen (dist_chg/dir_chg) or heard, **moves** with it (``v *= ball_decay`` each cycle) and
grows by the velocity's error bound plus ``ball_rand * |v|`` (the bound from the sensor's rules:
``dist_chg = D * Q(r/d, 0.02)``, ``dir_chg = Q(w, 0.1)``: about ``0.011 * distance + 6 % of
|v|``); without a velocity the ball grows by a speed bound that starts at ``ball_speed_max`` and
decays with ``ball_decay``.

*At a sighting* the grown set is intersected with the sighting's sector; if the intersection is
empty (a wrong identity for a numberless player, an unmodelled kick, a collision, a teleport at a
set play) the set restarts from the sector. A heard position (``Observation.heard_pos``) is a disc
(``heard_radius`` 1.5 m for players: librcsc's say grid is 0.63 m, i.e. up to 0.45 m, plus the
speaker's own error; ``heard_ball_radius`` 1.0 m for the ball, 0.10-0.13 m grid) intersected the
same way; a heard disc that contradicts a set refreshed by sight in the last cycle is ignored
(the sighting is better evidence). A sighting wins over a hearing of the same cycle. An object
the tracker forgot (``pos_count == COUNT_MAX``, e.g. the kick-off rule) is forgotten: NaN.

**Representation: a convex polygon as an intersection of halfplanes**, per object ``L = K + 4 S``
lines ``n . x <= c``: ``K`` (``n_dirs``, 16) lines of fixed normals every 360/K deg, and the 4
lines of each of the ``n_sectors`` (S = 2) latest sectors (two radial lines, the outer line tangent
to the outer arc, the inner chord: a convex superset of the annulus sector, larger by at most
``hi * (1/cos(0.5 deg) - 1)``, 0.8 mm at 20 m). Why this form: all three operations are exact or
safe and vectorise over the 23 objects with fixed shapes. *Intersection*: a sector's 4 lines take
the slots of the older sector's (a superset of the old set is kept, which is safe); a disc is a
min on the fixed lines' offsets. *Growth* by a disc of radius r is ``c += r`` on every line, the
exact support function of the Minkowski sum at those normals, so the new polygon contains the
true grown set; it overshoots only at the corners, by at most ``r (1/cos(theta/2) - 1)`` with
theta <= 360/K deg between adjacent lines (2 % at K = 16), because every line is kept *tight* (a
support line). *Tightening*: after a measurement the polygon's vertices are found by brute force
(the pairwise line intersections that satisfy every line, within 1e-7 m; 276 pairs of 24 lines,
172 after a sighting since two non-adjacent tight fixed lines add no vertex; one numpy pass over
the measured objects): no vertex means empty, and every offset becomes ``max_v n . v``. A polygon
whose lines are all tight (one that only grew, or was just tightened) has as vertices the
intersections of consecutive lines in the order of their normals, so the centre (area centroid)
and the second moment come from the shoelace sums without a search. Sample points or a grid
(librcsc's self-localisation) cannot grow without losing the guarantee or resampling; a box is
far too large for the 1-deg-wide sectors at most angles; polygon clipping with a varying vertex
count does not vectorise. Measured: 1.3 ms per observer-cycle (``ss2d benchmark``, 2 shared
cores; kalman 0.8). The accuracy does not depend on ``n_dirs`` (8, 16, 32) or ``n_sectors`` (1,
2) within 0.01 m.

``kick_guard`` (off by default): while a player may reach the ball (set centres within tackle
or kick reach), its velocity error grows by ``ball_accel_max`` a cycle, so kicks stay inside
the set; measured on a 600-cycle simulated game, it keeps the true ball in the set more often
(pos_count 0: 96 -> 100 %) but the bigger sets cost accuracy (pos_count 0: 0.45 -> 0.56 m; real
game0, l_9: 0.47 -> 0.59 m), so by default a kick makes the set restart at the next sighting.

``error`` is the RMS distance of the set (uniform) from its centre [m]; ``vel`` the ball's
propagated velocity where known, else the tracker's last seen velocity (0 where none). The
observer's own slot is exact. Unlike ``helios`` and ``kalman``, which keep their own memory,
an object the tracker forgets (kick-off and goal rule of the real-game replay) is missing here.
The sectors assume the observer's pose is exact (the default; with self-localisation pass
``face_error_deg`` and ``self_error``).
"""

from __future__ import annotations

import numpy as np

from ss2d_env.core.params import ServerParams
from ss2d_env.core.tracker import unquantize_distance

from .base import COUNT_MAX, Observation, WorldEstimate

__all__ = ["Cyrus2024", "distance_bounds", "sector_halfplanes"]

_LINES_PER_SECTOR = 4
_REL_SLACK = 1e-5  # relative distance slack (librcsc's 0.49999 instead of 0.5, rcssserver's 1e-10)
_ABS_SLACK = 1e-6  # [m]
_DIR_SLACK_DEG = 1e-6  # [deg] the face's float rounding
_TOL = 1e-7  # [m] feasibility tolerance of a vertex
_DET_MIN = 1e-12
_VEL_ERR_DIST = 0.01 + np.deg2rad(0.05)  # [m/cycle per m]: dist_chg's 0.02 step (x D/2), dir_chg's 0.1 deg step


def distance_bounds(seen, qstep: float = 0.1):
    """``(lo, hi)`` [m] of the true distances that print as ``seen`` (librcsc's table, ``unquantize_distance``)."""
    mid, half = unquantize_distance(seen, qstep)
    return mid - half, mid + half


def sector_halfplanes(self_pos, bearing, lo, hi, half_angle):
    """Lines ``n . x <= c`` (M, 4, 2), (M, 4) and corners (M, 4, 2) of M sectors (convex supersets).

    ``self_pos`` (2,) or (M, 2) [m]; ``bearing`` (M,) global direction of the seen ray [rad];
    ``lo``/``hi`` (M,) distance bounds [m]; ``half_angle`` [rad]. The lines: the two radial
    edges, the outer line tangent to the outer arc (distance ``hi``), the inner chord through the
    inner corners; corners inner-left, inner-right, outer-left, outer-right (outer ones at
    ``hi / cos(half_angle)``).
    """
    s = np.broadcast_to(np.asarray(self_pos, float), (len(np.atleast_1d(bearing)), 2))
    phi = np.atleast_1d(np.asarray(bearing, float))
    lo, hi = np.atleast_1d(lo).astype(float), np.atleast_1d(hi).astype(float)
    a = float(half_angle)
    b = np.stack([np.cos(phi), np.sin(phi)], axis=-1)
    n = np.stack([np.stack([-np.sin(phi + a), np.cos(phi + a)], -1),
                  np.stack([np.sin(phi - a), -np.cos(phi - a)], -1), b, -b], axis=1)
    rel = np.stack([np.zeros_like(lo), np.zeros_like(lo), hi, -lo * np.cos(a)], axis=1)
    c = np.einsum("mlk,mk->ml", n, s) + rel
    left = np.stack([np.cos(phi + a), np.sin(phi + a)], -1)
    right = np.stack([np.cos(phi - a), np.sin(phi - a)], -1)
    ro = hi / np.cos(a)
    corners = s[:, None, :] + np.stack([left * lo[:, None], right * lo[:, None], left * ro[:, None],
                                        right * ro[:, None]], axis=1)
    return n, c, corners


class Cyrus2024:
    """Set-membership (intersection) estimator, one instance per observer; see the module doc."""

    needs_checkpoint = False

    def __init__(self, n_dirs: int = 16, n_sectors: int = 2, kick_guard: bool = False, heard_radius: float = 1.5,
                 heard_ball_radius: float = 1.0, heard_vel_error: float = 0.2, face_error_deg: float = 0.0,
                 self_error: float = 0.0) -> None:
        if n_dirs < 4 or n_dirs % 2:
            raise ValueError(f"Cyrus2024: n_dirs must be an even number >= 4, got {n_dirs}")
        if min(heard_radius, heard_ball_radius, heard_vel_error) <= 0 or min(face_error_deg, self_error) < 0:
            raise ValueError("Cyrus2024: heard radii and errors must be > 0, face/self errors >= 0")
        if n_sectors < 1:
            raise ValueError(f"Cyrus2024: n_sectors must be >= 1, got {n_sectors}")
        self.k = int(n_dirs)
        self.n_sectors = int(n_sectors)
        self.kick_guard = bool(kick_guard)
        self.heard_radius = float(heard_radius)
        self.heard_ball_radius = float(heard_ball_radius)
        self.heard_vel_error = float(heard_vel_error)
        self.face_error_deg = float(face_error_deg)
        self.self_error = float(self_error)
        ang = 2.0 * np.pi * np.arange(self.k) / self.k
        self._u = np.stack([np.cos(ang), np.sin(ang)], axis=1)  # (K, 2) fixed normals
        n_lines = self.k + self.n_sectors * _LINES_PER_SECTOR
        self._pairs_all = np.triu_indices(n_lines, 1)
        # a polygon whose fixed lines are all tight has no vertex of two non-adjacent fixed lines
        # that two adjacent ones do not also give: sector measurements use this shorter list
        ia, ib = self._pairs_all
        adjacent = (ib - ia == 1) | ((ia == 0) & (ib == self.k - 1))
        short = (ib >= self.k) | adjacent
        self._pairs_short = (ia[short], ib[short])
        self._line_index = np.arange(n_lines)[None, :]
        self._next_line = np.roll(np.arange(n_lines), -1)
        self.reset(params=ServerParams())

    # ------------------------------------------------------------------ state
    def reset(self, *, params: ServerParams | None = None, seed: int | None = None) -> None:
        """Forget the previous game."""
        self.p = params or ServerParams()
        n_lines = self.k + self.n_sectors * _LINES_PER_SECTOR
        self.normals = np.zeros((23, n_lines, 2))
        self.normals[:, :self.k] = self._u
        self.offsets = np.zeros((23, n_lines))
        self.active = np.zeros((23, n_lines), bool)
        self._order = np.tile(np.arange(n_lines), (23, 1))  # active lines by normal angle, then the rest
        self.known = np.zeros(23, bool)
        self.next_slot = np.zeros(23, int)
        self.centre = np.full((23, 2), np.nan)
        self.rms = np.full(23, np.inf)
        self.last_seen_cycle = np.full(23, -COUNT_MAX)
        self.ball_vel = np.zeros(2)
        self.ball_vel_err = 0.0
        self.ball_vel_known = False
        self.ball_speed_bound = self.p.ball_speed_max
        self.cycle: int | None = None
        self._obs: Observation | None = None

    def contains(self, points: np.ndarray, tol: float = 1e-6) -> np.ndarray:
        """(23,) bool: ``points[j]`` (23, 2) [m] lies in object j's set (False where unknown)."""
        pts = np.asarray(points, float)
        lhs = np.einsum("jlk,jk->jl", self.normals, pts)
        ok = (lhs <= self.offsets + tol) | ~self.active
        return self.known & ok.all(axis=1)

    # ------------------------------------------------------------------ one cycle
    def update(self, obs: Observation) -> None:
        """Grow the sets by one cycle's reach, intersect with this cycle's sightings and heard positions."""
        p = self.p
        dt = 1 if self.cycle is None else max(1, int(obs.cycle) - int(self.cycle))
        self.cycle = int(obs.cycle)
        self._obs = obs
        me = obs.observer
        seen = obs.seen & np.isfinite(obs.pos).all(axis=1)
        seen[me] = False
        heard = np.zeros(23, bool)
        if obs.heard_pos is not None:
            heard = np.isfinite(obs.heard_pos).all(axis=1) & ~seen
            heard[me] = False
        # the tracker forgot it (never seen, or its kick-off rule): so do we
        forget = (obs.pos_count >= COUNT_MAX) & ~heard & ~seen
        self.known[forget] = False
        self.known[me] = False
        if not self.known[0] and not (seen[0] and obs.vel_count[0] == 0):
            self.ball_vel_known, self.ball_speed_bound = False, p.ball_speed_max
        # ---- growth (Minkowski sum with a disc; the ball moves with its velocity)
        reach = p.player_speed_max * (1.0 + p.player_rand)
        grow = np.full(23, reach * dt)
        shift, ball_grow = np.zeros(2), 0.0
        if self.kick_guard and self.known[0] and self._near_a_player(obs):
            # a player may kick or tackle the ball this cycle: its velocity may change by up to
            # ball_accel_max (the set keeps moving with the no-kick velocity, but grows by that much)
            self.ball_speed_bound = p.ball_speed_max
            if self.ball_vel_known:
                self.ball_vel_err += p.ball_accel_max
                if self.ball_vel_err >= p.ball_speed_max + np.hypot(*self.ball_vel):
                    self.ball_vel_known = False
        for _ in range(dt):
            if self.ball_vel_known:
                v, e = self.ball_vel, self.ball_vel_err
                step_err = e + p.ball_rand * (np.hypot(*v) + e)
                shift = shift + v
                self.ball_vel = v * p.ball_decay
                self.ball_vel_err = step_err * p.ball_decay
            else:
                step_err = self.ball_speed_bound * (1.0 + p.ball_rand)
                self.ball_speed_bound *= p.ball_decay
            ball_grow += step_err
        grow[0] = ball_grow
        self.offsets += grow[:, None]
        self.offsets[0] += self.normals[0] @ shift
        # ---- measurements of this cycle
        meas_fixed = np.full((23, self.k), np.inf)  # fixed-normal supports of the measurement
        sector_n = np.zeros((23, _LINES_PER_SECTOR, 2))
        sector_c = np.zeros((23, _LINES_PER_SECTOR))
        has_sector = np.zeros(23, bool)
        idx = np.nonzero(seen)[0]
        if len(idx):
            n, c, corners = self._sectors(obs, idx)
            sector_n[idx], sector_c[idx], has_sector[idx] = n, c, True
            meas_fixed[idx] = np.einsum("kd,mvd->mkv", self._u, corners).max(axis=2) + self.self_error
            self.last_seen_cycle[idx] = self.cycle
        hidx = np.nonzero(heard)[0]
        if len(hidx):
            rad = np.where(hidx == 0, self.heard_ball_radius, self.heard_radius)
            meas_fixed[hidx] = obs.heard_pos[hidx] @ self._u.T + rad[:, None]
        measured = seen | heard
        # a tracker slot we hold no set for (first observation mid-game, a heard position we were not fed)
        adopt = (~self.known & ~measured & (obs.pos_count < COUNT_MAX) & np.isfinite(obs.pos).all(axis=1))
        adopt[me] = False
        if adopt.any():
            de = obs.dist_error if obs.dist_error is not None else np.zeros(23)
            base = np.where(de > 0, de, np.where(np.arange(23) == 0, self.heard_ball_radius, self.heard_radius))
            rad = base + np.where(np.arange(23) == 0, p.ball_speed_max, reach) * obs.pos_count
            ai = np.nonzero(adopt)[0]
            meas_fixed[ai] = obs.pos[ai] @ self._u.T + rad[ai, None]
            measured = measured | adopt
        fresh = measured & ~self.known
        both = measured & self.known
        saved = (self.offsets.copy(), self.active.copy(), self.normals.copy(), self.next_slot.copy())
        self._start_over(fresh, meas_fixed, sector_n, sector_c, has_sector)
        self._intersect(both, meas_fixed, sector_n, sector_c, has_sector)
        self.known |= measured
        # ---- polygons: emptiness and tightening where a measurement came in, then every centre
        empty = self._tighten_all(measured, has_sector)
        if empty.any():
            # heard discs that contradict a set seen in the last cycle are ignored, others restart
            recent = (self.cycle - self.last_seen_cycle <= 1) & ~seen
            keep = empty & heard & recent & ~fresh
            restart = empty & ~keep
            o, a, nn, s = saved
            for j in np.nonzero(keep)[0]:  # back to the grown set (still tight)
                self.offsets[j], self.active[j], self.normals[j], self.next_slot[j] = o[j], a[j], nn[j], s[j]
            self._start_over(restart, meas_fixed, sector_n, sector_c, has_sector)
            if restart[0] and not (seen[0] and obs.vel_count[0] == 0):
                self.ball_vel_known = False
                self.ball_speed_bound = p.ball_speed_max
            still = self._tighten_all(restart, has_sector)
            self.known[still] = False  # cannot happen with a sane observation
        self._sort_lines(np.nonzero(measured)[0])
        self._centres(np.nonzero(self.known)[0])
        self._ball_velocity(obs, seen, heard)
        self.known[me] = True
        self.centre[me] = obs.pos[me]
        self.rms[me] = 0.0

    def _near_a_player(self, obs: Observation) -> bool:
        """The ball may be within a player's kick or tackle reach (set centres, 2 x their RMS radii)."""
        p = self.p
        reach = max(p.tackle_dist, p.kickable_margin + 0.2) + p.player_size + p.ball_size
        players = self.known.copy()
        players[0] = False
        centres = self.centre.copy()
        centres[obs.observer] = obs.pos[obs.observer]
        rms = np.where(np.arange(23) == obs.observer, 0.0, self.rms)
        players[obs.observer] = True
        d = np.hypot(*(centres[players] - self.centre[0]).T) - 2.0 * (rms[players] + self.rms[0])
        return bool((d <= reach).any())

    def _sectors(self, obs: Observation, idx: np.ndarray):
        """Sectors (lines, offsets, corners) of the objects ``idx`` seen this cycle."""
        s = obs.self_pos
        rel = obs.pos[idx] - s
        rho = np.hypot(rel[:, 0], rel[:, 1])
        phi = np.arctan2(rel[:, 1], rel[:, 0])
        if obs.dist_error is not None:
            de = np.asarray(obs.dist_error, float)[idx]
        else:
            de = rho * (np.exp(0.5 * self.p.quantize_step) - 1.0) + 0.05  # the interval's half-width, bounded
        lo = np.maximum(rho - de, 0.0) * (1.0 - _REL_SLACK) - _ABS_SLACK
        lo = np.maximum(lo, 0.0)
        hi = (rho + de) * (1.0 + _REL_SLACK) + _ABS_SLACK
        half = np.deg2rad(0.5 + self.face_error_deg + _DIR_SLACK_DEG)
        n, c, corners = sector_halfplanes(s, phi, lo, hi, half)
        return n, c + self.self_error, corners

    def _start_over(self, mask, meas_fixed, sector_n, sector_c, has_sector) -> None:
        """The set of the objects ``mask`` becomes this cycle's measurement alone."""
        if not mask.any():
            return
        k = self.k
        self.active[mask] = False
        self.active[mask, :k] = True
        self.offsets[mask, :k] = meas_fixed[mask]
        self.next_slot[mask] = 0
        sec = mask & has_sector
        if sec.any():
            self._put_sector(np.nonzero(sec)[0], sector_n, sector_c)

    def _intersect(self, mask, meas_fixed, sector_n, sector_c, has_sector) -> None:
        """Intersect the sets of ``mask`` with this cycle's measurement (the oldest sector's lines give way)."""
        if not mask.any():
            return
        k = self.k
        disc = mask & ~has_sector  # a sector needs no fixed-normal min: its own 4 lines bound it
        self.offsets[disc, :k] = np.minimum(self.offsets[disc, :k], meas_fixed[disc])
        sec = mask & has_sector
        if sec.any():
            self._put_sector(np.nonzero(sec)[0], sector_n, sector_c)

    def _put_sector(self, idx, sector_n, sector_c) -> None:
        lines = self.k + self.next_slot[idx, None] * _LINES_PER_SECTOR + np.arange(_LINES_PER_SECTOR)[None, :]
        rows = idx[:, None]
        self.normals[rows, lines] = sector_n[idx]
        self.offsets[rows, lines] = sector_c[idx]
        self.active[rows, lines] = True
        self.next_slot[idx] = (self.next_slot[idx] + 1) % self.n_sectors

    def _tighten_all(self, mask: np.ndarray, has_sector: np.ndarray) -> np.ndarray:
        """:meth:`_tighten` of the rows ``mask``: sector rows on the short pair list, the others on all pairs."""
        return (self._tighten(np.nonzero(mask & has_sector)[0], self._pairs_short)
                | self._tighten(np.nonzero(mask & ~has_sector)[0], self._pairs_all))

    def _tighten(self, rows: np.ndarray, pairs: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
        """Vertices of the polygons ``rows`` by brute force; make every line tight; returns (23,) empty.

        A vertex is a pairwise intersection of active lines that satisfies every active line
        (within 1e-7 m); no vertex: the polygon is empty. Each active line's offset becomes the
        largest ``n . v`` over the vertices (a support line), which :meth:`_centres` relies on.
        """
        empty = np.zeros(23, bool)
        if len(rows) == 0:
            return empty
        nrm, off, act = self.normals[rows], self.offsets[rows], self.active[rows]
        ia, ib = pairs
        nax, nay, nbx, nby = nrm[:, ia, 0], nrm[:, ia, 1], nrm[:, ib, 0], nrm[:, ib, 1]
        det = nax * nby - nay * nbx
        ok = act[:, ia] & act[:, ib] & (np.abs(det) > _DET_MIN)
        det = np.where(ok, det, 1.0)
        ca, cb = np.where(ok, off[:, ia], 0.0), np.where(ok, off[:, ib], 0.0)
        vx = (ca * nby - cb * nay) / det
        vy = (nax * cb - nbx * ca) / det
        lhs = vx[:, :, None] * nrm[:, None, :, 0] + vy[:, :, None] * nrm[:, None, :, 1]  # (R, P, L)
        slack = np.where(act, off + _TOL + 1e-9 * np.abs(off), np.inf)
        feas = ok & (lhs <= slack[:, None, :]).all(axis=2)
        bad = ~feas.any(axis=1)
        empty[rows[bad]] = True
        good = ~bad
        sup = np.where(feas[good][:, :, None], lhs[good], -np.inf).max(axis=1)
        self.offsets[rows[good]] = np.where(act[good], sup, off[good])
        return empty

    def _sort_lines(self, rows: np.ndarray) -> None:
        """Order the lines of ``rows`` by their normals' angle, inactive ones last (cached: lines change only here)."""
        if len(rows):
            nrm = self.normals[rows]
            ang = np.where(self.active[rows], np.arctan2(nrm[..., 1], nrm[..., 0]), np.inf)
            self._order[rows] = np.argsort(ang, axis=1)

    def _centres(self, rows: np.ndarray) -> None:
        """Centre (area centroid) and RMS radius of the polygons ``rows``, whose lines are all tight.

        With every line a support line, the vertices are the intersections of consecutive lines
        in the order of their normals' angles (a parallel pair is one line: its vertex repeats the
        previous one); the shoelace sums then give area, centroid and second moment.
        """
        if len(rows) == 0:
            return
        r = rows[:, None]
        order = self._order[rows]
        nrm, off = self.normals[r, order], self.offsets[r, order]  # lines by the angle of their normals
        m = self.active[rows].sum(axis=1)
        i = self._line_index
        nxt = np.where(i + 1 < m[:, None], i + 1, 0)
        ar = np.arange(len(rows))[:, None]
        nb, cb = nrm[ar, nxt], off[ar, nxt]
        det = nrm[..., 0] * nb[..., 1] - nrm[..., 1] * nb[..., 0]
        valid = (i < m[:, None]) & (np.abs(det) > 1e-6)
        det = np.where(valid, det, 1.0)
        vx = (off * nb[..., 1] - cb * nrm[..., 1]) / det
        vy = (nrm[..., 0] * cb - nb[..., 0] * off) / det
        # forward-fill the invalid vertices (cyclically) with the previous valid one
        idx = np.maximum.accumulate(np.where(valid, i, -1), axis=1)
        last = idx[:, -1:]
        idx = np.maximum(np.where(idx < 0, last, idx), 0)
        vx, vy = vx[ar, idx], vy[ar, idx]
        n_v = valid.sum(axis=1)
        n_safe = np.maximum(n_v, 1)
        mx = np.where(valid, vx, 0.0).sum(axis=1) / n_safe
        my = np.where(valid, vy, 0.0).sum(axis=1) / n_safe
        x0, y0 = vx - mx[:, None], vy - my[:, None]
        x1, y1 = x0[:, self._next_line], y0[:, self._next_line]
        cross = x0 * y1 - x1 * y0
        area = 0.5 * cross.sum(axis=1)
        flat = area <= 1e-12
        safe = np.where(flat, 1.0, area)
        cx = ((x0 + x1) * cross).sum(axis=1) / (6.0 * safe)
        cy = ((y0 + y1) * cross).sum(axis=1) / (6.0 * safe)
        i2 = ((x0 * x0 + x0 * x1 + x1 * x1 + y0 * y0 + y0 * y1 + y1 * y1) * cross).sum(axis=1) / (12.0 * safe)
        var = np.maximum(i2 - cx * cx - cy * cy, 0.0)
        r2 = np.where(valid, x0 * x0 + y0 * y0, 0.0).sum(axis=1) / n_safe  # degenerate: the vertices' spread
        cx, cy = np.where(flat, 0.0, cx), np.where(flat, 0.0, cy)
        self.centre[rows, 0] = mx + cx
        self.centre[rows, 1] = my + cy
        self.rms[rows] = np.sqrt(np.where(flat, r2, var))

    def _ball_velocity(self, obs: Observation, seen: np.ndarray, heard: np.ndarray) -> None:
        """A velocity seen this cycle (dist_chg/dir_chg) or heard: the ball's set moves with it from now on."""
        me = obs.observer
        if seen[0] and obs.vel_count[0] == 0 and np.isfinite(obs.vel[0]).all():
            own = np.nan_to_num(obs.vel[me])
            v = np.asarray(obs.vel[0], float)
            rel = obs.pos[0] - obs.self_pos
            rho = float(np.hypot(*rel))
            de = float(obs.dist_error[0]) if obs.dist_error is not None else 0.0513 * rho + 0.05
            lo, hi = max(rho - de, 0.05), rho + de
            rel_d = (2.0 * de + 0.1) / lo  # |printed/true - 1| and |midpoint/true - 1|
            speed_rel = float(np.hypot(*(v - own)))
            err = (speed_rel * (rel_d + 0.0088) + _VEL_ERR_DIST * hi) * 1.1 + 1e-3
            self.ball_vel, self.ball_vel_err, self.ball_vel_known = v, err, True
            return
        if heard[0] and obs.heard_vel is not None and np.isfinite(obs.heard_vel[0]).all():
            v = np.asarray(obs.heard_vel[0], float)
            err = self.heard_vel_error + 0.06 * float(np.hypot(*v))  # librcsc's G items decode up to 6 % fast
            if not self.ball_vel_known or err < self.ball_vel_err:
                self.ball_vel, self.ball_vel_err, self.ball_vel_known = v, err, True

    def predict(self) -> WorldEstimate:
        """Set centres (23, 2) [m]; never-seen or forgotten objects are missing (NaN, error inf)."""
        pos = np.where(self.known[:, None], self.centre, np.nan)
        err = np.where(self.known, self.rms, np.inf)
        if self._obs is None:
            return WorldEstimate(pos, np.full((23, 2), np.nan), err)
        vel = np.where(np.isfinite(self._obs.vel), self._obs.vel, 0.0)
        if self.ball_vel_known:
            vel[0] = self.ball_vel
        vel = np.where(self.known[:, None], vel, np.nan)
        return WorldEstimate(pos, vel, err)
