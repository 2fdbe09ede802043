"""rcssserver heterogeneous player types: ``player_param`` (the delta ranges) and the 18 ``player_type``s.

rcssserver 19 makes type 0 the default player (the ``server_param`` values) and draws types
1..player_types-1 at start-up. For each type it draws, in this order, one uniform value per
trade-off from ``[delta_min, delta_max]`` (a range with min == max gives min without a draw):

=============================================  ==============================================
draw                                           sets
=============================================  ==============================================
player_speed_max_delta                         player_speed_max, stamina_inc_max (*factor)
player_decay_delta                             player_decay, inertia_moment (*factor)
dash_power_rate_delta                          dash_power_rate, player_size (*factor)
new_dash_power_rate_delta                      dash_power_rate, stamina_inc_max (*factor)
kickable_margin_delta                          kickable_margin, kick_rand (*factor)
extra_stamina_delta                            extra_stamina, effort_max, effort_min (*factors)
kick_power_rate_delta                          kick_power_rate, foul_detect_probability
catchable_area_l_stretch in [min, max]         catchable_area_l_stretch
=============================================  ==============================================

A draw whose result is out of range (a non-positive speed, decay, ...) restarts the type; so does
a type whose real top speed ``maxpower * dash_power_rate * effort_max / (1 - player_decay)`` is
outside ``(player_speed_max_min - eps, player_speed_max + eps)``; after 1000 failed trials the
type is the default. The observation parameters (``unum_far_length`` ... noise rates) are the
same for every type. This module reimplements that rule with a seeded ``numpy.random.Generator``:
the types follow the server's distribution, but the draws are **not** bit-identical to the
server's (it uses a std::mt19937 with std::uniform_real_distribution), so a given
``random_seed`` does not reproduce a real server's types. To reproduce a real game, copy the
``player_type`` lines of its log (``RcgHeader.player_types``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from .params import ServerParams, rcssserver_server_param

__all__ = ["PlayerParams", "PlayerType", "PLAYER_TYPE_NAMES", "default_player_type", "generate_player_types",
           "TypeArrays", "TYPE_ARRAY_FIELDS", "TYPE_ASSIGNMENTS", "assign_player_types",
           "player_type_from_mapping"]

_EPS = 1.0e-10  # rcssserver's EPS in the real-speed check
_MAX_TRIAL = 1000
_PITCH_DIAGONAL = math.hypot(105.0, 68.0)  # rcssserver's maximum_dist_in_pitch (125.096 m)


@dataclass(frozen=True, kw_only=True)
class PlayerParams:
    """rcssserver 19 ``player_param`` (names and compiled-in defaults, in the server's order).

    ``random_seed`` -1 means "unseeded" in the server; the log then carries the seed it drew.
    """

    allow_mult_default_type: int = 0
    catchable_area_l_stretch_max: float = 1.3
    catchable_area_l_stretch_min: float = 1.0
    dash_power_rate_delta_max: float = 0.0
    dash_power_rate_delta_min: float = 0.0
    effort_max_delta_factor: float = -0.004
    effort_min_delta_factor: float = -0.004
    extra_stamina_delta_max: float = 50.0
    extra_stamina_delta_min: float = 0.0
    foul_detect_probability_delta_factor: float = 0.0
    inertia_moment_delta_factor: float = 25.0
    kick_power_rate_delta_max: float = 0.0
    kick_power_rate_delta_min: float = 0.0
    kick_rand_delta_factor: float = 1.0
    kickable_margin_delta_max: float = 0.1
    kickable_margin_delta_min: float = -0.1
    new_dash_power_rate_delta_max: float = 0.0008
    new_dash_power_rate_delta_min: float = -0.0012
    new_stamina_inc_max_delta_factor: float = -6000.0
    player_decay_delta_max: float = 0.1
    player_decay_delta_min: float = -0.1
    player_size_delta_factor: float = -100.0
    player_speed_max_delta_max: float = 0.0
    player_speed_max_delta_min: float = 0.0
    player_types: int = 18
    pt_max: int = 1
    random_seed: int = -1
    stamina_inc_max_delta_factor: float = 0.0
    subs_max: int = 3

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"PlayerParams.{f.name} must be a finite number, got {value!r}")
        if not 1 <= self.player_types <= 1000 or int(self.player_types) != self.player_types:
            raise ValueError(f"PlayerParams.player_types must be an integer in 1..1000, got {self.player_types!r}")

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> PlayerParams:
        """From a logged ``player_param`` dict (unknown names raise ``ValueError``)."""
        known = {f.name: f for f in fields(cls)}
        unknown = sorted(set(data) - set(known))
        if unknown:
            raise ValueError(f"PlayerParams: unknown names {unknown}")
        kw = {k: (int(v) if known[k].type in ("int", int) else float(v)) for k, v in data.items()}
        return cls(**kw)

    def as_dict(self) -> dict[str, int | float]:
        """Name -> value in the server's order (the ``(player_param ...)`` line)."""
        return dataclasses.asdict(self)


@dataclass(frozen=True, kw_only=True)
class PlayerType:
    """One heterogeneous type; field names and order are those of rcssserver 19's ``player_type`` line."""

    id: int
    player_speed_max: float
    stamina_inc_max: float
    player_decay: float
    inertia_moment: float
    dash_power_rate: float
    player_size: float
    kickable_margin: float
    kick_rand: float
    extra_stamina: float
    effort_max: float
    effort_min: float
    kick_power_rate: float
    foul_detect_probability: float
    catchable_area_l_stretch: float
    unum_far_length: float = 20.0
    unum_too_far_length: float = 40.0
    team_far_length: float = _PITCH_DIAGONAL
    team_too_far_length: float = _PITCH_DIAGONAL
    player_max_observation_length: float = _PITCH_DIAGONAL
    ball_vel_far_length: float = 20.0
    ball_vel_too_far_length: float = 40.0
    ball_max_observation_length: float = _PITCH_DIAGONAL
    flag_chg_far_length: float = 20.0
    flag_chg_too_far_length: float = 40.0
    flag_max_observation_length: float = _PITCH_DIAGONAL
    dist_noise_rate: float = 0.0125
    focus_dist_noise_rate: float = 0.0125
    land_dist_noise_rate: float = 0.00125
    land_focus_dist_noise_rate: float = 0.00125

    # --- derived values (as librcsc's PlayerType computes them) ---
    def real_speed_max(self, maxpower: float = 100.0) -> float:
        """Top speed reachable by dashing at full power with full effort [m/cycle]."""
        return maxpower * self.dash_power_rate * self.effort_max / (1.0 - self.player_decay)

    def kickable_area(self, ball_size: float = 0.085) -> float:
        """Distance (centre to centre) within which the ball is kickable [m]."""
        return self.player_size + self.kickable_margin + ball_size

    def catchable_area_l(self, base: float = 1.2) -> float:
        """Goalie catchable area length of this type [m]."""
        return base * self.catchable_area_l_stretch

    def stamina_cost_at_max_speed(self) -> float:
        """Stamina per cycle spent to hold ``player_speed_max`` minus the recovery (server's print)."""
        return self.player_speed_max * (1.0 - self.player_decay) / self.dash_power_rate - self.stamina_inc_max

    def as_dict(self) -> dict[str, int | float]:
        """Name -> value in the ``(player_type ...)`` line's order (``id`` first)."""
        return dataclasses.asdict(self)


PLAYER_TYPE_NAMES = tuple(f.name for f in fields(PlayerType))


def _sp_values(server: ServerParams | Mapping[str, Any] | None) -> tuple[dict, dict]:
    """(server_param table, observation fields) from a ServerParams / mapping / None."""
    table = rcssserver_server_param(server)
    if isinstance(server, ServerParams):
        extra = dataclasses.asdict(server)
    else:
        extra = dict(server or {})
    obs = {name: float(extra[name]) for name in PLAYER_TYPE_NAMES[15:] if name in extra}
    if "dist_noise_rate" not in obs:
        for name in ("dist_noise_rate", "focus_dist_noise_rate", "land_dist_noise_rate",
                     "land_focus_dist_noise_rate"):
            obs[name] = float(table[name])
    return table, obs


def default_player_type(server: ServerParams | Mapping[str, Any] | None = None, type_id: int = 0) -> PlayerType:
    """Type 0: the server_param values (rcssserver's ``HeteroPlayer::setDefault``)."""
    sp, obs = _sp_values(server)
    return PlayerType(
        id=type_id, player_speed_max=float(sp["player_speed_max"]), stamina_inc_max=float(sp["stamina_inc_max"]),
        player_decay=float(sp["player_decay"]), inertia_moment=float(sp["inertia_moment"]),
        dash_power_rate=float(sp["dash_power_rate"]), player_size=float(sp["player_size"]),
        kickable_margin=float(sp["kickable_margin"]), kick_rand=float(sp["kick_rand"]),
        extra_stamina=float(sp["extra_stamina"]), effort_max=float(sp["effort_init"]),
        effort_min=float(sp["effort_min"]), kick_power_rate=float(sp["kick_power_rate"]),
        foul_detect_probability=float(sp["foul_detect_probability"]), catchable_area_l_stretch=1.0, **obs)


def _delta(rng: np.random.Generator, lo: float, hi: float) -> float:
    if lo == hi:
        return float(lo)  # the server returns min without a draw
    lo, hi = min(lo, hi), max(lo, hi)
    return float(rng.uniform(lo, hi))


def _draw_type(type_id: int, sp: dict, obs: dict, pp: PlayerParams, rng: np.random.Generator) -> PlayerType:
    for _ in range(_MAX_TRIAL):
        d = _delta(rng, pp.player_speed_max_delta_min, pp.player_speed_max_delta_max)
        speed_max = sp["player_speed_max"] + d
        stamina_inc = sp["stamina_inc_max"] + d * pp.stamina_inc_max_delta_factor
        if speed_max <= 0.0 or stamina_inc <= 0.0:
            continue
        d = _delta(rng, pp.player_decay_delta_min, pp.player_decay_delta_max)
        decay = sp["player_decay"] + d
        inertia = sp["inertia_moment"] + d * pp.inertia_moment_delta_factor
        if decay <= 0.0 or inertia < 0.0:
            continue
        d = _delta(rng, pp.dash_power_rate_delta_min, pp.dash_power_rate_delta_max)
        dash_rate = sp["dash_power_rate"] + d
        size = sp["player_size"] + d * pp.player_size_delta_factor
        if dash_rate <= 0.0 or size <= 0.0:
            continue
        d = _delta(rng, pp.new_dash_power_rate_delta_min, pp.new_dash_power_rate_delta_max)
        dash_rate = sp["dash_power_rate"] + d
        stamina_inc = sp["stamina_inc_max"] + d * pp.new_stamina_inc_max_delta_factor
        if dash_rate <= 0.0 or stamina_inc <= 0.0:
            continue
        d = _delta(rng, pp.kickable_margin_delta_min, pp.kickable_margin_delta_max)
        margin = sp["kickable_margin"] + d
        kick_rand = sp["kick_rand"] + d * pp.kick_rand_delta_factor
        if margin <= 0.0 or kick_rand < 0.0:
            continue
        d = _delta(rng, pp.extra_stamina_delta_min, pp.extra_stamina_delta_max)
        extra = sp["extra_stamina"] + d
        effort_max = sp["effort_init"] + d * pp.effort_max_delta_factor
        effort_min = sp["effort_min"] + d * pp.effort_min_delta_factor
        if extra < 0.0 or effort_max <= 0.0 or effort_min <= 0.0:
            continue
        d = _delta(rng, pp.kick_power_rate_delta_min, pp.kick_power_rate_delta_max)
        kick_power_rate = sp["kick_power_rate"] + d
        foul = sp["foul_detect_probability"] + d * pp.foul_detect_probability_delta_factor
        stretch = _delta(rng, pp.catchable_area_l_stretch_min, pp.catchable_area_l_stretch_max)
        t = PlayerType(id=type_id, player_speed_max=speed_max, stamina_inc_max=stamina_inc, player_decay=decay,
                       inertia_moment=inertia, dash_power_rate=dash_rate, player_size=size, kickable_margin=margin,
                       kick_rand=kick_rand, extra_stamina=extra, effort_max=effort_max, effort_min=effort_min,
                       kick_power_rate=kick_power_rate, foul_detect_probability=foul,
                       catchable_area_l_stretch=stretch, **obs)
        real = t.real_speed_max(float(sp["maxpower"]))
        if sp["player_speed_max_min"] - _EPS < real < speed_max + _EPS:
            return t
    return dataclasses.replace(default_player_type(sp | obs), id=type_id)


def generate_player_types(server: ServerParams | Mapping[str, Any] | None = None,
                          player_param: PlayerParams | Mapping[str, Any] | None = None, *,
                          seed: int | np.random.Generator | None = None) -> list[PlayerType]:
    """Type 0 (default) and types 1..player_types-1 drawn by rcssserver's rule (see the module doc).

    ``seed`` (an int or a Generator) defaults to ``player_param.random_seed`` when that is >= 0,
    else 0. The draws are reproducible for a seed but not bit-identical to the server's RNG.
    """
    pp = player_param if isinstance(player_param, PlayerParams) else PlayerParams.from_mapping(player_param or {})
    if isinstance(seed, np.random.Generator):
        rng = seed
    else:
        rng = np.random.default_rng(seed if seed is not None else max(pp.random_seed, 0))
    sp, obs = _sp_values(server)
    sp = {k: (float(v) if isinstance(v, (int, float)) else v) for k, v in sp.items()}
    types = [default_player_type(server)]
    for i in range(1, int(pp.player_types)):
        types.append(_draw_type(i, sp, obs, pp, rng))
    return types


def player_type_from_mapping(data: Mapping[str, Any], server: ServerParams | Mapping[str, Any] | None = None
                             ) -> PlayerType:
    """A PlayerType from a logged ``player_type`` dict; names it lacks come from type 0 of ``server``."""
    base = default_player_type(server).as_dict()
    unknown = sorted(set(data) - set(base))
    if unknown:
        raise ValueError(f"player_type: unknown names {unknown}")
    values = {**base, **{k: v for k, v in data.items()}}
    values["id"] = int(values["id"])
    return PlayerType(**{k: (v if k == "id" else float(v)) for k, v in values.items()})


# --------------------------------------------------------------------------- types per player
TYPE_ARRAY_FIELDS = ("player_speed_max", "stamina_inc_max", "player_decay", "inertia_moment", "dash_power_rate",
                     "player_size", "kickable_margin", "kick_rand", "extra_stamina", "effort_max", "effort_min",
                     "kick_power_rate", "foul_detect_probability", "catchable_area_l_stretch")
TYPE_ASSIGNMENTS = ("helios", "random", "default")
# the order in which a HELIOS coach hands out its fastest types (measured on the real game0, game1,
# game7: the goalie keeps type 0, unum 11 gets the fastest, then 2, 3, 10, 9, 6, 4, 5, 7, 8)
_HELIOS_PRIORITY = (11, 2, 3, 10, 9, 6, 4, 5, 7, 8)


@dataclass(frozen=True)
class TypeArrays:
    """The type constants of every object as arrays (23,), object order ball, l1..l11, r1..r11.

    ``ids`` (23,) the type id of each player (-1 for the ball, whose row holds type 0's values so
    that whole-array formulas need no mask). Every other field is the :class:`PlayerType` field of
    the same name (units as there: m, m/cycle, per cycle).
    """

    ids: np.ndarray
    player_speed_max: np.ndarray
    stamina_inc_max: np.ndarray
    player_decay: np.ndarray
    inertia_moment: np.ndarray
    dash_power_rate: np.ndarray
    player_size: np.ndarray
    kickable_margin: np.ndarray
    kick_rand: np.ndarray
    extra_stamina: np.ndarray
    effort_max: np.ndarray
    effort_min: np.ndarray
    kick_power_rate: np.ndarray
    foul_detect_probability: np.ndarray
    catchable_area_l_stretch: np.ndarray

    @classmethod
    def build(cls, types, ids) -> TypeArrays:
        """From a list of :class:`PlayerType` (index = id) and the 22 players' type ids.

        Raises ``ValueError`` for a wrong shape or an id with no type.
        """
        ids = np.asarray(ids)
        if ids.shape != (22,):
            raise ValueError(f"TypeArrays: need 22 player type ids, got shape {ids.shape}")
        if not np.issubdtype(ids.dtype, np.integer) or ids.min() < 0 or ids.max() >= len(types):
            raise ValueError(f"TypeArrays: player type ids must be integers in 0..{len(types) - 1}, "
                             f"got {ids.tolist()}")
        full = np.concatenate([[0], ids]).astype(np.int64)
        kw = {name: np.array([float(getattr(types[t], name)) for t in full]) for name in TYPE_ARRAY_FIELDS}
        full[0] = -1
        return cls(ids=full, **kw)

    @classmethod
    def default(cls, server: ServerParams | Mapping[str, Any] | None = None) -> TypeArrays:
        """Every player of type 0 (the server_param values)."""
        return cls.build([default_player_type(server)], np.zeros(22, dtype=np.int64))


def assign_player_types(types, how: str = "helios", rng: np.random.Generator | None = None) -> np.ndarray:
    """The 22 players' type ids (l1..l11, r1..r11), as a team's coach would choose them.

    ``"helios"``: the goalie (unum 1) keeps type 0; the ten fastest other types (by
    ``real_speed_max``) go to unums 11, 2, 3, 10, 9, 6, 4, 5, 7, 8 in that order, each type once per
    team (``pt_max`` 1), as the HELIOS coach did in the real game0/game1/game7. ``"random"``: the
    goalie type 0, the others a random draw of distinct types from 1.. (``rng`` needed).
    ``"default"``: every player type 0. Both teams get the same rule (different draws for random).
    """
    if how not in TYPE_ASSIGNMENTS:
        raise ValueError(f"player type assignment must be one of {TYPE_ASSIGNMENTS}, got {how!r}")
    ids = np.zeros(22, dtype=np.int64)
    hetero = [t for t in types[1:]]
    if how == "default" or len(hetero) < 10:
        return ids
    for side in range(2):
        if how == "helios":
            ranked = sorted(hetero, key=lambda t: (-t.real_speed_max(), t.id))[:10]
            chosen = [t.id for t in ranked]
        else:
            if rng is None:
                raise ValueError("assign_player_types('random') needs an rng")
            chosen = [int(i) for i in rng.choice([t.id for t in hetero], size=10, replace=False)]
        for unum, tid in zip(_HELIOS_PRIORITY, chosen):
            ids[11 * side + unum - 1] = tid
    return ids
