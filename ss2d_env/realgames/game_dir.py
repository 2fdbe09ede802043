"""Where a real game folder keeps its files (the layout of ``shared/data/helios_games/gameN``).

``raw/game.rcg[.gz]`` (the server's game log), ``raw/game.rcl[.gz]`` (every command),
``see_<side>_<unum>.csv.gz`` (what a logged player saw), ``belief_<side>_<unum>.csv.gz`` (what
its librcsc world model believed), ``heard_<side>_<unum>.txt.gz`` (what it heard).

Every reader checks what it reads: a missing file raises ``FileNotFoundError`` naming it; a
corrupt one (bad gzip, a missing column, a non-numeric or non-finite number, an unknown object
kind) raises ``ValueError`` naming the file and the line. Readers are one pass, linear in the
file's size.
"""

from __future__ import annotations

import csv
import gzip
import io
import math
import zlib
from collections import defaultdict
from collections.abc import Iterable, Iterator
from pathlib import Path

from ss2d_env.core.constants import object_index

__all__ = ["rcg_path", "rcl_path", "heard_paths", "see_paths", "observer_files", "parse_observer", "load_see_csv",
           "load_belief_csv",
           "check_frames", "SEE_COLUMNS", "BELIEF_COLUMNS"]

SEE_COLUMNS = ("frame", "obj", "team", "target_side", "target_unum", "dist", "dir", "dist_chg", "dir_chg",
               "body_dir", "head_dir")
BELIEF_COLUMNS = ("frame", "kind", "target_side", "target_unum", "x", "y", "pos_count")
SEE_OBJECTS = ("ball", "ball_close", "player", "player_close")
BELIEF_KINDS = ("self", "ball", "t", "o", "ut", "uo", "u")
_FILE_KINDS = ("see", "belief", "heard")
_SUFFIX = {"see": ".csv.gz", "belief": ".csv.gz", "heard": ".txt.gz"}


def rcg_path(game_dir: str | Path) -> Path:
    """The game log of ``game_dir``; ``FileNotFoundError`` naming the folder if there is none."""
    game_dir = Path(game_dir)
    if not game_dir.is_dir():
        raise FileNotFoundError(f"{game_dir}: not a game folder")
    for name in ("raw/game.rcg.gz", "raw/game.rcg", "game.rcg.gz", "game.rcg"):
        if (game_dir / name).exists():
            return game_dir / name
    raise FileNotFoundError(f"no game log (raw/game.rcg[.gz]) in {game_dir}")


def _kind_paths(game_dir: Path, kind: str) -> dict[str, Path]:
    prefix, suffix = f"{kind}_", _SUFFIX[kind]
    return {p.name[len(prefix):-len(suffix)]: p for p in sorted(game_dir.glob(f"{prefix}*{suffix}"))}


def heard_paths(game_dir: str | Path) -> dict[str, Path]:
    """``{"l_9": path, ...}``: the heard files of ``game_dir`` (``heard_<side>_<unum>.txt.gz``)."""
    return _kind_paths(Path(game_dir), "heard")


def rcl_path(game_dir: str | Path) -> Path:
    """The text log of ``game_dir`` (``raw/game.rcl[.gz]``); ``FileNotFoundError`` naming the folder."""
    game_dir = Path(game_dir)
    for name in ("raw/game.rcl.gz", "raw/game.rcl", "game.rcl.gz", "game.rcl"):
        if (game_dir / name).exists():
            return game_dir / name
    raise FileNotFoundError(f"no text log (raw/game.rcl[.gz]) in {game_dir}")


def see_paths(game_dir: str | Path) -> dict[str, Path]:
    """``{"l_9": path, ...}``: the see logs of the recorded players of ``game_dir``."""
    return _kind_paths(Path(game_dir), "see")


def parse_observer(name: str) -> int:
    """``"l_9"`` -> object index 9, ``"r_1"`` -> 12; ``ValueError`` for anything else."""
    side, _, unum = str(name).strip().partition("_")
    if side not in ("l", "r") or not unum.isdigit() or not 1 <= int(unum) <= 11:
        raise ValueError(f"observer must look like l_9 or r_1 (side l/r, unum 1..11), got {name!r}")
    return object_index(side, int(unum))


def observer_files(game_dir: str | Path, observers: Iterable[str] | None = None,
                   kinds: tuple[str, ...] = ("see",)) -> dict[str, dict[str, Path]]:
    """``{"l_9": {"see": path, "belief": path}, ...}`` for the observers of ``game_dir``.

    ``observers=None`` takes every observer that has all ``kinds`` of files. A requested
    observer without them raises ``FileNotFoundError`` listing those available; none at all
    raises ``FileNotFoundError`` naming the folder and the files looked for.
    """
    game_dir = Path(game_dir)
    if not game_dir.is_dir():
        raise FileNotFoundError(f"{game_dir}: not a game folder")
    bad = [k for k in kinds if k not in _FILE_KINDS]
    if bad:
        raise ValueError(f"file kinds must be among {_FILE_KINDS}, got {bad}")
    found = {k: _kind_paths(game_dir, k) for k in kinds}
    available = sorted(set.intersection(*(set(v) for v in found.values())) if found else set())
    wanted = " and ".join(f"{k}_<side>_<unum>{_SUFFIX[k]}" for k in kinds)
    if observers is None:
        names = available
    else:
        names = [str(o).strip() for o in observers]
        if not names:
            raise ValueError("no observers given")
        for n in names:
            parse_observer(n)
        missing = [n for n in names if n not in available]
        if missing:
            raise FileNotFoundError(f"{game_dir}: no {wanted} for observer(s) {', '.join(missing)}; "
                                    f"available: {', '.join(available) or 'none'}")
    if not names:
        raise FileNotFoundError(f"no {wanted} files in {game_dir}")
    return {n: {k: found[k][n] for k in kinds} for n in names}


def _csv_rows(path: str | Path, columns: tuple[str, ...], what: str) -> Iterator[tuple[str, dict]]:
    """``("file:line", row)`` of a gzipped CSV with at least ``columns``; errors name the line."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{what} not found: {path}")
    line = 1
    try:
        with io.TextIOWrapper(gzip.open(path, "rb"), encoding="utf-8", newline="") as fh:
            reader = csv.DictReader(fh)
            header = reader.fieldnames
            if not header:
                raise ValueError(f"{path}: empty {what} (no header line)")
            lacking = [c for c in columns if c not in header]
            if lacking:
                raise ValueError(f"{path}:1: {what} lacks the column(s) {', '.join(lacking)}")
            for row in reader:
                line = reader.line_num
                if None in row or None in row.values():
                    raise ValueError(f"{path}:{line}: {len(header)} fields expected")
                yield f"{path}:{line}", row
    except (OSError, EOFError, UnicodeDecodeError, csv.Error, zlib.error) as exc:
        raise ValueError(f"{path}: corrupt {what} after line {line} ({exc})") from None


def _int(row: dict, col: str, where: str, *, empty: int | None = None) -> int:
    v = row[col]
    if v == "" and empty is not None:
        return empty
    try:
        return int(v)
    except ValueError:
        raise ValueError(f"{where}: column {col!r} must be an integer, got {v!r}") from None


def _float(row: dict, col: str, where: str, *, optional: bool = False) -> float | None:
    v = row[col]
    if v == "" and optional:
        return None
    try:
        x = float(v)
    except ValueError:
        x = math.nan
    if not math.isfinite(x):
        raise ValueError(f"{where}: column {col!r} must be a finite number, got {v!r}")
    return x


def _pair(row: dict, a: str, b: str, where: str) -> tuple[float | None, float | None]:
    x, y = _float(row, a, where, optional=True), _float(row, b, where, optional=True)
    if (x is None) != (y is None):
        raise ValueError(f"{where}: columns {a!r} and {b!r} must both be given or both be empty")
    return x, y


def _target(row: dict, where: str, *, need_side: bool) -> tuple[str, int]:
    side, unum = row["target_side"], _int(row, "target_unum", where, empty=0)
    if side not in ("", "l", "r") or (need_side and side == ""):
        raise ValueError(f"{where}: column 'target_side' must be l or r{'' if need_side else ' or empty'}, "
                         f"got {side!r}")
    if not 0 <= unum <= 11 or (need_side and unum == 0):
        raise ValueError(f"{where}: column 'target_unum' must be {'1' if need_side else '0'}..11, got {unum}")
    return side, unum


def load_see_csv(path: str | Path) -> dict[int, list[dict]]:
    """Rows of a see CSV grouped by frame (frames >= 0), in message order.

    Each row is ``{"obj", "team", "target_side", "target_unum" (int, 0 = unknown), "dist" [m],
    "dir" [deg], "dist_chg" [m/cycle], "dir_chg" [deg/cycle], "body_dir", "head_dir" [deg]}``
    with ``None`` where the message gave no such token. A missing file raises
    ``FileNotFoundError``; a corrupt one ``ValueError`` naming the file and line.
    """
    out: dict[int, list[dict]] = defaultdict(list)
    for where, row in _csv_rows(path, SEE_COLUMNS, "see log"):
        f = _int(row, "frame", where)
        obj = row["obj"]
        if obj not in SEE_OBJECTS:
            raise ValueError(f"{where}: column 'obj' must be one of {', '.join(SEE_OBJECTS)}, got {obj!r}")
        side, unum = _target(row, where, need_side=False)
        dist_chg, dir_chg = _pair(row, "dist_chg", "dir_chg", where)
        body_dir, head_dir = _pair(row, "body_dir", "head_dir", where)
        rec = {"obj": obj, "team": row["team"], "target_side": side, "target_unum": unum,
               "dist": _float(row, "dist", where), "dir": _float(row, "dir", where), "dist_chg": dist_chg,
               "dir_chg": dir_chg, "body_dir": body_dir, "head_dir": head_dir}
        if f >= 0:
            out[f].append(rec)
    return out


def load_belief_csv(path: str | Path) -> dict[int, list[tuple[int, float, float, int]]]:
    """Frame -> ``[(object index, x [m], y [m], pos_count)]`` of a belief CSV (frames >= 0).

    Only the ball and players of known side and number (kinds ``ball``, ``t``, ``o``) are kept.
    A missing file raises ``FileNotFoundError``; a corrupt one ``ValueError`` naming the file
    and line.
    """
    out: dict[int, list] = defaultdict(list)
    for where, row in _csv_rows(path, BELIEF_COLUMNS, "belief log"):
        f = _int(row, "frame", where)
        kind = row["kind"]
        if kind not in BELIEF_KINDS:
            raise ValueError(f"{where}: column 'kind' must be one of {', '.join(BELIEF_KINDS)}, got {kind!r}")
        if kind not in ("ball", "t", "o"):
            continue
        j = 0 if kind == "ball" else object_index(*_target(row, where, need_side=True))
        x, y = _float(row, "x", where), _float(row, "y", where)
        pc = _int(row, "pos_count", where)
        if pc < 0:
            raise ValueError(f"{where}: column 'pos_count' must be >= 0, got {pc}")
        if f >= 0:
            out[f].append((j, x, y, pc))
    return out


def check_frames(path: str | Path, rows_by_frame: dict, n_frames: int, log: str | Path) -> None:
    """Raise ``ValueError`` if ``path``'s rows name a frame beyond the ``n_frames`` of game log ``log``.

    A see or belief file of another game would otherwise be scored silently against this one.
    """
    last = max(rows_by_frame, default=-1)
    if last >= n_frames:
        raise ValueError(f"{path}: rows up to frame {last}, but the game log {log} has {n_frames} frames "
                         "(a file of another game?)")
