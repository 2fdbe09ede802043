"""Whole see messages: landmarks, ball, players and lines in rcssserver order.

:func:`see_full` runs the vectorised sensor for K observers, each with its own world
(shapes (K, 23, ...)) or a shared one, and :func:`message_objects` turns one observer's
result into the parsed form of ``../shared/data/rcssserver/FORMAT.md`` (``objects[]``);
:func:`format_see` gives the raw ``(see t ...)`` text.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import kernels
from .params import ServerParams
from .sensor import (
    CLOSE,
    LINE_NAMES,
    SEEN,
    Landmarks,
    LineSightings,
    ObserverArrays,
    SeeRules,
    SightingArrays,
    Sightings,
    WorldArrays,
    default_landmarks,
    half_cone_rad,
    see_lines,
    see_objects,
)

__all__ = ["SeeBatch", "see_full", "message_objects", "format_see", "fmt_num", "token_text"]

N_OBJECTS = 23  # ball, left_1..11, right_1..11


@dataclass
class SeeBatch:
    """Sensor output for K observers: landmarks (K, 55), movables (K, 23), lines (K, 4).

    ``ball`` (K, 1) and ``players`` (K, 22) are views of ``movables``.
    """

    landmarks: Sightings | None
    movables: Sightings
    lines: LineSightings | None
    observer_index: np.ndarray  # (K,) 1..22 index into the 23-object order

    @property
    def ball(self) -> Sightings:
        """The ball column of ``movables`` (K, 1)."""
        return _slice(self.movables, slice(0, 1))

    @property
    def players(self) -> Sightings:
        """The 22 player columns of ``movables`` (K, 22), left_1..11 then right_1..11."""
        return _slice(self.movables, slice(1, None))


def see_full(
    params: ServerParams,
    rng: np.random.Generator,
    *,
    observer_index: np.ndarray,
    pos: np.ndarray,
    vel: np.ndarray,
    body: np.ndarray,
    neck: np.ndarray,
    view_width: np.ndarray,
    focus_dist: np.ndarray | None = None,
    focus_dir: np.ndarray | None = None,
    gaussian: bool = False,
    with_landmarks: bool = True,
    landmarks: Landmarks | None = None,
) -> SeeBatch:
    """See everything from K observers.

    Args:
        observer_index: (K,) object index of each observer (1..22, ball is 0).
        pos, vel: (23, 2) shared or (K, 23, 2) per-observer true positions [m] / velocities
            [m/cycle] in the global frame, object order ball, left_1..11, right_1..11.
        body, neck: (23,) or (K, 23) body (global) and neck (relative) angles [rad].
        view_width: (K,) 0 narrow, 1 normal, 2 wide.
        focus_dist, focus_dir: (K,) focus point distance [m] and direction relative to the head
            [rad]; None = default focus (the observer itself).
        gaussian: v19 gaussian_see instead of quantisation.
    """
    idx = np.asarray(observer_index, dtype=np.int64)
    k = idx.shape[0]
    pos = np.asarray(pos, dtype=np.float64)
    vel = np.asarray(vel, dtype=np.float64)
    body = np.asarray(body, dtype=np.float64)
    neck = np.asarray(neck, dtype=np.float64)
    rows = np.arange(k)
    if pos.ndim == 2:
        o_pos, o_vel, o_body, o_neck = pos[idx], vel[idx], body[idx], neck[idx]
    else:
        o_pos, o_vel = pos[rows, idx], vel[rows, idx]
        o_body, o_neck = body[rows, idx], neck[rows, idx]
    half = _half_cones(params)[np.asarray(view_width, dtype=np.int64)]  # half_cone_rad, tabled per width
    focus_pos = o_pos  # the default focus: the observer itself
    fd = None if focus_dist is None else np.asarray(focus_dist, dtype=np.float64)
    if fd is not None and fd.any():  # any focus not 0 (NaN counts, as != 0 would)
        fa = o_body + o_neck + np.asarray(focus_dir, dtype=np.float64)
        focus_pos = o_pos + fd[:, None] * np.stack([np.cos(fa), np.sin(fa)], axis=1)
    observers = ObserverArrays(idx, o_pos, o_vel, o_body, o_neck, half, focus_pos)
    gaussian = bool(gaussian)
    if with_landmarks:
        lm = landmarks or default_landmarks()
        s_land = see_objects(observers, WorldArrays(lm.pos), _landmark_rules(params)[gaussian], rng)
    else:
        s_land = None
    # ball and players in one call: the ball always shows its "identity", its changes follow
    # ball_vel_far/too_far; a player's unum, changes and body/head follow unum_far/too_far
    if kernels.AVAILABLE:
        world = WorldArrays(pos[None], vel[None], body[None], neck[None]) if pos.ndim == 2 else \
            WorldArrays(pos, vel, body, neck)
        s_all = _see_movables_compiled(params, rng, observers, world, gaussian)
    else:
        exclude = np.zeros((k, N_OBJECTS), dtype=bool)
        exclude[rows, idx] = True
        s_all = see_objects(observers, WorldArrays(pos, vel, body, neck), _movable_see_rules(params)[gaussian], rng,
                            exclude=exclude)
        s_all.body_dir[:, 0] = np.nan
        s_all.head_dir[:, 0] = np.nan
    lines = see_lines(o_pos, o_body, o_neck, params) if with_landmarks else None
    return SeeBatch(s_land, s_all, lines, idx)


_CHG_FOLLOWS = np.r_[False, np.ones(N_OBJECTS - 1, dtype=bool)]


def _per_params(fn):
    """Cache ``fn(params)`` per ServerParams object (hashing a 70-field dataclass costs ~3 us)."""
    cache: dict[int, tuple] = {}

    def wrapper(p: ServerParams):
        hit = cache.get(id(p))
        if hit is None or hit[0] is not p:
            hit = cache[id(p)] = (p, fn(p))
            if len(cache) > 64:
                cache.pop(next(iter(cache)))
        return hit[1]

    wrapper.__doc__ = fn.__doc__
    return wrapper


@_per_params
def _half_cones(p: ServerParams) -> np.ndarray:
    """(3,) :func:`half_cone_rad` of the narrow, normal and wide view [rad]."""
    return half_cone_rad(np.arange(3), p)


@_per_params
def _max_lengths(p: ServerParams) -> np.ndarray:
    out = np.full(N_OBJECTS, p.player_max_observation_length)
    out[0] = p.ball_max_observation_length
    return out


@_per_params
def _team_lengths(p: ServerParams):
    far = np.full(N_OBJECTS, p.team_far_length)
    too = np.full(N_OBJECTS, p.team_too_far_length)
    far[0] = too[0] = np.inf  # the ball has no team
    return far, too


@_per_params
def _ident_lengths(p: ServerParams):
    far = np.full(N_OBJECTS, p.unum_far_length)
    too = np.full(N_OBJECTS, p.unum_too_far_length)
    far[0] = too[0] = np.inf
    return far, too


@_per_params
def _landmark_rules(p: ServerParams) -> dict[bool, SeeRules]:
    """The numpy reference's rules for the 55 landmarks, without / with gaussian_see."""
    plain = SeeRules(p.quantize_step_l, p.flag_max_observation_length, p.visible_distance, (np.inf, np.inf),
                     chg_far=(p.flag_chg_far_length, p.flag_chg_too_far_length))
    return {False: plain, True: plain._replace(gaussian=(p.land_dist_noise_rate, p.land_focus_dist_noise_rate))}


@_per_params
def _movable_see_rules(p: ServerParams) -> dict[bool, SeeRules]:
    """The numpy reference's rules for the 23 movables, without / with gaussian_see."""
    plain = SeeRules(p.quantize_step, _max_lengths(p), p.visible_distance, _ident_lengths(p),
                     chg_far=(p.ball_vel_far_length, p.ball_vel_too_far_length), chg_follows_ident=_CHG_FOLLOWS,
                     team_far=_team_lengths(p))
    return {False: plain, True: plain._replace(gaussian=(p.dist_noise_rate, p.focus_dist_noise_rate))}


@_per_params
def _movable_rules(p: ServerParams) -> dict[bool, tuple]:
    """The compiled kernel's rules for the 23 movables, without / with gaussian_see."""
    far, too = _ident_lengths(p)
    tfar, ttoo = _team_lengths(p)
    plain = kernels.MovableRules(p.quantize_step, _max_lengths(p), p.visible_distance, far, too, tfar, ttoo,
                                 p.ball_vel_far_length, p.ball_vel_too_far_length,
                                 np.array([p.dist_noise_rate, p.focus_dist_noise_rate]), False)
    # plain tuples: numba types them in C (see kernels' docstring)
    return {False: tuple(plain), True: tuple(plain._replace(gaussian=True))}


_NO_NORMALS = np.zeros((1, 1))


def _see_movables_compiled(params: ServerParams, rng: np.random.Generator, observers: ObserverArrays,
                           world: WorldArrays, gaussian: bool) -> Sightings:
    """The numba kernel for ball + players; the same random draws in the same order as numpy.

    ``world``: (W, 23, ...) arrays, W = 1 for one world shared by all observers.
    """
    shape = (len(observers.index), N_OBJECTS)
    z = rng.standard_normal(shape) if gaussian else _NO_NORMALS
    draws = (z, rng.random((2,) + shape))  # SeeDraws(normal, uniform)
    out = SightingArrays.empty(shape)
    # the structs as plain tuples: the fast numba dispatch (see kernels' docstring)
    kernels.see_movables(tuple(observers), tuple(world), _movable_rules(params)[gaussian], draws, tuple(out))
    return Sightings(*out)


def _slice(s: Sightings, sl: slice) -> Sightings:
    return Sightings(s.kind[:, sl], s.dist[:, sl], s.dir[:, sl], s.dist_chg[:, sl], s.dir_chg[:, sl],
                     s.ident[:, sl], s.chg[:, sl], s.body_dir[:, sl], s.head_dir[:, sl],
                     None if s.team is None else s.team[:, sl])


def fmt_num(x: float) -> str:
    """C++ default stream formatting of a double (6 significant digits, ``%g``)."""
    return "%g" % x


def fmt_int(x: float) -> str:
    """An integer token (directions are printed as ints: never ``-0``)."""
    return str(int(x))


def _num(x: float) -> float | int:
    """The parsed JSON form of a printed token (integers become ints, -0 becomes 0)."""
    text = fmt_num(x)
    value = float(text)
    if value == 0.0:
        return 0
    return int(value) if ("." not in text and "e" not in text) else value


def _entry(name, kind, s: Sightings, k, j, *, tokens: bool, extra=None):
    e = {"name": name, "kind": kind}
    if extra:
        e.update(extra)
    e["dist"] = s.dist[k, j]
    e["dir"] = s.dir[k, j]
    if s.chg[k, j]:
        e["dist_chg"] = s.dist_chg[k, j]
        e["dir_chg"] = s.dir_chg[k, j]
    if s.body_dir is not None and s.ident[k, j] and not np.isnan(s.body_dir[k, j]):
        e["body_dir"] = s.body_dir[k, j]
        e["head_dir"] = s.head_dir[k, j]
    if not tokens:
        for key in ("dist", "dir", "dist_chg", "dir_chg", "body_dir", "head_dir"):
            if key in e:
                e[key] = _num(e[key])
        if "unum" in e:
            e["unum"] = int(e["unum"])
    return e


def message_objects(
    batch: SeeBatch,
    k: int,
    *,
    team_names: tuple[str, str] = ("TeamA", "TeamB"),
    goalies: tuple[int, int] = (1, 1),
    landmarks: Landmarks | None = None,
    tokens: bool = False,
) -> list[dict]:
    """Observer ``k``'s see message as ``objects[]`` (FORMAT.md), in server order.

    With ``tokens`` the numbers are left as doubles (for exact string formatting with
    :func:`fmt_num`); otherwise they are parsed as a reader of the message would.
    """
    lm = landmarks or default_landmarks()
    out: list[dict] = []
    if batch.landmarks is not None:
        s = batch.landmarks
        for j in np.nonzero(s.kind[k])[0]:
            if s.kind[k, j] == SEEN:
                out.append(_entry(lm.names[j], lm.kinds[j], s, k, j, tokens=tokens))
            else:
                cname = "G" if lm.kinds[j] == "goal" else "F"
                out.append(_entry(cname, "close_" + lm.kinds[j], s, k, j, tokens=tokens))
    s = batch.ball
    if s.kind[k, 0] == SEEN:
        out.append(_entry("b", "ball", s, k, 0, tokens=tokens))
    elif s.kind[k, 0] == CLOSE:
        out.append(_entry("B", "close_ball", s, k, 0, tokens=tokens))
    if tokens and s.kind[k, 0]:
        out[-1]["_slot"] = 0
    s = batch.players
    for j in np.nonzero(s.kind[k])[0]:
        if s.kind[k, j] == CLOSE:
            out.append(_entry("P", "close_player", s, k, j, tokens=tokens))
            continue
        side = 0 if j < 11 else 1
        unum = j % 11 + 1
        team = team_names[side]
        if s.team is not None and not s.team[k, j]:
            out.append(_entry("p", "player", s, k, j, tokens=tokens))
            if tokens:
                out[-1]["_slot"] = int(j) + 1
            continue
        if s.ident[k, j]:
            goalie = unum == goalies[side]
            name = f'p "{team}" {unum}' + (" goalie" if goalie else "")
            extra = {"team": team, "unum": int(unum)}
            if goalie:
                extra["goalie"] = True
        else:
            name = f'p "{team}"'
            extra = {"team": team}
        out.append(_entry(name, "player", s, k, j, tokens=tokens, extra=extra))
        if tokens:
            out[-1]["_slot"] = int(j) + 1
    lines = batch.lines
    for j in (np.nonzero(lines.seen[k])[0] if lines is not None else ()):
        d, a = lines.dist[k, j], lines.dir[k, j]
        out.append({"name": LINE_NAMES[j], "kind": "line", "dist": d if tokens else _num(d),
                    "dir": a if tokens else _num(a)})
    return out


_TOKEN_ORDER = ("dist", "dir", "dist_chg", "dir_chg", "body_dir", "head_dir")
_INT_TOKENS = frozenset(("dir", "body_dir", "head_dir"))


def token_text(obj: dict, key: str) -> str:
    """The printed text of token ``key`` of a :func:`message_objects` entry."""
    return fmt_int(obj[key]) if key in _INT_TOKENS else fmt_num(obj[key])


def format_see(cycle: int, objects: list[dict]) -> str:
    """The raw ``(see T ((name) dist dir ...) ...)`` text of :func:`message_objects` (tokens=True)."""
    parts = [f"(see {cycle}"]
    for o in objects:
        vals = " ".join(token_text(o, key) for key in _TOKEN_ORDER if key in o)
        parts.append(f" (({o['name']}) {vals})")
    return "".join(parts) + ")"
