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

__all__ = ["ServerParams", "coerce_config", "load_server_conf"]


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
    stamina_max: float = 8000.0
    stamina_inc_max: float = 45.0  # [per cycle]
    effort_init: float = 1.0
    catchable_area_l: float = 1.2  # [m]
    catchable_area_w: float = 1.0  # [m]
    catch_probability: float = 1.0
    catch_ban_cycle: int = 5  # [cycles]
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

    Unknown keys raise ``ValueError`` listing the known ones; nested dataclass fields given
    as Mappings are coerced recursively (so ``EnvSpec.to_json`` round trips work).
    """
    if data is None:
        base: dict[str, Any] = {}
    elif isinstance(data, cls):
        if not overrides:
            return data
        base = {f.name: getattr(data, f.name) for f in fields(cls)}
    elif isinstance(data, Mapping):
        base = dict(data)
    else:
        raise TypeError(f"{cls.__name__}: expected {cls.__name__}, a Mapping or None, got {type(data).__name__}")
    base.update(overrides)
    known = {f.name: f for f in fields(cls)}
    unknown = sorted(set(base) - set(known))
    if unknown:
        raise ValueError(f"{cls.__name__}: unknown config keys {unknown}; known keys: {sorted(known)}")
    for name, value in list(base.items()):
        ftype = known[name].type
        target = _dataclass_type(ftype)
        if target is not None and isinstance(value, Mapping):
            base[name] = coerce_config(target, value)
        elif isinstance(value, list) and isinstance(known[name].default, tuple):
            base[name] = tuple(value)
    return cls(**base)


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
