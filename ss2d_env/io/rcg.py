"""rcssserver text game logs (``.rcg``, ULG4/5/6, gzip or not): streaming reader and ULG6 writer.

Frames are the ``(show T ...)`` lines in order; during stoppages the server writes several shows
with the same cycle, numbered ``stopped`` = 0, 1, 2, ... Positions are metres in the server's
global frame, velocities metres/cycle, angles degrees (body absolute, neck relative), as logged
(rounded to 1e-4 m and 1e-3 deg by the server).
"""

from __future__ import annotations

import gzip
import io
import os
import re
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from .atomic import atomic_write

__all__ = ["RcgFrame", "RcgHeader", "read_rcg", "write_rcg", "episode_frames", "rcg_episodes", "RcgError",
           "PLAYER_FIELDS"]

PLAYER_FIELDS = ("x", "y", "vx", "vy", "body", "neck", "view_width", "view_high", "focus_dist", "focus_dir",
                 "stamina", "effort", "recovery", "capacity", "type", "state")
_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_BALL = re.compile(rf"\(\(b\) ({_NUM}) ({_NUM}) ({_NUM}) ({_NUM})\)")
_PLAYER = re.compile(
    rf"\(\((l|r) (\d+)\) (-?\d+) (0x[0-9a-fA-F]+|\d+) ((?:{_NUM} ?)+)"
    rf"\(v ([hl]) ({_NUM})\)(?: \(fp ({_NUM}) ({_NUM})\))? \(s ((?:{_NUM} ?)+)\)"
    r"(?: \(f [lr] \d+\))?(?: \(c [^()]*\))?\)")


class RcgError(ValueError):
    """A malformed game log: the line number and what was expected."""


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
    """One show: cycle, stoppage index, play mode, score, ball (x, y, vx, vy), players (22, F)."""

    frame: int
    cycle: int
    stopped: int
    play_mode: str
    score: tuple
    ball: np.ndarray
    players: np.ndarray  # rows l1..l11, r1..r11; columns PLAYER_FIELDS (NaN where absent)


def _open(path) -> io.TextIOBase:
    path = os.fspath(path)
    with open(path, "rb") as fh:
        magic = fh.read(2)
    if magic == b"\x1f\x8b":
        return io.TextIOWrapper(gzip.open(path, "rb"), encoding="utf-8", errors="replace")
    return open(path, encoding="utf-8", errors="replace")


def _params(line: str) -> dict:
    out = {}
    for k, v in re.findall(r"\((\w+) ([^()]*)\)", line):
        v = v.strip().strip('"')
        try:
            out[k] = float(v)
        except ValueError:
            out[k] = v
    return out


def _parse_show(line: str, lineno: int, frame: int, stopped: int, mode: str, score) -> RcgFrame:
    m = re.match(r"\(show (\d+) ", line)
    cycle = int(m.group(1))
    b = _BALL.search(line)
    if b is None:
        raise RcgError(f"line {lineno}: show {cycle} has no ball '((b) x y vx vy)'")
    ball = np.array([float(g) for g in b.groups()])
    players = np.full((22, len(PLAYER_FIELDS)), np.nan)
    for pm in _PLAYER.finditer(line):
        side, unum, ptype, state, nums, q, width, fd, fdir, stam = pm.groups()
        vals = nums.split()
        if len(vals) not in (6, 8):
            raise RcgError(f"line {lineno}: player ({side} {unum}) needs x y vx vy body neck [point], "
                           f"got {len(vals)} numbers")
        i = int(unum) - 1 + (0 if side == "l" else 11)
        if not 0 <= i < 22:
            raise RcgError(f"line {lineno}: player number {unum} out of 1..11")
        s = [float(v) for v in stam.split()] + [np.nan] * 4
        players[i] = [*map(float, vals[:6]), float(width), 1.0 if q == "h" else 0.0,
                      float(fd) if fd else 0.0, float(fdir) if fdir else 0.0, s[0], s[1], s[2], s[3],
                      float(ptype), float(int(state, 0))]
    if np.isnan(players[:, 0]).all():
        raise RcgError(f"line {lineno}: show {cycle} has no player entries")
    return RcgFrame(frame, cycle, stopped, mode, tuple(score), ball, players)


def read_rcg(path, *, tolerant: bool = False, stats: dict | None = None) -> tuple[RcgHeader, Iterator[RcgFrame]]:
    """Open a game log: (header, iterator over frames), reading one line at a time.

    The header (params, teams seen before the first show) is read eagerly. Malformed lines raise
    :class:`RcgError` with the line number, or with ``tolerant`` are skipped and counted in
    ``stats["bad_lines"]``.
    """
    stats = stats if stats is not None else {}
    stats.setdefault("bad_lines", 0)
    fh = _open(path)
    try:
        first = fh.readline()
    except (EOFError, OSError, gzip.BadGzipFile) as exc:
        fh.close()
        raise RcgError(f"{path}: corrupt or truncated file ({exc})") from None
    if not first:
        fh.close()
        raise RcgError(f"{path}: empty file")
    m = re.match(r"ULG(\d)", first)
    if m is None or int(m.group(1)) not in (4, 5, 6):
        fh.close()
        raise RcgError(f"{path}: line 1: expected a text game log header ULG4/ULG5/ULG6, got {first[:20]!r}")
    header = RcgHeader(version=int(m.group(1)))
    pending: list[tuple[int, str]] = []
    lineno = 1
    try:
        for line in fh:
            lineno += 1
            if line.startswith("(show "):
                pending.append((lineno, line))
                break
            _header_line(header, line)
    except (EOFError, OSError, gzip.BadGzipFile) as exc:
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
                        cyc = int(line[6:line.index(" ", 6)])
                        stopped = stopped + 1 if cyc == last_cycle else 0
                        yield _parse_show(line, no, n, stopped, mode, score)
                        last_cycle, n = cyc, n + 1
                    elif line.startswith("(playmode "):
                        mode = line.split()[2].rstrip(")")
                    elif line.startswith("(team "):
                        parts = line.strip("()\n ").split()
                        header.teams = (parts[2], parts[3])
                        score = (int(parts[4]), int(parts[5]))
                    elif not line.strip() or line.startswith(("(msg ", "(server_param", "(player_param",
                                                              "(player_type")):
                        continue
                    else:
                        raise RcgError(f"line {no}: unknown line {line[:40]!r}")
                except (RcgError, ValueError, IndexError) as exc:
                    if not tolerant:
                        raise RcgError(f"{path}: {exc}") from None
                    stats["bad_lines"] += 1
        except (EOFError, OSError, gzip.BadGzipFile) as exc:
            raise RcgError(f"{path}: corrupt or truncated file near line {no} ({exc})") from None
        finally:
            fh.close()

    return header, frames()


def _header_line(header: RcgHeader, line: str) -> None:
    if line.startswith("(server_param"):
        header.server_param = _params(line)
    elif line.startswith("(player_param"):
        header.player_param = _params(line)
    elif line.startswith("(player_type"):
        header.player_types.append(_params(line))
    elif line.startswith("(team "):
        parts = line.strip("()\n ").split()
        header.teams = (parts[2], parts[3])
        header.score = (int(parts[4]), int(parts[5]))
    elif line.startswith("(playmode "):
        header.play_mode = line.split()[2].rstrip(")")


def _g(x: float) -> str:
    return "%g" % round(float(x), 4)


def write_rcg(path, frames, *, teams=("TeamA", "TeamB"), server_param: dict | None = None) -> int:
    """Write frames (RcgFrame-like) as a ULG6 log atomically; return the number of shows."""
    def write(fh):
        out = io.TextIOWrapper(fh, encoding="utf-8", newline="\n")
        out.write("ULG6\n")
        params = {"half_time": 300, "nr_normal_halfs": 2, "game_log_version": 6, **(server_param or {})}
        out.write("(server_param " + "".join(f"({k} {_g(v) if isinstance(v, (int, float)) else v})"
                                             for k, v in params.items()) + ")\n")
        mode, score, n = None, None, 0
        for fr in frames:
            if fr.play_mode != mode:
                out.write(f"(playmode {fr.cycle} {fr.play_mode})\n")
                mode = fr.play_mode
            if tuple(fr.score) != score:
                out.write(f"(team {fr.cycle} {teams[0]} {teams[1]} {fr.score[0]} {fr.score[1]})\n")
                score = tuple(fr.score)
            parts = [f"(show {fr.cycle} ((b) " + " ".join(_g(v) for v in fr.ball) + ")"]
            for i in range(22):
                p = fr.players[i]
                side, unum = ("l", i + 1) if i < 11 else ("r", i - 10)
                state = int(p[15]) if np.isfinite(p[15]) else 1
                ptype = int(p[14]) if np.isfinite(p[14]) else 0
                nums = " ".join(_g(v) for v in p[:6])
                stam = " ".join(_g(v if np.isfinite(v) else d) for v, d in zip(p[10:14], (8000, 1, 1, 130600)))
                parts.append(f" (({side} {unum}) {ptype} 0x{state:x} {nums} (v {'h' if p[7] else 'l'} {_g(p[6])})"
                             f" (fp {_g(p[8])} {_g(p[9])}) (s {stam}))")
            out.write("".join(parts) + ")\n")
            n += 1
        out.flush()
        out.detach()
        count[0] = n

    count = [0]
    atomic_write(path, write)
    return count[0]


def episode_frames(episode) -> Iterator[RcgFrame]:
    """The frames of a recorded ss2d-vision game (``ss2d_env.io.episodes``), cycles 1..T."""
    from ..core.referee import PLAY_MODES

    a = episode.arrays
    width_deg = np.array([60.0, 120.0, 180.0])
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
        players[:, 10:14] = (8000.0, 1.0, 1.0, 130600.0)  # stamina is not recorded in episodes
        players[:, 14] = 0.0
        players[:, 15] = 0x1
        players[[0, 11], 15] = 0x9  # unum 1 of each side is the goalie
        yield RcgFrame(t - 1, t, 0, PLAY_MODES[int(a["play_mode"][t])], tuple(int(s) for s in a["score"][t]),
                       np.r_[a["pos"][t, 0], a["vel"][t, 0]], players)


def rcg_episodes(path, *, seed: int = 0, halves: bool = False, parts: int = 1):
    """Recorded games (``Episode``) from a real game log, for training and benchmarks.

    The true states, view widths, necks and focus points are the log's; the see schedule is
    rcssserver's counter model started at the first frame (the real phases are not in the log);
    the sightings are then the project's sensor on those states (``replay_observations``).
    ``halves`` splits the game at the second half's kick-off into two episodes; ``parts`` then
    cuts each piece into that many time-contiguous episodes (e.g. a training and a validation
    game from one half).
    """
    from ..core.referee import PLAY_MODES
    from ..core.sensor import advance_see_counter
    from .episodes import EPISODE_VERSION, Episode

    header, frames = read_rcg(path)
    frames = list(frames)
    if not frames:
        raise RcgError(f"{path}: no shows")
    cuts = [0, len(frames)]
    if halves:
        half = int(header.server_param.get("half_time", 300) * 10)
        k = next((i for i, f in enumerate(frames) if f.cycle > half), len(frames))
        cuts = [0, k, len(frames)]
    if parts > 1:
        cuts = sorted({int(round(a + (b - a) * i / parts)) for a, b in zip(cuts[:-1], cuts[1:])
                       for i in range(parts + 1)})
    width_of = {60.0: 0, 120.0: 1, 180.0: 2}
    out = []
    for a, b in zip(cuts[:-1], cuts[1:]):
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
                "final_score": list(part[-1].score)}
        out.append(Episode(arr, meta))
    return out
