"""rcssserver parameters (names and v19.0.0 defaults for player type 0).

Units: metres, metres/cycle, degrees unless stated; one cycle = 100 ms.
Values mirror the server's own ``server_param`` / ``player_type 0`` messages
(``../shared/data/rcssserver/server_params.txt``).
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

__all__ = ["ServerParams", "coerce_config", "load_server_conf", "RCSSSERVER_SERVER_PARAM", "rcssserver_server_param"]


@dataclass(frozen=True, kw_only=True)
class ServerParams:
    """rcssserver 19 parameters used by the field, the referee and the sensor.

    Field names are rcssserver's. Construct with keywords, from a Mapping with
    :meth:`from_mapping`, or from a ``server.conf`` file with :meth:`from_server_conf`.

    Example:
        >>> p = ServerParams()
        >>> p.ball_decay, p.quantize_step, p.game_cycles
        (0.94, 0.1, 6000)
        >>> ServerParams.from_mapping({"ball_decay": 0.9}).ball_decay
        0.9
        >>> ServerParams.from_mapping({"bal_decay": 0.9})
        Traceback (most recent call last):
        ...
        ValueError: ServerParams: unknown config keys ['bal_decay']; known keys: [...]
    """

    # --- pitch (fixed in rcssserver, exposed for documentation) ---
    pitch_length: float = 105.0  # [m]
    pitch_width: float = 68.0  # [m]
    goal_width: float = 14.02  # [m]
    # --- time ---
    half_time: int = 300  # [s]; 300 s * 10 cycles/s = 3000 cycles per half
    nr_normal_halfs: int = 2
    simulator_step: int = 100  # [ms]
    kick_off_wait: int = 100  # [cycles] unused in synch play; restarts are immediate
    # --- ball ---
    ball_size: float = 0.085  # [m]
    ball_decay: float = 0.94
    ball_rand: float = 0.05
    ball_speed_max: float = 3.0  # [m/cycle]
    ball_accel_max: float = 2.7  # [m/cycle^2]
    stopped_ball_vel: float = 0.01  # [m/cycle]
    # --- player (type 0) ---
    player_size: float = 0.3  # [m]
    player_decay: float = 0.4
    player_rand: float = 0.1
    player_speed_max: float = 1.05  # [m/cycle]
    player_accel_max: float = 1.0  # [m/cycle^2]
    dash_power_rate: float = 0.006
    inertia_moment: float = 5.0
    kickable_margin: float = 0.7  # [m]
    kick_power_rate: float = 0.027
    kick_rand: float = 0.1
    maxpower: float = 100.0
    minpower: float = -100.0
    maxmoment: float = 180.0  # [deg]
    minmoment: float = -180.0  # [deg]
    maxneckang: float = 90.0  # [deg]
    minneckang: float = -90.0  # [deg]
    maxneckmoment: float = 180.0  # [deg]
    minneckmoment: float = -180.0  # [deg]
    min_dash_power: float = 0.0  # v19: no backward dash
    max_dash_power: float = 100.0
    min_dash_angle: float = -180.0  # [deg]
    max_dash_angle: float = 180.0  # [deg]
    dash_angle_step: float = 1.0  # [deg] dash directions are rounded to multiples of it (0: any)
    side_dash_rate: float = 0.4
    back_dash_rate: float = 0.7
    slowness_on_top_for_left_team: float = 1.0  # dash divisor for y < 0
    slowness_on_top_for_right_team: float = 1.0
    # --- stamina (rcssserver 19 Player::updateStamina) ---
    stamina_max: float = 8000.0
    stamina_inc_max: float = 45.0  # [per cycle]
    stamina_capacity: float = 130600.0  # recovery available per half (< 0: unlimited)
    extra_stamina: float = 50.0  # dash power allowed beyond stamina 0
    effort_init: float = 1.0
    effort_min: float = 0.6
    effort_dec: float = 0.005
    effort_dec_thr: float = 0.3  # of stamina_max
    effort_inc: float = 0.01
    effort_inc_thr: float = 0.6  # of stamina_max
    recover_init: float = 1.0
    recover_dec: float = 0.002
    recover_dec_thr: float = 0.3  # of stamina_max
    recover_min: float = 0.5
    # --- tackle and fouls ---
    tackle_dist: float = 2.0  # [m] in front of the body
    tackle_back_dist: float = 0.0  # [m] behind
    tackle_width: float = 1.25  # [m] half width
    tackle_exponent: float = 6.0
    tackle_cycles: int = 10  # lockout after a tackle
    tackle_power_rate: float = 0.027
    max_tackle_power: float = 100.0
    max_back_tackle_power: float = 0.0
    tackle_rand_factor: float = 2.0
    foul_exponent: float = 10.0
    foul_cycles: int = 5
    foul_detect_probability: float = 0.5
    catchable_area_l: float = 1.2  # [m]
    catchable_area_w: float = 1.0  # [m]
    catch_probability: float = 1.0
    catch_ban_cycle: int = 5  # [cycles]
    min_catch_angle: float = -90.0  # [deg] the catch direction relative to the body
    max_catch_angle: float = 90.0
    # --- visual sensor ---
    visible_angle: float = 90.0  # [deg] base angle; narrow x2/3, normal x4/3, wide x2
    visible_distance: float = 3.0  # [m] anonymous sighting radius outside the cone
    quantize_step: float = 0.1  # log-space step, ball and players
    quantize_step_l: float = 0.01  # log-space step, flags and goals
    player_max_observation_length: float = 125.096  # [m]
    ball_max_observation_length: float = 125.096  # [m]
    flag_max_observation_length: float = 125.096  # [m]
    unum_far_length: float = 20.0  # [m]
    unum_too_far_length: float = 40.0  # [m]
    team_far_length: float = 125.096  # [m]
    team_too_far_length: float = 125.096  # [m]
    ball_vel_far_length: float = 20.0  # [m]
    ball_vel_too_far_length: float = 40.0  # [m]
    flag_chg_far_length: float = 20.0  # [m]
    flag_chg_too_far_length: float = 40.0  # [m]
    dist_noise_rate: float = 0.0125  # gaussian_see, movables
    focus_dist_noise_rate: float = 0.0125
    land_dist_noise_rate: float = 0.00125  # gaussian_see, landmarks
    land_focus_dist_noise_rate: float = 0.00125
    max_focus_dist: float = 40.0  # [m] change_focus clamp (rcssserver constant)

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"ServerParams.{f.name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise ValueError(f"ServerParams.{f.name} must be finite, got {value!r}")
        positive = (
            "ball_size", "player_size", "player_speed_max", "ball_speed_max", "visible_angle",
            "quantize_step", "quantize_step_l", "half_time", "simulator_step",
        )
        for name in positive:
            if getattr(self, name) <= 0:
                raise ValueError(f"ServerParams.{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("ball_decay", "player_decay"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"ServerParams.{name} must be in [0, 1], got {getattr(self, name)!r}")
        if self.minneckang > self.maxneckang:
            raise ValueError("ServerParams.minneckang must be <= maxneckang")

    @property
    def half_cycles(self) -> int:
        """Cycles per half (half_time [s] * 1000 / simulator_step [ms])."""
        return int(round(self.half_time * 1000 / self.simulator_step))

    @property
    def game_cycles(self) -> int:
        """Cycles per normal game (all normal halves)."""
        return self.half_cycles * self.nr_normal_halfs

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> ServerParams:
        """Build from a Mapping; unknown keys raise ``ValueError`` naming them."""
        return coerce_config(cls, data)

    @classmethod
    def from_server_conf(cls, path: str | os.PathLike[str], *, strict: bool = False) -> ServerParams:
        """Read a rcssserver-style ``server.conf`` (``server::name = value`` lines).

        Keys this project does not model are ignored unless ``strict`` (then they raise).
        A malformed line raises ``ValueError`` with the file, line number and text.
        """
        values = load_server_conf(path)
        known = {f.name: f for f in fields(cls)}
        kwargs: dict[str, Any] = {}
        unknown = []
        for key, (lineno, raw) in values.items():
            if key not in known:
                unknown.append(key)
                continue
            kwargs[key] = _parse_number(raw, f"{path}:{lineno}: {key}")
        if strict and unknown:
            raise ValueError(f"{path}: keys not modelled by ServerParams: {sorted(unknown)}")
        return cls(**kwargs)

    def replace(self, **changes: Any) -> ServerParams:
        """Return a copy with fields changed (unknown names raise)."""
        return coerce_config(type(self), {**dataclasses.asdict(self), **changes})


# rcssserver 19.0.0's ``(server_param ...)`` as a game log carries it: every name, in the server's
# order, with the values of the real synch-mode game helios_games/game1 (compiled-in defaults
# except the switches a logged synch game sets: synch_mode, game/text logging, connect_wait,
# game_over_wait, nr_extra_halfs, penalty_shoot_outs, auto_mode); log folders reset to "./".
# Booleans are 0/1 as the server writes them; strings are unquoted here.
RCSSSERVER_SERVER_PARAM: dict[str, int | float | str] = {
    "audio_cut_dist": 50, "auto_mode": 1, "back_dash_rate": 0.7, "back_passes": 1, "ball_accel_max": 2.7,
    "ball_decay": 0.94, "ball_rand": 0.05, "ball_size": 0.085, "ball_speed_max": 3, "ball_stuck_area": 3,
    "ball_weight": 0.2, "catch_ban_cycle": 5, "catch_probability": 1, "catchable_area_l": 1.2,
    "catchable_area_w": 1, "ckick_margin": 1, "clang_advice_win": 1, "clang_define_win": 1, "clang_del_win": 1,
    "clang_info_win": 1, "clang_mess_delay": 50, "clang_mess_per_cycle": 1, "clang_meta_win": 1,
    "clang_rule_win": 1, "clang_win_size": 300, "coach": 0, "coach_msg_file": '', "coach_port": 6001,
    "coach_w_referee": 0, "connect_wait": 1200, "control_radius": 2, "dash_angle_step": 1,
    "dash_power_rate": 0.006, "dist_noise_rate": 0.0125, "drop_ball_time": 100, "effort_dec": 0.005,
    "effort_dec_thr": 0.3, "effort_inc": 0.01, "effort_inc_thr": 0.6, "effort_init": 1, "effort_min": 0.6,
    "extra_half_time": 100, "extra_stamina": 50, "fixed_teamname_l": '', "fixed_teamname_r": '',
    "focus_dist_noise_rate": 0.0125, "forbid_kick_off_offside": 1, "foul_cycles": 5,
    "foul_detect_probability": 0.5, "foul_exponent": 10, "free_kick_faults": 1, "freeform_send_period": 20,
    "freeform_wait_period": 600, "fullstate_l": 0, "fullstate_r": 0, "game_log_compression": 0,
    "game_log_dated": 1, "game_log_dir": './', "game_log_fixed": 1, "game_log_fixed_name": 'game',
    "game_log_version": 6, "game_logging": 1, "game_over_wait": 20, "goal_width": 14.02, "goalie_max_moves": 2,
    "golden_goal": 0, "half_time": 300, "hear_decay": 1, "hear_inc": 1, "hear_max": 1,
    "illegal_defense_dist_x": 16.5, "illegal_defense_duration": 20, "illegal_defense_number": 0,
    "illegal_defense_width": 40.32, "inertia_moment": 5, "keepaway": 0, "keepaway_length": 20,
    "keepaway_log_dated": 1, "keepaway_log_dir": './', "keepaway_log_fixed": 0,
    "keepaway_log_fixed_name": 'rcssserver', "keepaway_logging": 1, "keepaway_start": -1, "keepaway_width": 20,
    "kick_off_wait": 100, "kick_power_rate": 0.027, "kick_rand": 0.1, "kick_rand_factor_l": 1,
    "kick_rand_factor_r": 1, "kickable_margin": 0.7, "land_dist_noise_rate": 0.00125,
    "land_focus_dist_noise_rate": 0.00125, "landmark_file": '~/.rcssserver-landmark.xml',
    "log_date_format": '%Y%m%d%H%M%S-', "log_times": 0, "max_back_tackle_power": 0, "max_catch_angle": 90,
    "max_dash_angle": 180, "max_dash_power": 100, "max_goal_kicks": 3, "max_monitors": -1,
    "max_tackle_power": 100, "maxmoment": 180, "maxneckang": 90, "maxneckmoment": 180, "maxpower": 100,
    "min_catch_angle": -90, "min_dash_angle": -180, "min_dash_power": 0, "minmoment": -180, "minneckang": -90,
    "minneckmoment": -180, "minpower": -100, "nr_extra_halfs": 0, "nr_normal_halfs": 2,
    "offside_active_area_size": 2.5, "offside_kick_margin": 9.15, "olcoach_port": 6002, "old_coach_hear": 0,
    "pen_allow_mult_kicks": 1, "pen_before_setup_wait": 10, "pen_coach_moves_players": 1, "pen_dist_x": 42.5,
    "pen_max_extra_kicks": 5, "pen_max_goalie_dist_x": 14, "pen_nr_kicks": 5, "pen_random_winner": 0,
    "pen_ready_wait": 10, "pen_setup_wait": 70, "pen_taken_wait": 150, "penalty_shoot_outs": 0,
    "player_accel_max": 1, "player_decay": 0.4, "player_rand": 0.1, "player_size": 0.3,
    "player_speed_max": 1.05, "player_speed_max_min": 0.75, "player_weight": 60, "point_to_ban": 5,
    "point_to_duration": 20, "port": 6000, "prand_factor_l": 1, "prand_factor_r": 1, "profile": 0,
    "proper_goal_kicks": 0, "quantize_step": 0.1, "quantize_step_l": 0.01, "record_messages": 0,
    "recover_dec": 0.002, "recover_dec_thr": 0.3, "recover_init": 1, "recover_min": 0.5, "recv_step": 10,
    "red_card_probability": 0, "say_coach_cnt_max": 128, "say_coach_msg_size": 128, "say_msg_size": 10,
    "send_comms": 0, "send_step": 150, "send_vi_step": 100, "sense_body_step": 100, "side_dash_rate": 0.4,
    "simulator_step": 100, "slow_down_factor": 1, "slowness_on_top_for_left_team": 1,
    "slowness_on_top_for_right_team": 1, "stamina_capacity": 130600, "stamina_inc_max": 45, "stamina_max": 8000,
    "start_goal_l": 0, "start_goal_r": 0, "stopped_ball_vel": 0.01, "synch_micro_sleep": 1, "synch_mode": 1,
    "synch_offset": 60, "synch_see_offset": 0, "tackle_back_dist": 0, "tackle_cycles": 10, "tackle_dist": 2,
    "tackle_exponent": 6, "tackle_power_rate": 0.027, "tackle_rand_factor": 2, "tackle_width": 1.25,
    "team_actuator_noise": 0, "team_l_start": '', "team_r_start": '', "text_log_compression": 0,
    "text_log_dated": 1, "text_log_dir": './', "text_log_fixed": 1, "text_log_fixed_name": 'game',
    "text_logging": 1, "use_offside": 1, "verbose": 0, "visible_angle": 90, "visible_distance": 3,
    "wind_ang": 0, "wind_dir": 0, "wind_force": 0, "wind_none": 0, "wind_rand": 0, "wind_random": 0,
}


def rcssserver_server_param(params: ServerParams | Mapping[str, Any] | None = None) -> dict[str, int | float | str]:
    """The full rcssserver 19 ``server_param`` name -> value table, with ``params`` where it has the name.

    Names of ``params`` that are not rcssserver server parameters (the per-player-type
    observation lengths, ``pitch_length``, ``max_focus_dist``, ...) are ignored here; they
    belong to ``player_type`` lines (``ss2d_env.core.player_types``) or to no log line at all.
    """
    out = dict(RCSSSERVER_SERVER_PARAM)
    if params is None:
        return out
    values = dataclasses.asdict(params) if isinstance(params, ServerParams) else dict(params)
    for name, value in values.items():
        if name in out:
            if isinstance(value, bool):
                value = int(value)
            out[name] = value
    return out


def _parse_number(raw: str, where: str) -> float | int:
    text = raw.strip().strip("'\"")
    low = text.lower()
    if low in ("true", "on"):
        return 1
    if low in ("false", "off"):
        return 0
    try:
        number = float(text)
    except ValueError:
        raise ValueError(f"{where}: expected a number, got {raw!r}") from None
    return int(number) if number.is_integer() and "." not in text and "e" not in low else number


def load_server_conf(path: str | os.PathLike[str]) -> dict[str, tuple[int, str]]:
    """Parse ``[server::|player::]name = value`` lines; return ``name -> (line, value)``.

    Blank lines and ``#`` comments are skipped; any other line without ``=`` raises.
    """
    out: dict[str, tuple[int, str]] = {}
    with open(path, encoding="utf-8") as fh:
        for lineno, line in enumerate(fh, 1):
            text = line.split("#", 1)[0].strip()
            if not text:
                continue
            if "=" not in text:
                raise ValueError(f"{path}:{lineno}: expected 'name = value', got {line.rstrip()!r}")
            key, value = (part.strip() for part in text.split("=", 1))
            key = key.split("::", 1)[-1]
            if not key or not value or not key.replace("_", "").isalnum():
                raise ValueError(f"{path}:{lineno}: expected 'name = value', got {line.rstrip()!r}")
            out[key] = (lineno, value)
    return out


def coerce_config(cls: type, data: Any, **overrides: Any) -> Any:
    """Return ``cls`` from an instance, a Mapping (e.g. a spec-JSON dict) or None, plus overrides.

    A partial config changes only the fields it names: a nested dataclass field given as a
    Mapping (``match={"communication": False}``) is merged onto that field's value (the
    instance's, else the field's default), recursively, so the other fields keep their defaults.
    The same field given twice with different values (in the Mapping ``data`` and as a keyword)
    is an error naming both; keywords on an instance replace its fields (``dataclasses.replace``).
    Unknown keys raise ``ValueError`` listing the known ones.
    """
    from_instance = isinstance(data, cls)
    if data is None:
        base: dict[str, Any] = {}
    elif from_instance:
        if not overrides:
            return data
        base = {f.name: getattr(data, f.name) for f in fields(cls)}
    elif isinstance(data, Mapping):
        base = dict(data)
    else:
        raise TypeError(f"{cls.__name__}: expected {cls.__name__}, a Mapping or None, got {type(data).__name__}")
    known = {f.name: f for f in fields(cls)}
    unknown = sorted((set(base) | set(overrides)) - set(known))
    if unknown:
        raise ValueError(f"{cls.__name__}: unknown config keys {unknown}; known keys: {sorted(known)}")
    if not from_instance:
        for name, value in overrides.items():
            if name in base:
                _check_no_conflict(f"{cls.__name__}.{name}", base[name], value)
    merged = dict(base)
    for name, value in overrides.items():
        old = merged.get(name)
        merged[name] = {**old, **value} if isinstance(old, Mapping) and isinstance(value, Mapping) else value
    for name, value in list(merged.items()):
        target = _dataclass_type(known[name].type)
        if target is not None and isinstance(value, Mapping):
            start = getattr(data, name) if from_instance else _field_default(known[name])
            if not isinstance(start, target):
                start = None
            merged[name] = coerce_config(target, start, **value) if start is not None else coerce_config(target, value)
        elif isinstance(value, list) and isinstance(known[name].default, tuple):
            merged[name] = tuple(value)
    return cls(**merged)


def _field_default(f: dataclasses.Field) -> Any:
    """A dataclass field's default value (None if it has none)."""
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:  # type: ignore[misc]
        return f.default_factory()  # type: ignore[misc]
    return None


def _check_no_conflict(where: str, a: Any, b: Any) -> None:
    """Refuse one field given two different values (recursing into Mappings: disjoint keys merge)."""
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        for key in set(a) & set(b):
            _check_no_conflict(f"{where}.{key}", a[key], b[key])
        return
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        a, b = tuple(a), tuple(b)
    if isinstance(a, Mapping) or isinstance(b, Mapping) or a != b:
        raise ValueError(f"{where} is given twice: {a!r} in the config and {b!r} as a keyword; give it once")


def _dataclass_type(ftype: Any) -> type | None:
    if isinstance(ftype, str):
        return _DATACLASS_NAMES.get(ftype.split("|")[0].strip())
    return ftype if dataclasses.is_dataclass(ftype) else None


# Names of config dataclasses that may appear as (string) annotations of nested fields.
_DATACLASS_NAMES: dict[str, type] = {"ServerParams": ServerParams}


def register_config_type(cls: type) -> type:
    """Make ``cls`` resolvable as a nested config field annotation (decorator)."""
    _DATACLASS_NAMES[cls.__name__] = cls
    return cls
