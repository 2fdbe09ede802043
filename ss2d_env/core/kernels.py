"""Compiled (numba) kernels for the per-cycle hot path: the movables' see and the tracker update.

They compute exactly what the numpy reference in :mod:`sensor` and :mod:`tracker` computes
(same formulas, same order, the same pre-drawn random numbers), with glibc's ``log``/``exp``/
``atan2`` called directly, so tokens are bit-identical to the numpy path and to rcssserver
(tested on the recordings and on random states). Set ``SS2D_KERNELS=numpy`` to use the numpy
reference instead; without numba installed the numpy path is used automatically.

The kernels take small structs of arrays (``typing.NamedTuple``):
:class:`~.sensor.ObserverArrays`, :class:`~.sensor.WorldArrays`, :class:`MovableRules`,
:class:`SeeDraws` and :class:`~.sensor.SightingArrays` for the see; :class:`TrackedObservers`,
:class:`TrackerState` and :class:`TrackRules` for the tracker. Everything is in the global
rcssserver frame (metres, radians; token values in degrees as printed).

Dispatch cost: numba types a namedtuple argument in Python (~0.1 us per field, ~3 us per call
here) but a plain tuple in C. The hot path therefore passes ``tuple(struct)`` and each kernel
rebuilds the struct from it (``ObserverArrays(*observers)``, free once compiled); the structs
themselves are accepted too.
"""

from __future__ import annotations

import math
import os
from typing import NamedTuple

import numpy as np

from .sensor import ObserverArrays, SightingArrays, WorldArrays

__all__ = ["AVAILABLE", "MovableRules", "SeeDraws", "TrackerState", "TrackRules", "TrackedObservers",
           "see_movables", "track_update", "overlaps", "tracker_tick", "tracker_set_self",
           "unquantize_table", "UNQ_TABLE_SIZE"]

try:  # pragma: no cover - exercised by whichever path is installed
    if os.environ.get("SS2D_KERNELS", "").lower() == "numpy":
        raise ImportError("disabled by SS2D_KERNELS=numpy")
    from numba import njit

    AVAILABLE = True
except ImportError:  # pragma: no cover
    AVAILABLE = False

    def njit(*args, **kwargs):  # noqa: D103 - a no-op decorator when numba is missing
        def wrap(f):
            return f

        return wrap(args[0]) if args and callable(args[0]) else wrap


_PI = math.pi
_TWO_PI = 2.0 * math.pi
_RAD2DEG = 180.0 / math.pi
_EPS = 1e-10
_NAN = np.nan


@njit(cache=True, nogil=True, error_model="numpy")
def _wrap(a):
    if a > _PI:
        a -= _TWO_PI
    if a < -_PI:
        a += _TWO_PI
    return a


@njit(cache=True, nogil=True, error_model="numpy")
def _qlogexp(x, q):
    return math.exp(np.rint(math.log(x) / q) * q)


@njit(cache=True, nogil=True, error_model="numpy")
def _omission(dist, far, too):
    p = (dist - far) / (too - far)
    if p != p:  # NaN: never dropped
        return 0.0
    return min(max(p, 0.0), 1.0)


class MovableRules(NamedTuple):
    """The sensor's rules for the 23 movables (ball, left_1..11, right_1..11), per ServerParams.

    ``qstep``: log-space quantisation step (``quantize_step``). ``max_length``: (23,) max
    observation length [m] (ball, players). ``visible_distance``: radius [m] of the anonymous
    close sightings. ``ident_far``/``ident_too_far``: (23,) [m] where the unum starts to be /
    is always dropped (inf for the ball); ``team_far``/``team_too_far``: (23,) [m] the same for
    the team name; ``ball_chg_far``/``ball_chg_too_far`` [m]: the same for the ball's changes.
    ``noise_rates``: (2,) (dist_noise_rate, focus_dist_noise_rate) of v19 gaussian_see, used
    where ``gaussian``.
    """

    qstep: float
    max_length: np.ndarray
    visible_distance: float
    ident_far: np.ndarray
    ident_too_far: np.ndarray
    team_far: np.ndarray
    team_too_far: np.ndarray
    ball_chg_far: float
    ball_chg_too_far: float
    noise_rates: np.ndarray
    gaussian: bool


class SeeDraws(NamedTuple):
    """The pre-drawn random numbers of one see of K observers, drawn as the numpy reference draws.

    ``normal``: (K, 23) standard normals of gaussian_see (any shape when not gaussian);
    ``uniform``: (2, K, 23) in [0, 1): [0] unum omission, [1] team name (players) or the
    ball's changes.
    """

    normal: np.ndarray
    uniform: np.ndarray


@njit(cache=True, nogil=True, error_model="numpy")
def see_movables(observers, world, rules, draws, out):
    """See the 23 movables from K observers, filling the (K, 23) arrays of ``out``.

    Args:
        observers: :class:`~.sensor.ObserverArrays` (K observers).
        world: :class:`~.sensor.WorldArrays` with (W, 23, 2) ``pos``/``vel`` and (W, 23)
            ``body``/``neck``; W = 1 is one world shared by all observers, otherwise observer
            k sees world k.
        rules: :class:`MovableRules`; draws: :class:`SeeDraws`.
        out: :class:`~.sensor.SightingArrays` of shape (K, 23), overwritten.

    Each may be the struct or a plain tuple of its fields (faster dispatch).
    """
    observers, world = ObserverArrays(*observers), WorldArrays(*world)
    rules, draws, out = MovableRules(*rules), SeeDraws(*draws), SightingArrays(*out)
    o_pos, o_vel, o_body, o_neck = observers.pos, observers.vel, observers.body, observers.neck
    half, obs_idx, focus_pos = observers.half_cone, observers.index, observers.focus_pos
    pos, vel, body, neck = world.pos, world.vel, world.body, world.neck
    shared = pos.shape[0] == 1
    max_len, vis_dist, qstep = rules.max_length, rules.visible_distance, rules.qstep
    ident_far, ident_too, team_far, team_too = rules.ident_far, rules.ident_too_far, rules.team_far, rules.team_too_far
    ball_chg_far, ball_chg_too = rules.ball_chg_far, rules.ball_chg_too_far
    use_gauss, gauss_rates = rules.gaussian, rules.noise_rates
    gauss_z, u = draws.normal, draws.uniform
    kind, dist, direction, dist_chg, dir_chg = out.kind, out.dist, out.dir, out.dist_chg, out.dir_chg
    ident, chg, body_dir, head_dir, team = out.ident, out.chg, out.body_dir, out.head_dir, out.team
    k_n = o_pos.shape[0]
    m_n = pos.shape[1]
    for k in range(k_n):
        wi = 0 if shared else k
        ox, oy = o_pos[k, 0], o_pos[k, 1]
        bk, nk = o_body[k], o_neck[k]
        for j in range(m_n):
            dx = pos[wi, j, 0] - ox
            dy = pos[wi, j, 1] - oy
            d = math.sqrt(dx * dx + dy * dy)
            a = _wrap(math.atan2(dy, dx) - bk)
            a = _wrap(a - nk)
            inside = abs(a) < half[k] and d < max_len[j]
            close = (not inside) and d <= vis_dist
            kd = 1 if inside else (2 if close else 0)
            if j == obs_idx[k]:
                kd = 0
            kind[k, j] = kd
            ident[k, j] = False
            chg[k, j] = False
            team[k, j] = False
            dist_chg[k, j] = _NAN
            dir_chg[k, j] = _NAN
            body_dir[k, j] = _NAN
            head_dir[k, j] = _NAN
            if kd == 0:
                dist[k, j] = _NAN
                direction[k, j] = _NAN
                continue
            # the default focus is the observer's own position: f == d bit for bit
            fx = pos[wi, j, 0] - focus_pos[k, 0]
            fy = pos[wi, j, 1] - focus_pos[k, 1]
            f = math.sqrt(fx * fx + fy * fy)
            if use_gauss:
                sigma = d * gauss_rates[0] + f * gauss_rates[1]
                noisy = max(0.0, d + sigma * gauss_z[k, j])
                if noisy == 0.0:
                    dd = 0.0
                else:
                    mag = math.floor(math.log10(abs(noisy)))
                    scale = 10.0 ** (5.0 - mag)
                    dd = np.rint(noisy * scale) / scale
            else:
                qd = _qlogexp(d + _EPS, qstep)
                qf = _qlogexp(f + _EPS, qstep)
                obsd = max(0.0, d - ((f - qf) + (d - qd)) / 2.0)
                dd = np.rint(obsd / 0.1) * 0.1
            dist[k, j] = dd
            direction[k, j] = np.rint(a * _RAD2DEG)
            if kd != 1:
                continue
            shown = not (u[0, k, j] < _omission(dd, ident_far[j], ident_too[j]))
            if j > 0:  # players: the team name first (beyond team_too_far_length it is dropped)
                t_shown = not (u[1, k, j] < _omission(dd, team_far[j], team_too[j]))
                team[k, j] = t_shown
                shown = shown and t_shown
            ident[k, j] = shown
            if j == 0:
                c = not (u[1, k, j] < _omission(dd, ball_chg_far, ball_chg_too))
            else:
                c = shown
            chg[k, j] = c
            if c:
                if d == 0.0:
                    dist_chg[k, j] = 0.0
                    dir_chg[k, j] = 0.0
                else:
                    vrx = vel[wi, j, 0] - o_vel[k, 0]
                    vry = vel[wi, j, 1] - o_vel[k, 1]
                    ex = dx / d
                    ey = dy / d
                    r = vrx * ex + vry * ey
                    w = ((vry * ex - vrx * ey) / d) * _RAD2DEG
                    if use_gauss:
                        dist_chg[k, j] = np.rint((r * dd / d) / 0.01) * 0.01
                    else:
                        dist_chg[k, j] = dd * (np.rint((r / d) / 0.02) * 0.02)
                    dir_chg[k, j] = 0.0 if w == 0.0 else np.rint(w / 0.1) * 0.1
            if shown and j > 0:
                bd = _wrap((body[wi, j] - bk) - nk)
                hd = _wrap(((body[wi, j] + neck[wi, j]) - bk) - nk)
                body_dir[k, j] = np.rint(bd * _RAD2DEG)
                head_dir[k, j] = np.rint(hd * _RAD2DEG)


class TrackerState(NamedTuple):
    """The slot arrays of K tracker rows x 23 slots (ball, left_1..11, right_1..11), global frame.

    ``pos`` (K, 23, 2) last seen position [m]; ``vel`` (K, 23, 2) velocity [m/cycle];
    ``body`` (K, 23) body angle [rad]; ``dist_error`` (K, 23) half-width of the seen distance's
    interval [m]; ``counts`` (4, K, 23) int32 pos_count, seen_pos_count, vel_count, body_count
    [cycles, capped at ``TrackRules.count_max`` = COUNT_MAX]; ``seen`` (K, 23) bool seen in this
    cycle's see; ``ident`` (K, 23) bool the last sighting showed the unum.
    """

    pos: np.ndarray
    vel: np.ndarray
    body: np.ndarray
    dist_error: np.ndarray
    counts: np.ndarray
    seen: np.ndarray
    ident: np.ndarray


class TrackRules(NamedTuple):
    """Constants of the association.

    ``qstep`` (quantize_step of the seen distances), ``gate_speed`` [m/cycle] (player_speed_max *
    (1 + player_rand)), ``team`` (23,) int64 side of each slot (-1 ball, 0 left, 1 right),
    ``count_max`` (COUNT_MAX: the never-seen count), ``sequential`` (librcsc's message order;
    else the 'global' association). ``unq_table`` (3, T): the seen distances ``k * 0.1`` as
    the sensor prints them (row 0) with their unquantised midpoint and half-width (rows 1, 2;
    :func:`unquantize_table`), a lookup for the sightings whose distance is exactly one of
    them (the others are unquantised directly: the same values).
    """

    qstep: float
    gate_speed: float
    team: np.ndarray
    count_max: int
    sequential: bool
    unq_table: np.ndarray


UNQ_TABLE_SIZE = 3001  # seen distances 0.0 .. 300.0 m in 0.1 m steps


def unquantize_table(qstep: float, size: int = UNQ_TABLE_SIZE) -> np.ndarray:
    """(3, size): distances ``k * 0.1`` (``rint(x / 0.1) * 0.1`` prints them) and their (midpoint, half-width) [m].

    Computed by the kernel's own :func:`_unquantize`, so a lookup equals the direct call bit for bit.
    """
    table = np.empty((3, size))
    for k in range(size):
        d = float(k) * 0.1
        table[0, k] = d
        table[1, k], table[2, k] = _unquantize(d, qstep)
    return table


class TrackedObservers(NamedTuple):
    """The K observers of a see as their trackers know them.

    Tracker ``rows`` (K,) int64, object ``index`` (K,) int64, believed ``pos`` (K, 2) [m] and
    ``vel`` (K, 2) [m/cycle] and head direction ``face`` (K,) [rad] (body + neck), global frame.
    """

    rows: np.ndarray
    index: np.ndarray
    pos: np.ndarray
    vel: np.ndarray
    face: np.ndarray


@njit(cache=True, nogil=True, error_model="numpy")
def _unquantize(seen, q):
    lo_arg = seen - 0.05
    if lo_arg <= 0.0:
        lo = 0.0
    else:
        lo = math.exp((np.rint(math.log(max(lo_arg, 1e-10)) / q) - 0.5) * q)
    hi = math.exp((np.rint(math.log(seen + 0.049999) / q) + 0.49999) * q)
    return (lo + hi) * 0.5, (hi - lo) * 0.5


@njit(cache=True, nogil=True, error_model="numpy")
def track_update(observers, sightings, state, rules, slot_out):
    """Fold one see of K observers into their tracker rows.

    Args:
        observers: :class:`TrackedObservers`: tracker ``rows`` (K,), object ``index``
            (K,), the believed ``pos`` (K, 2) [m] and ``vel`` (K, 2) [m/cycle] used to globalise
            and ``face`` (K,) head direction [rad], global frame.
        sightings: :class:`~.sensor.SightingArrays` (K, 23) of the see.
        state: :class:`TrackerState`, the slot arrays, updated in place.
        rules: :class:`TrackRules`; ``rules.sequential``: librcsc's order (message
            order, nearest free slot in the gate, else the first never-seen slot); otherwise
            the 'global' nearest-pairs-first rounds.
        slot_out: (K, 23) int64, the slot each sighting went to (-1: none), overwritten.

    Each struct may be passed as a plain tuple of its fields (faster dispatch).
    """
    observers, sightings = TrackedObservers(*observers), SightingArrays(*sightings)
    state, rules = TrackerState(*state), TrackRules(*rules)
    rows, obs_idx, self_pos = observers.rows, observers.index, observers.pos
    self_vel, face = observers.vel, observers.face
    kind, dist, direction, dist_chg, dir_chg = (sightings.kind, sightings.dist, sightings.dir, sightings.dist_chg,
                                                sightings.dir_chg)
    ident_in, chg_in, body_dir, team_in = sightings.ident, sightings.chg, sightings.body_dir, sightings.team
    t_pos, t_vel, t_body, t_err, counts, t_seen, t_ident = (state.pos, state.vel, state.body, state.dist_error,
                                                            state.counts, state.seen, state.ident)
    qstep, gate_speed, team, count_max, sequential = (rules.qstep, rules.gate_speed, rules.team, rules.count_max,
                                                      rules.sequential)
    unq_table = rules.unq_table
    unq_limit = (unq_table.shape[1] - 1) * 0.1
    k_n, m_n = kind.shape
    gx = np.zeros((k_n, m_n))
    gy = np.zeros((k_n, m_n))
    avg = np.zeros((k_n, m_n))
    err = np.zeros((k_n, m_n))
    cg = np.zeros((k_n, m_n))
    sg = np.zeros((k_n, m_n))
    taken = np.zeros((k_n, m_n), dtype=np.bool_)
    n_anon = 0
    for k in range(k_n):
        for j in range(m_n):
            slot_out[k, j] = -1
            if kind[k, j] == 0:
                continue
            d = dist[k, j]
            t = int(d * 10.0 + 0.5) if 0.0 <= d < unq_limit else -1
            if t >= 0 and unq_table[0, t] == d:
                a, e = unq_table[1, t], unq_table[2, t]
            else:
                a, e = _unquantize(d, qstep)
            g = direction[k, j] * (_PI / 180.0) + face[k]
            avg[k, j], err[k, j] = a, e
            cg[k, j], sg[k, j] = math.cos(g), math.sin(g)
            gx[k, j] = self_pos[k, 0] + a * cg[k, j]
            gy[k, j] = self_pos[k, 1] + a * sg[k, j]
            if j == 0 or ident_in[k, j]:
                slot_out[k, j] = j
                taken[k, j] = True
            else:
                n_anon += 1
        taken[k, obs_idx[k]] = True
        taken[k, 0] = True
    if n_anon > 0:
        # pairs (k, j) in row-major order, as the numpy reference enumerates them
        pr = np.empty(n_anon, dtype=np.int64)
        pj = np.empty(n_anon, dtype=np.int64)
        n = 0
        for k in range(k_n):
            for j in range(m_n):
                if kind[k, j] != 0 and j != 0 and not ident_in[k, j]:
                    pr[n] = k
                    pj[n] = j
                    n += 1
        cost = np.full((n_anon, m_n), np.inf)
        base = np.zeros((n_anon, m_n), dtype=np.bool_)
        for p in range(n_anon):
            k, j = pr[p], pj[p]
            row = rows[k]
            for s in range(m_n):
                ok = team[s] >= 0 and (kind[k, j] == 2 or not team_in[k, j] or team[s] == team[j])
                base[p, s] = ok
                if ok:
                    pc = counts[0, row, s]
                    gate = gate_speed * pc + 3.0 + 2.0 * t_err[row, s]
                    ddx = t_pos[row, s, 0] - gx[k, j]
                    ddy = t_pos[row, s, 1] - gy[k, j]
                    dd = math.hypot(ddx, ddy)
                    if dd <= gate and pc < count_max:
                        cost[p, s] = dd
        pending = np.ones(n_anon, dtype=np.bool_)
        if sequential:
            for p in range(n_anon):  # row-major = per observer, in message order
                k, j = pr[p], pj[p]
                bc, bs = np.inf, -1
                for s in range(m_n):
                    c = cost[p, s]
                    if c < bc and not taken[k, s]:
                        bc, bs = c, s
                if bs < 0:  # nothing remembered in the gate: the first never-seen slot it may take
                    for s in range(m_n):
                        if base[p, s] and not taken[k, s] and counts[0, rows[k], s] >= count_max:
                            bs = s
                            break
                if bs >= 0:
                    slot_out[k, j] = bs
                    taken[k, bs] = True
                pending[p] = False
        pick = np.empty(n_anon, dtype=np.int64)
        best = np.empty(n_anon)
        claim = np.empty((k_n, m_n))
        owner = np.empty((k_n, m_n), dtype=np.int64)
        for _round in range(0 if sequential else 8):
            n_live = 0
            n_pending = 0
            for k in range(k_n):
                for s in range(m_n):
                    claim[k, s] = np.inf
                    owner[k, s] = -1
            for p in range(n_anon):
                pick[p] = -1
                if not pending[p]:
                    continue
                n_pending += 1
                k = pr[p]
                bc, bs = np.inf, -1
                for s in range(m_n):
                    c = cost[p, s]
                    if c < bc and not taken[k, s]:
                        bc, bs = c, s
                if bs < 0:
                    continue
                pick[p] = bs
                best[p] = bc
                n_live += 1
                if bc < claim[k, bs]:  # strict: equal costs keep the first sighting
                    claim[k, bs] = bc
                    owner[k, bs] = p
            if n_live == 0:
                break
            n_win = 0
            for p in range(n_anon):
                if pick[p] >= 0 and owner[pr[p], pick[p]] == p:
                    slot_out[pr[p], pj[p]] = pick[p]
                    taken[pr[p], pick[p]] = True
                    pending[p] = False
                    n_win += 1
            if n_win == n_live:
                break
        for p in range(n_anon):  # nothing remembered in the gate: the first never-seen slot it may take
            if not pending[p]:
                continue
            k = pr[p]
            row = rows[k]
            bs = -1
            for s in range(m_n):
                if base[p, s] and not taken[k, s] and counts[0, row, s] >= count_max:
                    bs = s
                    break
            if bs >= 0:
                slot_out[k, pj[p]] = bs
                taken[k, bs] = True
    for k in range(k_n):
        row = rows[k]
        for j in range(m_n):
            s = slot_out[k, j]
            if s < 0:
                continue
            t_pos[row, s, 0] = gx[k, j]
            t_pos[row, s, 1] = gy[k, j]
            t_err[row, s] = err[k, j]
            counts[0, row, s] = 0
            counts[1, row, s] = 0
            t_seen[row, s] = True
            t_ident[row, s] = (j == 0) or ident_in[k, j]
            if chg_in[k, j]:
                a = avg[k, j]
                w = dir_chg[k, j] * (_PI / 180.0) * a
                dc = dist_chg[k, j]
                t_vel[row, s, 0] = dc * cg[k, j] - w * sg[k, j] + self_vel[k, 0]
                t_vel[row, s, 1] = dc * sg[k, j] + w * cg[k, j] + self_vel[k, 1]
                counts[2, row, s] = 0
            bd = body_dir[k, j]
            if bd == bd:
                t_body[row, s] = bd * (_PI / 180.0) + face[k]
                counts[3, row, s] = 0


@njit(cache=True, nogil=True, error_model="numpy")
def overlaps(pos, contact2, out):
    """Mark objects overlapping any other (squared centre distance < ``contact2``); any found."""
    n = pos.shape[0]
    found = False
    for i in range(n):
        out[i] = False
    for i in range(n):
        for j in range(i + 1, n):
            dx = pos[i, 0] - pos[j, 0]
            dy = pos[i, 1] - pos[j, 1]
            if dx * dx + dy * dy < contact2[i, j]:
                out[i] = True
                out[j] = True
                found = True
    return found


@njit(cache=True, nogil=True, error_model="numpy")
def tracker_tick(counts, seen, count_max):  # pragma: no cover - compiled
    """``Tracker.tick`` in place: every count + 1 (capped at ``count_max``), nothing seen yet."""
    c = counts.reshape(-1)
    for i in range(c.shape[0]):
        c[i] = min(c[i] + 1, count_max)
    s = seen.reshape(-1)
    for i in range(s.shape[0]):
        s[i] = False


@njit(cache=True, nogil=True, error_model="numpy")
def tracker_set_self(slot_pos, slot_vel, slot_body, counts, ident, observers, pos, vel, body):  # pragma: no cover
    """``Tracker.set_self`` in place: row r's own slot ``observers[r]`` gets the exact pose, counts 0."""
    for r in range(observers.shape[0]):
        o = observers[r]
        slot_pos[r, o, 0], slot_pos[r, o, 1] = pos[o, 0], pos[o, 1]
        slot_vel[r, o, 0], slot_vel[r, o, 1] = vel[o, 0], vel[o, 1]
        slot_body[r, o] = body[o]
        for k in range(counts.shape[0]):
            counts[k, r, o] = 0
        ident[r, o] = True
