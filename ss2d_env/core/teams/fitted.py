"""Team styles fitted from real game logs (``ss2d style fit``), played with ``style:PATH``.

A fitted style is a JSON file. Its heart is the **formation**: for each play-mode group
(:data:`MODE_GROUPS`: play_on, own set play, opponent set play, kick-off) and each unum, where
the player stands as a function of the ball position — a table over a uniform grid of ball
positions (own frame: the team attacks +x; metres), read by bilinear interpolation. SS2D
formation editors (and helios-base) place players by Delaunay-triangulated ball-position samples;
a fitted style reaches the same kind of map as a kernel regression of the real players' positions
on the ball's (``realgames.style_fit``), so no team's formation file is copied. Beside it: the
kick-off places, how long the team lets each kind of set play last before the taker kicks, and
overrides of the scripted :class:`~.scripted.TeamStyle` parameters (dash power, chasers ...).

Format (``"format": "ss2d-vision team style"``, version 1)::

    {"format": ..., "version": 1, "team": "HELIOS", "base": "possession",
     "grid": {"x0": -52.5, "x1": 52.5, "nx": 22, "y0": -34.0, "y1": 34.0, "ny": 14},
     "formation": {"play_on": [11][nx][ny][2], "own_set_play": ..., "opp_set_play": ..., "kick_off": ...},
     "kickoff_positions": [11][2], "set_play_wait": {"kick_in": 30, ...}, "style": {"dash_power": 100, ...},
     "provenance": {...}}

Everything is checked on load (:func:`load_style`): a wrong shape, a non-finite number, an unknown
key is a ``ValueError`` naming the file and the field. Nothing is executed or unpickled.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from typing import NamedTuple

import numpy as np

__all__ = ["MODE_GROUPS", "PLAY_ON", "OWN_SET_PLAY", "OPP_SET_PLAY", "KICK_OFF", "STYLE_PREFIX", "STYLE_FORMAT",
           "load_style", "style_path", "is_style_name", "mode_group", "bilinear", "style_digest",
           "SET_PLAY_KINDS", "FittedFormation", "FittedStyle", "shipped_styles", "SHIPPED_DIR", "SCRIPTED_STYLES",
           "STYLE_OVERRIDES"]

PLAY_ON, OWN_SET_PLAY, OPP_SET_PLAY, KICK_OFF = 0, 1, 2, 3
MODE_GROUPS = ("play_on", "own_set_play", "opp_set_play", "kick_off")
STYLE_PREFIX = "style:"
STYLE_FORMAT = "ss2d-vision team style"
SET_PLAY_KINDS = ("kick_off", "kick_in", "corner_kick", "goal_kick", "free_kick", "indirect_free_kick")
_STYLE_KEYS = {"format", "version", "team", "base", "grid", "formation", "kickoff_positions", "set_play_wait",
               "style", "provenance"}
# modes whose suffix names the side that committed the offence: the other side takes the free kick
_OFFENCES = ("foul_charge", "foul_push", "foul_multiple_attack", "foul_ballout", "offside", "back_pass",
             "free_kick_fault", "catch_fault", "illegal_defense", "penalty_foul")
_KICK_OFF_KINDS = ("kick_off", "goal", "before_kick_off", "first_half_over", "time_over", "time_up",
                   "time_extended", "time_up_without_a_team", "half_time")
_CACHE: dict = {}
SHIPPED_DIR = Path(__file__).resolve().parent.parent / "data" / "styles"  # fitted from the public real games
SCRIPTED_STYLES = ("possession", "pressing", "counter")  # the bases (``scripted.STYLES``' names; tested equal)
# the TeamStyle fields a style file may override (the numbers of the scripted rules)
STYLE_OVERRIDES = ("ball_follow_x", "ball_follow_y", "chasers", "shoot_range", "pass_bias", "dribble_speed",
                   "dash_power", "line_offset", "view_narrow_within", "view_wide_beyond", "walk_gain", "press_from_x")


class FittedFormation:
    """The formation tables of a fitted style: ``table`` (4, 11, nx, ny, 2) [m, own frame] on a uniform ball grid."""

    def __init__(self, table: np.ndarray, x0: float, x1: float, y0: float, y1: float) -> None:
        self.table = np.ascontiguousarray(table, dtype=np.float64)
        self.nx, self.ny = int(self.table.shape[2]), int(self.table.shape[3])
        self.x0, self.x1, self.y0, self.y1 = float(x0), float(x1), float(y0), float(y1)
        self.dx = (self.x1 - self.x0) / (self.nx - 1)
        self.dy = (self.y1 - self.y0) / (self.ny - 1)

    def targets(self, group: int, ball) -> np.ndarray:
        """(11, 2) the places of the 11 players for the ball at ``ball`` (own frame) in play-mode group ``group``."""
        return bilinear(self.table[group], self.x0, self.dx, self.y0, self.dy, float(ball[0]), float(ball[1]))


def bilinear(table: np.ndarray, x0: float, dx: float, y0: float, dy: float, bx: float, by: float) -> np.ndarray:
    """Bilinear interpolation of ``table`` (..., nx, ny, k) at (bx, by); outside the grid, its edge value.

    Node (i, j) stands at (x0 + i dx, y0 + j dy). Known answer: on a table linear in x and y the
    interpolation is exact.
    """
    nx, ny = table.shape[-3], table.shape[-2]
    fx = min(max((bx - x0) / dx, 0.0), nx - 1.0)
    fy = min(max((by - y0) / dy, 0.0), ny - 1.0)
    i = min(int(fx), nx - 2)
    j = min(int(fy), ny - 2)
    tx, ty = fx - i, fy - j
    return ((1 - tx) * (1 - ty) * table[..., i, j, :] + tx * (1 - ty) * table[..., i + 1, j, :]
            + (1 - tx) * ty * table[..., i, j + 1, :] + tx * ty * table[..., i + 1, j + 1, :])


def mode_group(mode: str, side: int) -> int:
    """The play-mode group (:data:`MODE_GROUPS` index) of rcssserver mode ``mode`` for ``side`` (0 left, 1 right).

    ``kick_in_l``: the left side's set play; ``foul_charge_l`` (the left fouled), ``offside_l``:
    the right's; ``kick_off_*``, ``goal_*`` (the players walk back), ``before_kick_off``: kick-off;
    ``play_on``, ``drop_ball``: play_on.
    """
    kind, _, suffix = mode.rpartition("_")
    if suffix not in ("l", "r"):
        kind, suffix = mode, ""
    if kind in _KICK_OFF_KINDS:
        return KICK_OFF
    if not suffix:
        return PLAY_ON
    taker = 0 if suffix == "l" else 1
    if kind in _OFFENCES:
        taker = 1 - taker
    return OWN_SET_PLAY if taker == side else OPP_SET_PLAY


def is_style_name(name) -> bool:
    """True for ``style:PATH`` team names."""
    return isinstance(name, str) and name.startswith(STYLE_PREFIX)


def shipped_styles() -> list[str]:
    """The names of the styles that ship with the package (``style:NAME``; ``ss2d_env/core/data/styles``)."""
    return sorted(p.stem for p in SHIPPED_DIR.glob("*.json"))


def style_path(name: str) -> Path:
    """The file of a ``style:PATH`` team name; ``style:NAME`` without a folder or suffix is a shipped style."""
    if not is_style_name(name) or not name[len(STYLE_PREFIX):].strip():
        raise ValueError(f"a fitted team style is named style:PATH, got {name!r}")
    text = name[len(STYLE_PREFIX):].strip()
    if "/" not in text and "\\" not in text and not text.endswith(".json") and (SHIPPED_DIR / f"{text}.json").is_file():
        return SHIPPED_DIR / f"{text}.json"
    return Path(text).expanduser()


def style_digest(name: str) -> str:
    """sha256 of a ``style:PATH`` file's bytes (episodes record it: a replay must play the same style)."""
    return hashlib.sha256(style_path(name).read_bytes()).hexdigest()


class FittedStyle(NamedTuple):
    """A checked style file: what :func:`.scripted.resolve_style` makes a ``TeamStyle`` of."""

    name: str  # style:PATH
    team: str  # the team it was fitted on
    base: str  # the scripted style whose other rules it keeps
    fitted: FittedFormation
    kickoff: tuple  # (11, 2) [m, own frame]
    set_play_wait: tuple  # ((kind, cycles), ...)
    overrides: dict  # TeamStyle fields


def load_style(name: str) -> FittedStyle:
    """The checked content of ``style:PATH`` (cached per file content); ValueError naming the problem."""
    path = style_path(name)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ValueError(f"team style {path}: cannot read ({exc.strerror or exc})") from None
    key = (str(path), hashlib.sha256(raw).hexdigest())
    if key in _CACHE:
        return _CACHE[key]
    where = f"team style {path}"
    try:
        doc = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{where}: not JSON ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != STYLE_FORMAT:
        raise ValueError(f"{where}: not a fitted team style (\"format\" must be {STYLE_FORMAT!r}; "
                         "ss2d style fit writes one)")
    if doc.get("version") != 1:
        raise ValueError(f"{where}: unsupported version {doc.get('version')!r} (this ss2d-vision reads 1)")
    unknown = sorted(set(doc) - _STYLE_KEYS)
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {unknown}")
    base = doc.get("base", "possession")
    if base not in SCRIPTED_STYLES:
        raise ValueError(f"{where}: base {base!r} is not a scripted style ({list(SCRIPTED_STYLES)})")
    grid = doc.get("grid")
    if not isinstance(grid, dict) or set(grid) != {"x0", "x1", "nx", "y0", "y1", "ny"}:
        raise ValueError(f"{where}: grid must be an object with x0, x1, nx, y0, y1, ny")
    nx, ny = grid["nx"], grid["ny"]
    if not all(isinstance(n, int) and not isinstance(n, bool) and 2 <= n <= 200 for n in (nx, ny)):
        raise ValueError(f"{where}: grid nx and ny must be integers in 2..200, got {nx!r}, {ny!r}")
    bounds = [grid[k] for k in ("x0", "x1", "y0", "y1")]
    if not all(_finite(v) for v in bounds) or not (bounds[0] < bounds[1] and bounds[2] < bounds[3]):
        raise ValueError(f"{where}: grid bounds must be finite with x0 < x1 and y0 < y1")
    form = doc.get("formation")
    if not isinstance(form, dict) or set(form) != set(MODE_GROUPS):
        raise ValueError(f"{where}: formation must have exactly the groups {list(MODE_GROUPS)}")
    table = np.stack([_array(form[g], (11, nx, ny, 2), f"{where}: formation.{g}") for g in MODE_GROUPS])
    kickoff = _array(doc.get("kickoff_positions"), (11, 2), f"{where}: kickoff_positions")
    if np.any(kickoff[:, 0] > 0.0):
        raise ValueError(f"{where}: kickoff_positions must all be in the own half (x <= 0)")
    waits = doc.get("set_play_wait", {})
    if not isinstance(waits, dict) or not set(waits) <= set(SET_PLAY_KINDS) or not all(
            isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= 1000 for v in waits.values()):
        raise ValueError(f"{where}: set_play_wait must map kinds of {list(SET_PLAY_KINDS)} to integers 0..1000")
    over = doc.get("style", {})
    allowed = set(STYLE_OVERRIDES)
    if not isinstance(over, dict) or not set(over) <= allowed:
        raise ValueError(f"{where}: style overrides must be among {sorted(allowed)}")
    for k, v in over.items():
        if not _finite(v):
            raise ValueError(f"{where}: style.{k} must be a finite number, got {v!r}")
    over = {k: (int(v) if k == "chasers" else float(v)) for k, v in over.items()}
    team = doc.get("team", "")
    if not isinstance(team, str):
        raise ValueError(f"{where}: team must be a string")
    style = FittedStyle(name, team, base, FittedFormation(table, *bounds[:2], *bounds[2:]),
                        tuple(map(tuple, kickoff)), tuple(sorted(waits.items())), over)
    _CACHE[key] = style
    return style


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _array(value, shape: tuple, where: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{where}: must be a nested list of numbers of shape {shape}") from None
    if arr.shape != shape:
        raise ValueError(f"{where}: shape {arr.shape}, expected {shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{where}: has non-finite values")
    return arr
