"""The rcssserver 19 visual sensor as pure, vectorised numpy functions.

Specification: ``../shared/data/rcssserver/SENSOR_NOTES.md`` sections 2.1-2.6. Everything is
in the global rcssserver frame (metres, +x towards the right goal, +y "down"); angles are
radians inside the maths and integer degrees in the tokens, relative to the observer's head
(``body + neck``), positive towards +y.

Bit-exactness: rcssserver uses glibc's ``log``/``exp``/``atan2``. numpy's SIMD versions differ
from glibc in the last ulp for a fraction of inputs. Tokens only change when a value lies
within an ulp of a rounding boundary, so every element whose intermediate lands within 1e-7
of a boundary is recomputed with :mod:`math` (glibc); ``exp`` of a quantised log is a table
built with :func:`math.exp`. The result is libm-identical at numpy speed.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from typing import NamedTuple

import numpy as np

from .fastmath import clip
from .params import ServerParams

__all__ = [
    "VIEW_WIDTHS", "VIEW_CONE_DEG", "SEE_PERIOD", "NARROW", "NORMAL", "WIDE",
    "ABSENT", "SEEN", "CLOSE", "Landmarks", "default_landmarks", "Sightings", "LineSightings",
    "ObserverArrays", "WorldArrays", "SeeRules", "SightingArrays", "VIEW_CONE_FACTOR", "LINE_NAMES", "LINE_NORMAL_RAD",
    "half_cone_rad", "wrap_rad", "advance_see_counter", "quantize", "see_objects", "see_lines", "observed_distance",
    "omission_probability",
]

NARROW, NORMAL, WIDE = 0, 1, 2
VIEW_WIDTHS = ("narrow", "normal", "wide")
# full view cone = visible_angle x factor in synch-see mode (the one definition of the cone table)
VIEW_CONE_FACTOR = (2.0 / 3.0, 4.0 / 3.0, 2.0)
VIEW_CONE_DEG = tuple(ServerParams.visible_angle * f for f in VIEW_CONE_FACTOR)  # (60, 120, 180) [deg]
SEE_PERIOD = (1, 2, 3)  # a see every N cycles
_CONE_FACTOR = np.array(VIEW_CONE_FACTOR)
_SEE_PERIOD = np.array(SEE_PERIOD)

ABSENT, SEEN, CLOSE = 0, 1, 2  # Sightings.kind values; CLOSE = anonymous (B)/(P)/(F)/(G)

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_EPS = 1e-10  # rcssserver adds it before the log
_FRAGILE = 1e-7  # distance to a rounding boundary below which the glibc path is used


_DEG2RAD = _PI / 180.0
_RAD2DEG = 180.0 / _PI


def deg2rad(deg):
    """Degrees -> radians as rcssserver converts: ``deg * (pi / 180)`` (measured, to the ulp)."""
    return deg * _DEG2RAD


def rad2deg(rad):
    """Radians -> degrees as rcssserver converts: ``rad * (180 / pi)`` (measured, to the ulp)."""
    return rad * _RAD2DEG


def half_cone_rad(view_width, params: ServerParams | None = None):
    """Half of the view cone [rad] for view-width index/indices (0 narrow, 1 normal, 2 wide)."""
    base = deg2rad((params or _DEFAULT_PARAMS).visible_angle)
    return base * _CONE_FACTOR[np.asarray(view_width, dtype=np.int64)] * 0.5


def advance_see_counter(counter: np.ndarray, view_width: np.ndarray) -> np.ndarray:
    """One cycle of the synch-see schedule (SENSOR_NOTES 2.1), in place; returns who sees.

    Every player's counter grows by one; reaching N (1/2/3 for narrow/normal/wide, the width
    in force now) sends a see and resets it to 0. A width change never resets the counter.
    """
    counter += 1
    due = counter >= _SEE_PERIOD[view_width]
    counter[due] = 0
    return due


def wrap_rad(a):
    """Normalise angle(s) to [-pi, pi] (-pi is kept, as the server does) (rcssserver's normalize_angle, one wrap)."""
    a = np.asarray(a, dtype=np.float64)
    a = np.where(a > _PI, a - _TWO_PI, a)
    return np.where(a < -_PI, a + _TWO_PI, a)


def quantize(v, q):
    """``rint(v / q) * q``: round half to even, sign of zero kept (numpy rint does both)."""
    return np.rint(np.asarray(v, dtype=np.float64) / q) * q


@lru_cache(maxsize=8)
def _exp_table(q: float) -> tuple[int, np.ndarray]:
    """exp(k*q) with glibc for every k a distance in [0, 300] m can quantise to."""
    lo = int(math.floor(math.log(_EPS) / q)) - 2
    hi = int(math.ceil(math.log(300.0) / q)) + 2
    return lo, np.array([math.exp(float(k) * q) for k in range(lo, hi + 1)])


def _quantized_log_exp(x: np.ndarray, q: float) -> np.ndarray:
    """``exp(rint(log(x) / q) * q)`` bit-identical to glibc (x > 0)."""
    ln = np.log(x)
    t = ln / q
    frac = t - np.floor(t)
    fragile = np.abs(frac - 0.5) < _FRAGILE
    if fragile.any():
        idx = np.nonzero(fragile)
        ln[idx] = [math.log(v) for v in x[idx]]
        t = ln / q
    k = np.rint(t)
    lo, table = _exp_table(q)
    ki = k.astype(np.int64) - lo
    if ki.min(initial=0) < 0 or ki.max(initial=0) >= len(table):
        return np.exp(k * q)  # out of the tabulated range: only for absurd distances
    return table[ki]


def observed_distance(d, f, q):
    """Quantised distance before the 0.1 m rounding (SENSOR_NOTES 2.3), focus term included.

    ``d``: distance to the object [m]; ``f``: distance from the focus point to the object [m]
    (``f = d`` with the default focus); ``q``: log-space step (0.1 movables, 0.01 landmarks).

    Example (SENSOR_NOTES' worked example, flag ``f c t`` 18.4192 m away):
        >>> float(quantize(observed_distance(18.4192, 18.4192, 0.01), 0.1))
        18.400000000000002
        >>> "%g" % quantize(observed_distance(8.7545, 8.7545, 0.1), 0.1)
        '9'
    """
    d = np.asarray(d, dtype=np.float64)
    f = np.asarray(f, dtype=np.float64)
    qd = _quantized_log_exp(d + _EPS, q)
    qf = _quantized_log_exp(f + _EPS, q)
    return np.maximum(0.0, d - ((f - qf) + (d - qd)) / 2.0)


def omission_probability(dist, far: float, too_far: float):
    """P(information dropped) = clamp((D - far) / (too_far - far), 0, 1) on reported D [m]."""
    with np.errstate(divide="ignore", invalid="ignore"):
        p = (np.asarray(dist, dtype=np.float64) - far) / (too_far - far)
    # NaN: absent object or far = too_far = inf (never dropped); +-inf: a step at far
    return clip(np.where(np.isnan(p), 0.0, p), 0.0, 1.0)


def _exact_direction(dx, dy, body, neck, idx):
    th = np.array([math.atan2(y, x) for y, x in zip(dy[idx], dx[idx])])
    return wrap_rad(wrap_rad(th - body[idx]) - neck[idx])


@dataclass
class Sightings:
    """What K observers see of M point objects in one see (arrays of shape (K, M)).

    ``kind``: ABSENT / SEEN / CLOSE. ``dist`` [m] and ``dir`` [deg, integer valued, relative to
    the head] are set for SEEN and CLOSE. ``ident`` is True where the identity (unum for
    players) is shown; ``chg`` True where dist_chg [m/cycle] and dir_chg [deg/cycle] are shown;
    ``body_dir``/``head_dir`` [deg] are set where ``ident`` (players only). Absent values are NaN.
    """

    kind: np.ndarray
    dist: np.ndarray
    dir: np.ndarray
    dist_chg: np.ndarray
    dir_chg: np.ndarray
    ident: np.ndarray
    chg: np.ndarray
    body_dir: np.ndarray | None = None
    head_dir: np.ndarray | None = None
    team: np.ndarray | None = None  # (K, M) bool: the team name is shown (players)

    def arrays(self) -> SightingArrays:
        """The same arrays as a :class:`SightingArrays` (what the compiled kernels take).

        A missing ``team`` reads as "shown" everywhere; a missing ``body_dir``/``head_dir`` as NaN.
        """
        shape = self.kind.shape
        team = self.team if self.team is not None else np.ones(shape, dtype=bool)
        body_dir = self.body_dir if self.body_dir is not None else np.full(shape, np.nan)
        head_dir = self.head_dir if self.head_dir is not None else np.full(shape, np.nan)
        return SightingArrays(self.kind, self.dist, self.dir, self.dist_chg, self.dir_chg, self.ident, self.chg,
                              body_dir, head_dir, team)


class SightingArrays(NamedTuple):
    """:class:`Sightings` as a struct of (K, M) arrays, every field set (numba takes it as is).

    ``kind`` int8 (ABSENT / SEEN / CLOSE); ``dist`` [m]; ``dir`` [deg, relative to the head];
    ``dist_chg`` [m/cycle]; ``dir_chg`` [deg/cycle]; ``ident``, ``chg``, ``team`` bool (unum,
    changes, team name shown); ``body_dir``/``head_dir`` [deg, relative to the observer's head].
    Values not shown are NaN.
    """

    kind: np.ndarray
    dist: np.ndarray
    dir: np.ndarray
    dist_chg: np.ndarray
    dir_chg: np.ndarray
    ident: np.ndarray
    chg: np.ndarray
    body_dir: np.ndarray
    head_dir: np.ndarray
    team: np.ndarray

    @classmethod
    def empty(cls, shape: tuple[int, int]) -> SightingArrays:
        """Uninitialised outputs of the given (K, M) shape, for a kernel to fill."""
        e = np.empty
        return cls(e(shape, np.int8), e(shape), e(shape), e(shape), e(shape), e(shape, np.bool_),
                   e(shape, np.bool_), e(shape), e(shape), e(shape, np.bool_))


class ObserverArrays(NamedTuple):
    """The K observers of one see, global rcssserver frame (float64 arrays unless noted).

    ``index``: (K,) int64 object index of each observer (1..22; the ball is 0).
    ``pos``: (K, 2) position [m]; ``vel``: (K, 2) velocity [m/cycle].
    ``body``: (K,) body angle [rad], global; ``neck``: (K,) neck angle [rad], relative to the body.
    ``half_cone``: (K,) half of the view cone [rad] (:func:`half_cone_rad`).
    ``focus_pos``: (K, 2) focus point [m]; ``pos`` itself (the same object) for the default focus.
    """

    index: np.ndarray
    pos: np.ndarray
    vel: np.ndarray
    body: np.ndarray
    neck: np.ndarray
    half_cone: np.ndarray
    focus_pos: np.ndarray


class WorldArrays(NamedTuple):
    """True state of the M objects being seen, global rcssserver frame.

    One world for all observers (``pos`` (M, 2) or (1, M, 2), the others alike) or one per
    observer ((K, M, 2) / (K, M)). ``pos`` [m]; ``vel`` [m/cycle], None for landmarks (at rest);
    ``body`` [rad, global] and ``neck`` [rad, relative to the body], None where the objects
    have no body/head tokens (landmarks; the compiled kernel needs all four).
    """

    pos: np.ndarray
    vel: np.ndarray | None = None
    body: np.ndarray | None = None
    neck: np.ndarray | None = None


class SeeRules(NamedTuple):
    """The sensor's rules for one class of objects (numpy reference, :func:`see_objects`).

    ``qstep``: log-space quantisation step (``quantize_step`` or ``quantize_step_l``).
    ``max_length``: max observation length [m], scalar or (M,); ``visible_distance``: radius [m]
    of the anonymous (close) sightings.
    ``ident_far``: (far, too_far) lengths [m] for dropping the identity (unum); scalars or (M,).
    ``chg_far``: (far, too_far) [m] for dropping dist_chg/dir_chg of objects whose changes do not
    follow their identity (ball, landmarks); None = changes always follow the identity.
    ``chg_follows_ident``: bool or (M,) bool, which objects' changes go with the identity
    (players); None: all when ``chg_far`` is None, none otherwise.
    ``team_far``: (far, too_far) [m] for dropping the team name (and with it everything but
    distance and direction), scalars or (M,); None = always shown. Drawn from the second
    uniform of each element, which objects whose changes follow the identity do not otherwise use.
    ``gaussian``: (dist_noise_rate, focus_dist_noise_rate) for v19 gaussian_see, else None.
    """

    qstep: float
    max_length: float | np.ndarray
    visible_distance: float
    ident_far: tuple
    chg_far: tuple | None = None
    chg_follows_ident: bool | np.ndarray | None = None
    team_far: tuple | None = None
    gaussian: tuple[float, float] | None = None


def _wrap_fast(a: np.ndarray) -> np.ndarray:
    """``wrap_rad`` for arrays, in place where possible (same values, fewer temporaries)."""
    a -= (a > _PI) * _TWO_PI
    a += (a < -_PI) * _TWO_PI
    return a


def see_objects(observers: ObserverArrays, world: WorldArrays, rules: SeeRules, rng: np.random.Generator, *,
                exclude: np.ndarray | None = None) -> Sightings:
    """See M point objects from K observers (SENSOR_NOTES 2.2-2.6), the numpy reference.

    Args:
        observers: the K observers (``index`` is not used: see ``exclude``).
        world: the M objects' true state; ``vel`` None = landmarks (zero velocity); ``body``
            (and ``neck``, default 0) give the body_dir/head_dir tokens (players).
        rules: the sensor's rules for these objects (:class:`SeeRules`).
        rng: draws for the omissions and the gaussian noise, in this order: standard normals
            (K, M) if gaussian, then uniforms (2, K, M).
        exclude: (K, M) bool, objects never reported (the observer itself).
    """
    obs_pos = np.asarray(observers.pos, dtype=np.float64)
    k = obs_pos.shape[0]
    obj_pos = np.asarray(world.pos, dtype=np.float64)
    m = obj_pos.shape[-2]
    shape = (k, m)
    ox, oy = obs_pos[:, 0:1], obs_pos[:, 1:2]
    dx = obj_pos[..., 0] - ox
    dy = obj_pos[..., 1] - oy
    if dx.shape != shape:
        dx = np.broadcast_to(dx, shape).copy()
        dy = np.broadcast_to(dy, shape).copy()
    d = np.sqrt(dx * dx + dy * dy)
    body_c = np.asarray(observers.body, dtype=np.float64)[:, None]
    neck_c = np.asarray(observers.neck, dtype=np.float64)[:, None]
    a = np.arctan2(dy, dx)
    a -= body_c
    a = _wrap_fast(a)
    a -= neck_c
    a = _wrap_fast(a)
    half = np.asarray(observers.half_cone, dtype=np.float64)[:, None]
    # glibc atan2 where the token or the cone test sits on a boundary
    deg = a * _RAD2DEG
    frac = deg - np.floor(deg)
    fragile = (np.abs(frac - 0.5) < _FRAGILE) | (np.abs(np.abs(a) - half) < 1e-9)
    if fragile.any():
        idx = np.nonzero(fragile)
        bb = np.broadcast_to(body_c, shape)
        nb = np.broadcast_to(neck_c, shape)
        a[idx] = _exact_direction(dx, dy, bb, nb, idx)
        deg = a * _RAD2DEG
    in_cone = (np.abs(a) < half) & (d < rules.max_length)
    close = ~in_cone & (d <= rules.visible_distance)
    kind = (in_cone * SEEN + close * CLOSE).astype(np.int8)
    if exclude is not None:
        kind[exclude] = ABSENT
    visible = kind != ABSENT
    seen = kind == SEEN

    if observers.focus_pos is observers.pos:
        f = d  # the default focus: the observer itself (the same value, bit for bit)
    else:
        focus_pos = np.asarray(observers.focus_pos, dtype=np.float64)
        fx = obj_pos[..., 0] - focus_pos[:, 0:1]
        fy = obj_pos[..., 1] - focus_pos[:, 1:2]
        f = np.broadcast_to(np.sqrt(fx * fx + fy * fy), shape)

    gaussian = rules.gaussian
    if gaussian is None:
        dist = quantize(observed_distance(d, f, rules.qstep), 0.1)
    else:
        sigma = d * gaussian[0] + f * gaussian[1]
        noisy = np.maximum(0.0, d + sigma * rng.standard_normal(shape))
        dist = _round_sig6(noisy)
    dist[~visible] = np.nan
    direction = np.rint(deg)
    direction[~visible] = np.nan

    # identity and changes (random omissions on the reported distance)
    u = rng.random((2, k, m))
    ident = seen & ~(u[0] < omission_probability(dist, *rules.ident_far))
    team = None
    if rules.team_far is not None:
        team = seen & ~(u[1] < omission_probability(dist, *rules.team_far))
        ident &= team
    if rules.chg_far is None:
        chg = ident.copy()
    else:
        follows = False if rules.chg_follows_ident is None else np.asarray(rules.chg_follows_ident)
        chg_own = seen & ~(u[1] < omission_probability(dist, *rules.chg_far))
        chg = np.where(follows, ident, chg_own)

    obs_vel = np.asarray(observers.vel, dtype=np.float64)
    if world.vel is None:
        # 0.0 - v (not -v): a landmark's relative velocity of a still observer is +0, and the
        # sign of zero shows in the printed tokens
        vrx = 0.0 - obs_vel[:, 0:1]
        vry = 0.0 - obs_vel[:, 1:2]
    else:
        obj_vel = np.asarray(world.vel, dtype=np.float64)
        vrx = obj_vel[..., 0] - obs_vel[:, 0:1]
        vry = obj_vel[..., 1] - obs_vel[:, 1:2]
    with np.errstate(divide="ignore", invalid="ignore"):
        ex = dx / d
        ey = dy / d
        r = vrx * ex + vry * ey
        w = ((vry * ex - vrx * ey) / d) * _RAD2DEG
        if gaussian is None:
            dist_chg = dist * quantize(r / d, 0.02)
        else:
            dist_chg = quantize(r * dist / d, 0.01)
    dir_chg = quantize(w, 0.1)
    dir_chg[w == 0.0] = 0.0
    zero = d == 0.0
    if zero.any():
        dist_chg[zero] = 0.0
        dir_chg[zero] = 0.0
    nchg = ~chg
    dist_chg[nchg] = np.nan
    dir_chg[nchg] = np.nan

    out = Sightings(kind, dist, direction, dist_chg, dir_chg, ident, chg, team=team)
    if world.body is not None:
        obj_body = world.body
        on = 0.0 if world.neck is None else world.neck
        bdir = obj_body - body_c
        bdir -= neck_c
        hdir = obj_body + on - body_c
        hdir -= neck_c
        bdir = np.rint(_wrap_fast(np.broadcast_to(bdir, shape).copy()) * _RAD2DEG)
        hdir = np.rint(_wrap_fast(np.broadcast_to(hdir, shape).copy()) * _RAD2DEG)
        nid = ~ident
        bdir[nid] = np.nan
        hdir[nid] = np.nan
        out.body_dir = bdir
        out.head_dir = hdir
    return out


def _round_sig6(x: np.ndarray) -> np.ndarray:
    """Round to 6 significant digits, as C++ default stream output prints doubles."""
    with np.errstate(divide="ignore", invalid="ignore"):
        mag = np.floor(np.log10(np.abs(x)))
    mag = np.where(np.isfinite(mag), mag, 0.0)
    scale = 10.0 ** (5 - mag)
    return np.rint(x * scale) / scale


# ----------------------------------------------------------------------------- lines
LINE_NAMES = ("l l", "l r", "l t", "l b")
# outward normal direction of each line [rad]: left (-x), right (+x), top (-y), bottom (+y)
LINE_NORMAL_RAD = (_PI, 0.0, -_PI / 2.0, _PI / 2.0)
_LINE_NORMAL = np.array(LINE_NORMAL_RAD)


@dataclass
class LineSightings:
    """Lines seen by K observers: (K, 4) arrays in the order l, r, t, b (``LINE_NAMES``)."""

    seen: np.ndarray
    dist: np.ndarray
    dir: np.ndarray


def see_lines(obs_pos, body, neck, params: ServerParams | None = None) -> LineSightings:
    """Pitch lines along the gaze ray (SENSOR_NOTES 2.3): at most 1 inside the pitch, 2 outside.

    For each line, the normal points from the observer towards it (flipped when the observer is
    beyond the line); ``alpha = wrap((normal - body) - neck)``; a line is seen if
    ``|alpha| < 90 deg`` and the gaze ray meets the segment. Distance along the ray
    ``Q(exp(Q(ln|perp / cos alpha|, 0.01)), 0.1)``; direction ``rint(deg(alpha -+ pi/2))`` (the
    quarter turn is taken in radians before rounding, as rcssserver does: this decides ties).
    """
    p = params or _DEFAULT_PARAMS
    hl, hw = p.pitch_length / 2.0, p.pitch_width / 2.0
    obs_pos = np.asarray(obs_pos, dtype=np.float64)
    ox, oy = obs_pos[:, 0:1], obs_pos[:, 1:2]
    body = np.asarray(body, dtype=np.float64)[:, None]
    neck = np.asarray(neck, dtype=np.float64)[:, None]
    # signed offset from the observer to each line (line coordinate - own coordinate)
    p2l = np.concatenate([-hl - ox, hl - ox, -hw - oy, hw - oy], axis=1)
    beyond = np.concatenate([ox < -hl, ox > hl, oy < -hw, oy > hw], axis=1)
    normal = np.where(beyond, _LINE_NORMAL[None, :] + _PI, _LINE_NORMAL[None, :])
    normal = np.where(normal > _PI, normal - _TWO_PI, normal)
    alpha = wrap_rad(normal - body - neck)  # (K, 4)
    facing = np.abs(alpha) < _PI / 2.0
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        offset = p2l * np.tan(alpha)
    # where the gaze ray meets the line: y on the vertical lines, x on the horizontal ones
    hit = np.concatenate([oy - offset[:, 0:2], ox + offset[:, 2:4]], axis=1)
    limit = np.array([hw, hw, hl, hl])
    hits = facing & (hit >= -limit) & (hit <= limit)
    inside = (np.abs(ox[:, 0]) < hl) & (np.abs(oy[:, 0]) < hw)
    max_lines = np.where(inside, 1, 2)
    order = np.cumsum(hits, axis=1)
    seen = hits & (order <= max_lines[:, None])
    with np.errstate(divide="ignore", invalid="ignore"):
        ray = np.abs(p2l / np.cos(alpha))
    ray = np.where(seen, ray, 1.0)
    dist = quantize(_quantized_log_exp(ray + _EPS, p.quantize_step_l), 0.1)
    quarter = np.where(alpha > 0.0, alpha - _PI * 0.5, alpha + _PI * 0.5)
    direction = np.rint(quarter * _RAD2DEG)
    return LineSightings(seen, np.where(seen, dist, np.nan), np.where(seen, direction, np.nan))


# ----------------------------------------------------------------------------- landmarks
@dataclass(frozen=True)
class Landmarks:
    """The 55 rcssserver landmarks (53 flags + 2 goals) in server order, global frame [m]."""

    names: tuple[str, ...]
    kinds: tuple[str, ...]  # "flag" or "goal"
    pos: np.ndarray  # (55, 2)


@lru_cache(maxsize=1)
def default_landmarks() -> Landmarks:
    """The default rcssserver 19 landmark set (shipped as package data)."""
    text = resources.files("ss2d_env.core").joinpath("data/landmarks.json").read_text("utf-8")
    rows = sorted(json.loads(text)["landmarks"], key=lambda r: r["server_order"])
    pos = np.array([[r["x"], r["y"]] for r in rows], dtype=np.float64)
    pos.setflags(write=False)
    return Landmarks(tuple(r["name"] for r in rows), tuple(r["kind"] for r in rows), pos)


_DEFAULT_PARAMS = ServerParams()
