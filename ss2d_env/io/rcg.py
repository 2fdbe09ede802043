"""rcssserver text game logs (``.rcg``, ULG4/5/6, gzip or not): streaming reader and ULG6 writer.

Frames are the ``(show T ...)`` lines in order; during stoppages the server writes several shows
with the same cycle, numbered ``stopped`` = 0, 1, 2, ... Positions are metres in the server's
global frame, velocities metres/cycle, angles degrees (body absolute, neck relative), as logged
(rounded to 1e-4 m and 1e-3 deg by the server).

The reader takes every line apart with ``str.split`` on parentheses and whitespace (linear in the
line's length, no backtracking regular expression), checks each show field by field and raises
:class:`RcgError` naming the file and line. The writer produces the line kinds, parameter names,
player groups and number formatting of rcssserver 19's own game log (``docs/rcg.md``).
"""

from __future__ import annotations

import gzip
import io
import math
import os
import time
import zlib
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .atomic import atomic_write

__all__ = ["RcgFrame", "RcgHeader", "read_rcg", "write_rcg", "episode_frames", "rcg_episodes", "RcgError",
           "PLAYER_FIELDS", "COUNT_FIELDS", "RCSS_PLAY_MODES", "write_episode_rcg", "rcl_beside"]

PLAYER_FIELDS = ("x", "y", "vx", "vy", "body", "neck", "view_width", "view_high", "focus_dist", "focus_dir",
                 "stamina", "effort", "recovery", "capacity", "type", "state")
# the (c ...) group of a ULG6 player entry, in the server's order (ULG5 logs lack change_focus)
COUNT_FIELDS = ("kick", "dash", "turn", "catch", "move", "turn_neck", "change_view", "say", "tackle", "pointto",
                "attentionto", "change_focus")
# rcssserver's PLAYMODE_STRINGS (types.h), without the empty name of PM_Null
RCSS_PLAY_MODES = (
    "before_kick_off", "time_over", "play_on", "kick_off_l", "kick_off_r", "kick_in_l", "kick_in_r",
    "free_kick_l", "free_kick_r", "corner_kick_l", "corner_kick_r", "goal_kick_l", "goal_kick_r", "goal_l",
    "goal_r", "drop_ball", "offside_l", "offside_r", "penalty_kick_l", "penalty_kick_r", "first_half_over",
    "pause", "human_judge", "foul_charge_l", "foul_charge_r", "foul_push_l", "foul_push_r",
    "foul_multiple_attack_l", "foul_multiple_attack_r", "foul_ballout_l", "foul_ballout_r", "back_pass_l",
    "back_pass_r", "free_kick_fault_l", "free_kick_fault_r", "catch_fault_l", "catch_fault_r",
    "indirect_free_kick_l", "indirect_free_kick_r", "penalty_setup_l", "penalty_setup_r", "penalty_ready_l",
    "penalty_ready_r", "penalty_taken_l", "penalty_taken_r", "penalty_miss_l", "penalty_miss_r",
    "penalty_score_l", "penalty_score_r", "illegal_defense_l", "illegal_defense_r", "penalty_onfield_l",
    "penalty_onfield_r", "penalty_foul_l", "penalty_foul_r", "goalie_catch_ball_l", "goalie_catch_ball_r",
    "time_up_without_a_team", "time_up", "time_extended",
)
_MAX_DEPTH = 6  # (show ((l 1) ... (v h 90))) is 3 deep; anything deeper is not a game log
_GROUP_ORDER = {"v": 0, "fp": 1, "s": 2, "f": 3, "c": 4}
_GROUP_SIZES = {"v": (2,), "fp": (2,), "s": (3, 4), "f": (2,), "c": (11, 12)}


class RcgError(ValueError):
    """A malformed game log: the file, the line number and what was expected."""


@dataclass
class RcgHeader:
    """Log version, server/player params as logged, team names."""

    version: int
    server_param: dict = field(default_factory=dict)
    player_param: dict = field(default_factory=dict)
    player_types: list = field(default_factory=list)
    teams: tuple = ("", "")
    play_mode: str = "before_kick_off"  # the mode in force before the first show
    score: tuple = (0, 0)
    result: str = ""  # the time stamp of a (msg T 1 "(result STAMP ...)") line, once the reader saw it

    def params(self):
        """The logged server_param (and player type 0) values this project models, as ServerParams."""
        from dataclasses import fields

        from ..core.params import ServerParams

        known = {f.name for f in fields(ServerParams)}
        values = {**(self.player_types[0] if self.player_types else {}), **self.server_param}
        kw = {k: v for k, v in values.items() if k in known and isinstance(v, float)}
        ints = {f.name for f in fields(ServerParams) if f.type in ("int", int)}
        return ServerParams(**{k: int(v) if k in ints else v for k, v in kw.items()})


@dataclass
class RcgFrame:
    """One show: cycle, stoppage index, play mode, score, ball (x, y, vx, vy), players (22, F).

    ``counts`` (22, 12) are the (c ...) command counters (-1 where absent), ``point`` (22, 2) the
    pointing target (NaN when not pointing) and ``attention`` (22, 2) the (f side unum) attention
    target as (0 = l / 1 = r, unum), -1 when none. They may be None (written as zeros / absent).
    """

    frame: int
    cycle: int
    stopped: int
    play_mode: str
    score: tuple
    ball: np.ndarray
    players: np.ndarray  # rows l1..l11, r1..r11; columns PLAYER_FIELDS (NaN where absent)
    counts: np.ndarray | None = None
    point: np.ndarray | None = None
    attention: np.ndarray | None = None


# ----------------------------------------------------------------------------------------------
# reading
# ----------------------------------------------------------------------------------------------

def _open(path) -> io.TextIOBase:
    path = os.fspath(path)
    with open(path, "rb") as fh:
        magic = fh.read(2)
    if magic == b"\x1f\x8b":
        return io.TextIOWrapper(gzip.open(path, "rb"), encoding="utf-8", errors="replace")
    return open(path, encoding="utf-8", errors="replace")


def _tree(line: str) -> list:
    """One parenthesised expression as nested lists of atoms; linear time, bounded depth."""
    pieces = line.split("(")
    if pieces[0].strip():
        raise RcgError(f"text before the first '(': {pieces[0].strip()[:20]!r}")
    root: list = []
    stack = [root]
    push, pop = stack.append, stack.pop
    for piece in pieces[1:]:
        new: list = []
        stack[-1].append(new)
        push(new)
        if ")" not in piece:
            if len(stack) > _MAX_DEPTH:
                raise RcgError(f"parentheses nested deeper than {_MAX_DEPTH}")
            new.extend(piece.split())
            continue
        segs = piece.split(")")
        new.extend(segs[0].split())
        for seg in segs[1:]:
            if len(stack) == 1:
                raise RcgError("unbalanced ')'")
            pop()
            if seg and not seg.isspace():
                stack[-1].extend(seg.split())
    if len(stack) != 1:
        raise RcgError("unbalanced '(' (a line cut short?)")
    if len(root) != 1 or not isinstance(root[0], list):
        raise RcgError("expected one (...) expression on the line")
    return root[0]


def _nums(toks, what: str) -> list[float]:
    """Finite floats from atoms (fast path; the slow path names the bad token)."""
    try:
        vals = [float(t) for t in toks]
    except (TypeError, ValueError):
        vals = None
    if vals is None or not math.isfinite(sum(vals)) or "_" in "".join(toks):
        return [_num(t, what) for t in toks]
    return vals


def _ints(toks, what: str) -> list[int]:
    try:
        vals = [int(t) for t in toks]
    except (TypeError, ValueError):
        vals = None
    if vals is None or "_" in "".join(toks):
        return [_int(t, what) for t in toks]
    return vals


def _num(tok, what: str) -> float:
    if not isinstance(tok, str):
        raise RcgError(f"{what}: expected a number, got a group")
    if "_" in tok:
        raise RcgError(f"{what}: not a number {tok[:20]!r}")
    try:
        v = float(tok)
    except ValueError:
        raise RcgError(f"{what}: not a number {tok[:20]!r}") from None
    if not math.isfinite(v):
        raise RcgError(f"{what}: non-finite value {tok[:20]!r}")
    return v


def _int(tok, what: str, base: int = 10) -> int:
    if not isinstance(tok, str) or "_" in tok:
        raise RcgError(f"{what}: expected an integer, got {str(tok)[:20]!r}")
    try:
        return int(tok, base)
    except ValueError:
        raise RcgError(f"{what}: expected an integer, got {tok[:20]!r}") from None


def _params(tree: list) -> dict:
    out = {}
    for item in tree[1:]:
        if not isinstance(item, list) or not item or not isinstance(item[0], str) \
                or not all(isinstance(t, str) for t in item):
            raise RcgError(f"({tree[0]} ...): expected (name value) pairs, got {str(item)[:40]}")
        k, v = item[0], " ".join(item[1:]).strip().strip('"')
        try:
            f = float(v)
        except ValueError:
            out[k] = v
            continue
        if not math.isfinite(f) or "_" in v:
            raise RcgError(f"({tree[0]} ...): {k} has a bad value {v[:20]!r}")
        out[k] = f
    return out


def _team(tree: list) -> tuple[tuple, tuple]:
    if len(tree) not in (6, 10) or not all(isinstance(t, str) for t in tree):
        raise RcgError(f"(team T left right score_l score_r [4 penalty counts]) expected, got {len(tree)} fields")
    _int(tree[1], "team time")
    names = tuple("" if n == "null" else n for n in tree[2:4])
    return names, (_int(tree[4], "team score"), _int(tree[5], "team score"))


def _playmode(tree: list) -> str:
    if len(tree) != 3 or not all(isinstance(t, str) for t in tree):
        raise RcgError(f"(playmode T mode) expected, got {len(tree)} fields")
    _int(tree[1], "playmode time")
    return tree[2]


def _parse_player(item: list, players, counts, point, attention, seen: set) -> None:
    head = item[0]
    if len(head) != 2 or type(head[0]) is not str or type(head[1]) is not str:
        raise RcgError(f"player id must be (side unum), got {str(head)[:30]}")
    side, unum_s = head
    if side not in ("l", "r"):
        raise RcgError(f"player side must be l or r, got {side[:10]!r}")
    unum = _int(unum_s, f"player ({side} {unum_s[:5]}) number")
    if not 1 <= unum <= 11:
        raise RcgError(f"player ({side} {unum}): number outside 1..11")
    i = unum - 1 + (0 if side == "l" else 11)
    if i in seen:
        raise RcgError(f"player ({side} {unum}) appears twice")
    seen.add(i)
    who = f"player ({side} {unum})"
    k = 1
    n_item = len(item)
    while k < n_item and type(item[k]) is str:
        k += 1
    atoms, groups = item[1:k], item[k:]
    if len(atoms) not in (8, 10):
        raise RcgError(f"{who}: needs type state x y vx vy body neck [point_x point_y], got {len(atoms)} fields")
    ptype = _int(atoms[0], f"{who} type")
    if not 0 <= ptype < 1000:
        raise RcgError(f"{who}: player type {ptype} outside 0..999")
    state = _int(atoms[1], f"{who} state", 16)
    if not 0 <= state < 2 ** 32:
        raise RcgError(f"{who}: state {atoms[1][:12]!r} outside 32 bits")
    nums = _nums(atoms[2:], who)
    row = players[i]
    row[0:6] = nums[:6]
    if len(nums) == 8:
        point[i] = nums[6:8]
    row[8] = row[9] = 0.0
    row[14], row[15] = ptype, state
    last = -1
    have = set()
    for g in groups:
        if type(g) is not list or not g or type(g[0]) is not str:
            raise RcgError(f"{who}: unexpected text after the player's groups")
        name, vals = g[0], g[1:]
        order = _GROUP_ORDER.get(name)
        if order is None:
            raise RcgError(f"{who}: unknown group ({name[:10]} ...)")
        if order <= last:
            raise RcgError(f"{who}: group ({name} ...) out of order or repeated")
        last = order
        have.add(name)
        if len(vals) not in _GROUP_SIZES[name]:
            raise RcgError(f"{who}: ({name} ...) needs {' or '.join(map(str, _GROUP_SIZES[name]))} values, "
                           f"got {len(vals)}")
        if name == "v":
            if type(vals[0]) is not str or vals[0] not in ("h", "l"):
                raise RcgError(f"{who}: view quality must be h or l, got {vals[0][:10]!r}")
            row[6], row[7] = _num(vals[1], f"{who} view width"), 1.0 if vals[0] == "h" else 0.0
        elif name == "fp":
            row[8], row[9] = _num(vals[0], f"{who} focus"), _num(vals[1], f"{who} focus")
        elif name == "s":
            row[10:10 + len(vals)] = _nums(vals, f"{who} stamina")
        elif name == "f":
            if type(vals[0]) is not str or vals[0] not in ("l", "r"):
                raise RcgError(f"{who}: attention side must be l or r, got {vals[0][:10]!r}")
            u = _int(vals[1], f"{who} attention")
            if not 1 <= u <= 11:
                raise RcgError(f"{who}: attention target number {u} outside 1..11")
            attention[i] = (0 if vals[0] == "l" else 1, u)
        else:
            c = _ints(vals, f"{who} counter")
            if min(c) < 0 or max(c) >= 2 ** 31:
                raise RcgError(f"{who}: command counter outside 0..2^31")
            counts[i, :len(c)] = c
    if "v" not in have or "s" not in have:
        raise RcgError(f"{who}: needs the (v quality width) and (s stamina effort recovery ...) groups")


def _parse_show(tree: list, frame: int, stopped: int, mode: str, score) -> RcgFrame:
    if len(tree) < 3 or not isinstance(tree[1], str):
        raise RcgError("(show T ((b) ...) ((l 1) ...) ...) expected")
    cycle = _int(tree[1], "show time")
    if not 0 <= cycle < 2 ** 31:
        raise RcgError(f"show time {cycle} outside 0..2^31")
    ball = None
    players = np.full((22, len(PLAYER_FIELDS)), np.nan)
    counts = np.full((22, len(COUNT_FIELDS)), -1, np.int64)
    point = np.full((22, 2), np.nan)
    attention = np.full((22, 2), -1, np.int16)
    seen: set = set()
    for item in tree[2:]:
        if not isinstance(item, list) or not item:
            raise RcgError(f"show {cycle}: unexpected field {str(item)[:20]!r}")
        head = item[0]
        if head == ["b"]:
            if ball is not None:
                raise RcgError(f"show {cycle}: two balls")
            if len(item) != 5:
                raise RcgError(f"show {cycle}: ball needs ((b) x y vx vy), got {len(item) - 1} fields")
            ball = np.array(_nums(item[1:], f"show {cycle} ball"))
        elif isinstance(head, list):
            if len(seen) >= 22:
                raise RcgError(f"show {cycle}: more than 22 players")
            _parse_player(item, players, counts, point, attention, seen)
        elif head in ("pm", "tm"):  # monitor-protocol play mode / team fields: their own lines carry them
            continue
        else:
            raise RcgError(f"show {cycle}: unknown field ({str(head)[:10]} ...)")
    if ball is None:
        raise RcgError(f"show {cycle} has no ball '((b) x y vx vy)'")
    if not seen:
        raise RcgError(f"show {cycle} has no player entries")
    return RcgFrame(frame, cycle, stopped, mode, tuple(score), ball, players, counts, point, attention)


_CORRUPT = (EOFError, OSError, gzip.BadGzipFile, zlib.error)


def read_rcg(path, *, tolerant: bool = False, stats: dict | None = None) -> tuple[RcgHeader, Iterator[RcgFrame]]:
    """Open a game log: (header, iterator over frames), reading one line at a time.

    The header (params, teams seen before the first show) is read eagerly. Malformed lines raise
    :class:`RcgError` with the file and line number, or with ``tolerant`` are skipped and counted in
    ``stats["bad_lines"]``. Every line is parsed in time linear in its length.
    """
    stats = stats if stats is not None else {}
    stats.setdefault("bad_lines", 0)
    fh = _open(path)
    try:
        first = fh.readline()
    except _CORRUPT as exc:
        fh.close()
        raise RcgError(f"{path}: line 1: corrupt or truncated file ({exc})") from None
    if not first:
        fh.close()
        raise RcgError(f"{path}: line 1: empty file")
    head = first.strip()
    if len(head) != 4 or not head.startswith("ULG") or head[3] not in "456":
        fh.close()
        raise RcgError(f"{path}: line 1: expected a text game log header ULG4/ULG5/ULG6, got {first[:20]!r}")
    header = RcgHeader(version=int(head[3]))
    pending: list[tuple[int, str]] = []
    lineno = 1
    try:
        for line in fh:
            lineno += 1
            if line.startswith("(show "):
                pending.append((lineno, line))
                break
            try:
                _header_line(header, line)
            except (RcgError, ValueError, IndexError, OverflowError) as exc:
                if not tolerant:
                    fh.close()
                    raise RcgError(f"{path}: line {lineno}: {exc}") from None
                stats["bad_lines"] += 1
    except _CORRUPT as exc:
        fh.close()
        raise RcgError(f"{path}: corrupt or truncated file near line {lineno} ({exc})") from None

    def frames() -> Iterator[RcgFrame]:
        mode, score, last_cycle, stopped, n = header.play_mode, header.score, None, 0, 0
        no = lineno
        try:
            lines = iter(pending)
            while True:
                try:
                    no, line = next(lines)
                except StopIteration:
                    line = fh.readline()
                    if not line:
                        break
                    no += 1
                try:
                    if line.startswith("(show "):
                        fr = _parse_show(_tree(line), n, 0, mode, score)
                        stopped = stopped + 1 if fr.cycle == last_cycle else 0
                        fr.stopped = stopped
                        yield fr
                        last_cycle, n = fr.cycle, n + 1
                    elif line.startswith("(playmode "):
                        mode = _playmode(_tree(line))
                    elif line.startswith("(team "):
                        header.teams, score = _team(_tree(line))
                    elif line.startswith("(msg "):
                        _msg(header, line)
                    elif not line.strip():
                        continue
                    elif line.startswith(("(server_param", "(player_param", "(player_type")):
                        _tree(line)
                    else:
                        raise RcgError(f"unknown line {line[:40]!r}")
                except (RcgError, ValueError, IndexError, OverflowError) as exc:
                    if not tolerant:
                        raise RcgError(f"{path}: line {no}: {exc}") from None
                    stats["bad_lines"] += 1
        except _CORRUPT as exc:
            raise RcgError(f"{path}: corrupt or truncated file near line {no} ({exc})") from None
        finally:
            fh.close()

    return header, frames()


def _msg(header: RcgHeader, line: str) -> None:
    parts = line.split(None, 3)
    if len(parts) < 4 or not parts[3].lstrip().startswith('"'):
        raise RcgError('(msg T board "text") expected')
    _int(parts[1], "msg time")
    _int(parts[2], "msg board")
    text = parts[3].strip()
    if text.startswith('"(result '):
        stamp = text[len('"(result '):].split(" ", 1)[0]
        header.result = stamp if stamp.isdigit() else ""


def _header_line(header: RcgHeader, line: str) -> None:
    if not line.strip():
        return
    if line.startswith("(msg "):
        _msg(header, line)
        return
    tree = _tree(line)
    kind = tree[0] if tree and isinstance(tree[0], str) else ""
    if kind == "server_param":
        header.server_param = _params(tree)
    elif kind == "player_param":
        header.player_param = _params(tree)
    elif kind == "player_type":
        header.player_types.append(_params(tree))
    elif kind == "team":
        header.teams, header.score = _team(tree)
    elif kind == "playmode":
        header.play_mode = _playmode(tree)
    else:
        raise RcgError(f"unknown line {line[:40]!r}")


# ----------------------------------------------------------------------------------------------
# writing
# ----------------------------------------------------------------------------------------------

def _num_text(v) -> str:
    """A number as rcssserver's ostream writes it: integers in full, else 6 significant digits."""
    if isinstance(v, (bool, np.bool_)):
        return str(int(v))
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    f = float(v)
    if f.is_integer() and abs(f) < 1e15:
        return "-0" if f == 0 and math.copysign(1.0, f) < 0 else str(int(f))
    return "%g" % f


def _param_line(kind: str, values: Mapping) -> str:
    parts = []
    for k, v in values.items():
        if isinstance(v, str):
            parts.append(f'({k} "{v}")')
        else:
            parts.append(f"({k} {_num_text(v)})")
    return f"({kind} " + "".join(parts) + ")"


def _fmt(values) -> list[str]:
    """Already-quantized values as the server prints them (%g, 6 significant digits)."""
    return ["%g" % v for v in values]


def _quantize(values, prec: float) -> np.ndarray:
    return np.rint(np.asarray(values, dtype=float) / prec) * prec  # rcssserver's Quantize: rint(v / q) * q


_DEFAULT_STAMINA = (8000.0, 1.0, 1.0, 130600.0)


def _show_line(fr, modes_ok: bool = True) -> str:
    """One (show ...) line in rcssserver 19's format (DispSender / SerializerMonitorStdv5)."""
    ball = _fmt(_quantize(np.nan_to_num(np.asarray(fr.ball[:4], float)), 1e-4))
    out = [f"(show {int(fr.cycle)} ((b) {' '.join(ball)})"]
    p = np.asarray(fr.players, float)
    pos = _quantize(np.nan_to_num(p[:, 0:4]), 1e-4)
    ang = _quantize(np.nan_to_num(p[:, 4:6]), 1e-3)
    width = _quantize(np.nan_to_num(p[:, 6], nan=90.0), 1e-3)
    focus = _quantize(np.nan_to_num(p[:, 8:10]), 1e-4)
    counts = getattr(fr, "counts", None)
    point = getattr(fr, "point", None)
    attention = getattr(fr, "attention", None)
    for i in range(22):
        if not np.isfinite(p[i, 0]) or not np.isfinite(p[i, 1]):
            continue  # a player the frame does not have
        side, unum = ("l", i + 1) if i < 11 else ("r", i - 10)
        ptype = int(p[i, 14]) if np.isfinite(p[i, 14]) else 0
        state = int(p[i, 15]) if np.isfinite(p[i, 15]) else 1
        state_s = f"0x{state:x}" if state else "0"  # std::hex << std::showbase prints 0 as "0"
        nums = _fmt(pos[i]) + _fmt(ang[i])
        arm = ""
        if point is not None and np.isfinite(point[i]).all():
            arm = " " + " ".join(_fmt(_quantize(point[i], 1e-4)))
        quality = "l" if np.isfinite(p[i, 7]) and p[i, 7] == 0 else "h"
        stam = [v if np.isfinite(v) else d for v, d in zip(p[i, 10:14], _DEFAULT_STAMINA)]
        att = ""
        if attention is not None and attention[i, 0] in (0, 1) and 1 <= attention[i, 1] <= 11:
            att = f" (f {'lr'[int(attention[i, 0])]} {int(attention[i, 1])})"
        c = counts[i] if counts is not None else None
        if c is None or (c < 0).all():
            c_s = "0 0 0 0 0 0 0 0 0 0 0 0"
        else:
            c_s = " ".join(str(max(int(v), 0)) for v in c)
        out.append(f" (({side} {unum}) {ptype} {state_s} {' '.join(nums)}{arm} (v {quality} {'%g' % width[i]})"
                   f" (fp {'%g' % focus[i, 0]} {'%g' % focus[i, 1]}) (s {' '.join(_fmt(stam))}){att} (c {c_s}))")
    return "".join(out) + ")"


def _team_name(name) -> str:
    text = "".join(ch if ch.isprintable() and not ch.isspace() and ch not in '()"' else "_" for ch in str(name))
    return text or "null"


def write_rcg(path, frames: Iterable, *, teams=("TeamA", "TeamB"), server_param: Mapping | None = None,
              player_param: Mapping | None = None, player_types: list | None = None, seed: int = 0,
              result: bool | str | None = None) -> int:
    """Write frames (RcgFrame-like) as an rcssserver 19 ULG6 game log atomically; return the number of shows.

    Lines, in the server's order: ``ULG6``, ``(server_param ...)`` (rcssserver 19's 202 names:
    ``server_param`` values where it has the name, else the v19 default), ``(player_param ...)``
    (its 29 names), one ``(player_type ...)`` per type (``player_types`` as logged, e.g.
    ``RcgHeader.player_types`` of a real log, else type 0 from the params and types 1..17 drawn by
    rcssserver's rule with ``seed``), then ``(playmode T mode)`` / ``(team T L R sl sr)`` whenever
    they change and one ``(show ...)`` per frame; at time over (``result`` True, a time stamp
    string, or None = when the last frame's play mode is ``time_over``) the server's closing
    ``(msg T 1 "(result STAMP L_sl-vs-R_sr)")`` and ``(team ...)`` lines. A path ending in ``.gz``
    is gzip-compressed. A failure leaves an existing ``path`` untouched.
    """
    from ..core.params import rcssserver_server_param
    from ..core.player_types import PLAYER_TYPE_NAMES, PlayerParams, default_player_type, generate_player_types

    sp_in = dict(server_param or {}) if not hasattr(server_param, "__dataclass_fields__") else server_param
    sp = rcssserver_server_param(sp_in)
    if player_param:
        pp = {**PlayerParams().as_dict(), **{k: v for k, v in dict(player_param).items()
                                             if k in PlayerParams.__dataclass_fields__}}
    else:
        pp = {**PlayerParams().as_dict(), "random_seed": int(seed)}
    if player_types:
        base = default_player_type(sp_in).as_dict()
        types = []
        for i, t in enumerate(player_types):
            d = dict(t) if isinstance(t, Mapping) else t.as_dict()
            types.append({k: (int(d.get("id", i)) if k == "id" else d.get(k, base[k])) for k in PLAYER_TYPE_NAMES})
    else:
        types = [t.as_dict() for t in generate_player_types(
            sp_in, PlayerParams.from_mapping({k: v for k, v in pp.items()}), seed=int(seed))]
    names = tuple(_team_name(t) for t in teams)

    def write(fh):
        raw = gzip.GzipFile(fileobj=fh, mode="wb", mtime=0) if os.fspath(path).endswith(".gz") else fh
        out = io.TextIOWrapper(raw, encoding="utf-8", newline="\n")
        out.write("ULG6\n")
        out.write(_param_line("server_param", sp) + "\n")
        out.write(_param_line("player_param", pp) + "\n")
        for t in types:
            out.write(_param_line("player_type", t) + "\n")
        mode, score, n, last = None, None, 0, None
        for fr in frames:
            pm = fr.play_mode if fr.play_mode in RCSS_PLAY_MODES else "play_on"
            if pm != mode:
                out.write(f"(playmode {int(fr.cycle)} {pm})\n")
                mode = pm
            sc = tuple(int(s) for s in fr.score)
            if sc != score:
                out.write(f"(team {int(fr.cycle)} {names[0]} {names[1]} {sc[0]} {sc[1]})\n")
                score = sc
            out.write(_show_line(fr) + "\n")
            n, last = n + 1, fr
        closing = result if result is not None else (last is not None and mode == "time_over")
        if closing and last is not None:
            stamp = closing if isinstance(closing, str) else time.strftime("%Y%m%d%H%M")
            t = int(last.cycle)
            out.write(f'(msg {t} 1 "(result {stamp} {names[0]}_{score[0]}-vs-{names[1]}_{score[1]})")\n')
            out.write(f"(team {t} {names[0]} {names[1]} {score[0]} {score[1]})\n")
        out.flush()
        out.detach()
        if raw is not fh:
            raw.close()
        count[0] = n

    count = [0]
    atomic_write(path, write)
    return count[0]


def episode_frames(episode) -> Iterator[RcgFrame]:
    """The frames of a recorded ss2d-vision game (``ss2d_env.io.episodes``), cycles 1..T.

    Player types are the episode's ``meta["player_type_ids"]`` (22 ints) when it has them, else 0.
    The command counters are the ones the recorded state shows: turn (body changed), turn_neck,
    change_view and change_focus; the others (kick, dash, ...) are not recorded and stay 0.
    Stamina is not recorded either (8000 1 1 130600).
    """
    from ..core.referee import PLAY_MODES
    from ..core.sensor import VIEW_CONE_DEG

    a = episode.arrays
    meta = getattr(episode, "meta", {}) or {}
    ids = np.zeros(22)
    if meta.get("player_type_ids") is not None and len(meta["player_type_ids"]) == 22:
        ids = np.asarray(meta["player_type_ids"], float)
    width_deg = np.array(VIEW_CONE_DEG)
    counts = np.zeros((22, len(COUNT_FIELDS)), np.int64)
    ci = {name: k for k, name in enumerate(COUNT_FIELDS)}
    for t in range(1, len(a["pos"])):
        players = np.full((22, len(PLAYER_FIELDS)), np.nan)
        players[:, 0:2] = a["pos"][t, 1:]
        players[:, 2:4] = a["vel"][t, 1:]
        players[:, 4] = np.rad2deg(np.angle(np.exp(1j * a["body"][t, 1:])))
        players[:, 5] = np.rad2deg(a["neck"][t, 1:])
        players[:, 6] = width_deg[a["view_width"][t, 1:].astype(int)]
        players[:, 7] = 1.0
        players[:, 8] = a["focus"][t, 1:, 0]
        players[:, 9] = np.rad2deg(a["focus"][t, 1:, 1])
        players[:, 10:14] = _DEFAULT_STAMINA  # stamina is not recorded in episodes
        players[:, 14] = ids
        players[:, 15] = 0x1
        players[[0, 11], 15] = 0x9  # unum 1 of each side is the goalie
        counts[:, ci["turn"]] += a["body"][t, 1:] != a["body"][t - 1, 1:]
        counts[:, ci["turn_neck"]] += a["neck"][t, 1:] != a["neck"][t - 1, 1:]
        counts[:, ci["change_view"]] += a["view_width"][t, 1:] != a["view_width"][t - 1, 1:]
        counts[:, ci["change_focus"]] += (a["focus"][t, 1:] != a["focus"][t - 1, 1:]).any(axis=-1)
        yield RcgFrame(t - 1, t, 0, PLAY_MODES[int(a["play_mode"][t])], tuple(int(s) for s in a["score"][t]),
                       np.r_[a["pos"][t, 0], a["vel"][t, 0]], players, counts.copy())


def _same_file(a: Path, b: Path) -> bool:
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
    except OSError:
        pass
    return a.resolve() == b.resolve()


def write_episode_rcg(episode_path, out_path) -> int:
    """Write a recorded game (``.npz`` + ``.json`` sidecar) as an rcssserver 19 game log; return the shows.

    The server params are the episode's (and, for an episode made from a real log, that log's
    server_param / player_param / player types, which the episode meta carries). The output is
    written atomically (``.gz`` compresses); it must not be the episode or its sidecar
    (``ValueError``).
    """
    from .episodes import read_episode

    src, out = Path(episode_path), Path(out_path)
    for p in (src, src.with_suffix(".json")):
        if _same_file(out, p):
            raise ValueError(f"output {out} is the input file {p}; choose another output path")
    ep = read_episode(src)
    meta = ep.meta
    server_param = {**(meta.get("rcg_server_param") or {}), **(meta.get("params") or {})}
    teams = tuple(meta.get("team_names") or ("TeamA", "TeamB"))
    if len(teams) != 2:
        teams = ("TeamA", "TeamB")
    return write_rcg(out, episode_frames(ep), teams=teams, server_param=server_param,
                     player_param=meta.get("rcg_player_param"), player_types=meta.get("player_types"),
                     seed=int(meta.get("seed", 0) or 0))


def rcl_beside(path) -> Path | None:
    """The text log (``.rcl[.gz]``) of the game log ``path``: the same name with ``rcl`` for ``rcg``, or None.

    ``raw/game.rcg.gz`` -> ``raw/game.rcl.gz`` (or ``raw/game.rcl``); a log with no such file has None.
    """
    path = Path(path)
    name = path.name
    stem = name[:-len(".rcg.gz")] if name.endswith(".rcg.gz") else name[:-len(".rcg")] if name.endswith(".rcg") \
        else None
    if stem is None:
        return None
    for cand in (f"{stem}.rcl.gz", f"{stem}.rcl"):
        if (path.parent / cand).is_file():
            return path.parent / cand
    return None


def _rcl_hearing(path, rcl, header, frames, seed: int, rules) -> tuple[np.ndarray, np.ndarray, dict]:
    """Whom each player heard in every frame of the log, and the message: ``(speaker (N, 23) int8, text (N, 23) S)``.

    The server's hearing rules on the rcl's says, attention and ears and the rcg's states
    (``realgames.check_hear.model_heard_logs``, what ``compare-beliefs --hear model`` and
    ``check-hear`` use; the random picks among several candidates seeded ``seed``, per listener).
    Speakers are object indices (-1: nothing heard); the text is the say as sent (latin-1 bytes).
    """
    heard = rules(path, rcl, seed=seed, parsed=(header, frames))
    n = len(frames)
    size = max([len(h.text) for msgs in heard.values() for h in msgs] + [1])
    speaker = np.full((n, 23), -1, np.int8)
    text = np.zeros((n, 23), f"S{size}")
    extra = 0  # messages beyond the first a listener heard in one frame (none with hear_max 1)
    for me, msgs in heard.items():
        team = (me - 1) // 11
        for h in msgs:
            if not 0 <= h.frame < n:
                continue
            if speaker[h.frame, me] >= 0:
                extra += 1
                continue
            speaker[h.frame, me] = team * 11 + h.unum
            text[h.frame, me] = h.text.encode("latin-1", errors="replace")
    info = {"messages": int((speaker >= 0).sum()), "extra_dropped": extra}
    return speaker, text, info


def rcg_episodes(path, *, seed: int = 0, halves: bool = False, parts: int = 1, rcl="auto", hearing=None):
    """Recorded games (``Episode``) from a real game log, for training and benchmarks.

    The true states, view widths, necks and focus points are the log's; the see schedule is
    rcssserver's counter model started at the first frame (the real phases are not in the log);
    the sightings are then the project's sensor on those states (``replay_observations``).
    ``halves`` splits the game at the second half's kick-off into two episodes; ``parts`` then
    cuts each piece into that many time-contiguous episodes (e.g. a training and a validation
    game from one half).

    Hearing: with the game's text log (``rcl``: a path, ``"auto"`` = :func:`rcl_beside`, None =
    none) and the hearing rules (``hearing``: ``realgames.check_hear.model_heard_logs``, given by
    the caller because ``io`` does not import ``realgames``; None = no hearing) every episode
    carries what each player heard from its teammates (``heard_rcl_speaker``
    (T+1, 23) int8, the speaker's object index or -1, and ``heard_rcl_text`` (T+1, 23) bytes, the
    real say text; :func:`_rcl_hearing`), which ``replay_observations`` decodes into the trackers
    as the live match's hearing does; meta ``hearing`` says where it came from. Without an rcl
    the episode has no hearing (as before) and meta ``hearing_note`` says so. A malformed or
    truncated rcl raises ``ValueError`` naming the file.
    """
    from ..core.referee import PLAY_MODES
    from ..core.sensor import advance_see_counter
    from .episodes import EPISODE_VERSION, Episode

    header, frames = read_rcg(path)
    frames = list(frames)
    if not frames:
        raise RcgError(f"{path}: no shows")
    auto = isinstance(rcl, str) and rcl == "auto"
    if auto:
        rcl = rcl_beside(path)
    rules, hearing = hearing, None
    if rcl is not None and rules is not None:
        if not Path(rcl).is_file():
            raise FileNotFoundError(f"text log not found: {rcl}")
        hearing = _rcl_hearing(path, rcl, header, frames, seed, rules)
    cuts = [0, len(frames)]
    if halves:
        half = int(header.server_param.get("half_time", 300) * 10)
        k = next((i for i, f in enumerate(frames) if f.cycle > half), len(frames))
        cuts = [0, k, len(frames)]
    if parts > 1:
        cuts = sorted({int(round(a + (b - a) * i / parts)) for a, b in zip(cuts[:-1], cuts[1:])
                       for i in range(parts + 1)})
    from ..core.sensor import VIEW_CONE_DEG

    width_of = {w: i for i, w in enumerate(VIEW_CONE_DEG)}  # logged cone width [deg] -> 0/1/2
    out = []
    for a, b in zip(cuts[:-1], cuts[1:]):
        if b <= a:  # e.g. the second half of a log that ends in the first
            continue
        part = frames[a:b]
        n = len(part)
        arr = {"pos": np.zeros((n, 23, 2)), "vel": np.zeros((n, 23, 2)), "body": np.zeros((n, 23)),
               "neck": np.zeros((n, 23)), "view_width": np.ones((n, 23), np.int8), "focus": np.zeros((n, 23, 2)),
               "saw": np.zeros((n, 23), bool), "play_mode": np.zeros(n, np.int8), "score": np.zeros((n, 2), np.int16)}
        counter = np.zeros(23, np.int64)
        for t, fr in enumerate(part):
            p = np.nan_to_num(fr.players)
            arr["pos"][t, 0], arr["vel"][t, 0] = fr.ball[:2], fr.ball[2:]
            arr["pos"][t, 1:], arr["vel"][t, 1:] = p[:, 0:2], p[:, 2:4]
            arr["body"][t, 1:] = np.deg2rad(p[:, 4])
            arr["neck"][t, 1:] = np.deg2rad(p[:, 5])
            arr["view_width"][t, 1:] = [width_of.get(float(w), 1) for w in p[:, 6]]
            arr["focus"][t, 1:, 0], arr["focus"][t, 1:, 1] = p[:, 8], np.deg2rad(p[:, 9])
            due = advance_see_counter(counter, arr["view_width"][t].astype(np.int64))
            due[0] = False
            arr["saw"][t] = due
            arr["play_mode"][t] = PLAY_MODES.index(fr.play_mode if fr.play_mode in PLAY_MODES else "other")
            arr["score"][t] = fr.score
        import dataclasses

        from .. import __version__

        meta = {"format": "ss2d-vision episode", "version": EPISODE_VERSION, "package_version": __version__,
                "game_index": len(out), "seed": seed, "sensor_seed": seed + len(out), "cycles": n - 1,
                "teams": ["rcg", "rcg"], "team_names": list(header.teams), "sensor_mode": "quantize",
                "params": dataclasses.asdict(header.params()), "source": str(path), "frames": [a, b],
                "final_score": list(part[-1].score),
                # what the game log carried, so that write_episode_rcg writes the real header back
                "rcg_server_param": header.server_param, "rcg_player_param": header.player_param,
                "player_types": header.player_types,
                "player_type_ids": [int(v) if np.isfinite(v) else 0 for v in part[0].players[:, 14]]}
        if hearing is not None:
            arr["heard_rcl_speaker"], arr["heard_rcl_text"] = hearing[0][a:b].copy(), hearing[1][a:b].copy()
            meta["hearing"] = {"source": "rcl", "rcl": str(rcl), "seed": seed,
                               "rule": "rcssserver 19 hearing rules (realgames.check_hear.model_heard_logs)",
                               "messages": int((arr["heard_rcl_speaker"] >= 0).sum()),
                               "extra_dropped_in_log": hearing[2]["extra_dropped"]}
        else:
            meta["hearing_note"] = (
                "no hearing rules given (rcg_episodes(..., hearing=realgames.check_hear.model_heard_logs)): "
                "this episode has no hearing" if rules is None and rcl is not None
                else f"no text log (.rcl) beside {path}: this episode has no hearing" if auto
                else "no text log given: this episode has no hearing")
        out.append(Episode(arr, meta))
    return out
