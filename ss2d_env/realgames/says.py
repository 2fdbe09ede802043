"""What the players of a real game said: every say of an ``.rcl`` decoded in librcsc's formats.

``decode_says(rcl)`` reads each player's ``(say "...")`` with :func:`ss2d_env.core.say_messages.decode_say`
and counts, per team and in total, the messages, the items per type and the decode rate (the
share of player says decoded to the end). A say that is empty, too long, has an unknown header,
a character outside the alphabet or an item cut short is counted under its reason, with a few
examples, and skipped; a malformed rcl line is counted (``rcl.bad_lines``) and skipped; a file cut
short ends the count where it breaks (``rcl.error``). Coach says (``(freeform ...)`` from the
coach) are counted apart.

With ``truth`` (a game folder's ``truth.npz``) it also measures the decoded positions against
the true state: HELIOS says where the ball and players *will be* next cycle (its queued next
ball position, ``pos + vel`` of players), so an item said at frame ``f`` is compared with frame
``f + 1`` in the server frame (a right player's items rotated by :func:`to_global`).
"""

from __future__ import annotations

import math
import os
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np

from ss2d_env.core.say_messages import (
    SAY_FORMATS,
    Ball,
    BallGoalie,
    BallPlayer,
    GoalieAndPlayer,
    Pass,
    Players,
    SayDecodeError,
    decode_say,
    to_global,
)
from ss2d_env.io.rcl import RclCommand, RclError, read_rcl

__all__ = ["decode_says", "says_in_game_dir", "format_says"]

_EXAMPLES = 3  # examples kept per failure reason


def _team_stats() -> dict:
    return {"says": 0, "decoded": 0, "messages": Counter(), "items": Counter(), "undecoded": Counter(),
            "examples": defaultdict(list)}


def _load_truth(path) -> dict:
    try:
        with np.load(path, allow_pickle=False) as z:
            t = {k: np.asarray(z[k]) for k in ("cycle", "stopped", "ball", "players", "teams")}
    except KeyError as exc:
        raise ValueError(f"{path}: truth file lacks the array {exc}") from None
    except OSError as exc:
        raise FileNotFoundError(f"{path}: cannot read the truth file ({exc})") from None
    t["frame"] = {(int(c), int(s)): i for i, (c, s) in enumerate(zip(t["cycle"], t["stopped"], strict=True))}
    return t


def _said_positions(item) -> tuple[list, list]:
    """``(ball positions, [(speaker's player number, position)])`` of one item (speaker's numbers 1..22)."""
    if isinstance(item, Ball):
        return [item.pos], []
    if isinstance(item, Pass):
        return [item.ball_pos], []
    if isinstance(item, BallGoalie):
        return [item.ball_pos], []
    if isinstance(item, BallPlayer):
        return [item.ball_pos], [(item.unum, item.player_pos)]
    if isinstance(item, GoalieAndPlayer):
        return [], [(item.unum, item.player_pos)]
    if isinstance(item, Players):
        return [], list(item.players)
    return [], []


def _player_slot(side: str, unum: int) -> int:
    """Index 0..21 (l1..l11, r1..r11) of the speaker's player ``unum`` (1..11 own team, 12..22 the other)."""
    own = 0 if side == "l" else 11
    return own + unum - 1 if unum <= 11 else (11 - own) + unum - 12


def _errors(truth: dict, cmd: RclCommand, side: str, items: list, acc: dict) -> None:
    f = truth["frame"].get((cmd.cycle, cmd.stopped))
    if f is None or f + 1 >= len(truth["cycle"]):
        return
    ball, players = truth["ball"][f + 1], truth["players"][f + 1]
    for item in items:
        balls, said = _said_positions(to_global(item, side))
        for x, y in balls:
            acc["ball"].append(math.hypot(x - ball[0], y - ball[1]))
        for unum, (x, y) in said:
            p = players[_player_slot(side, unum)]
            acc["player"].append(math.hypot(x - p[0], y - p[1]))


def _summary(errors: list[float]) -> dict:
    if not errors:
        return {"n": 0}
    e = np.asarray(errors)
    return {"n": int(e.size), "median_m": round(float(np.median(e)), 3),
            "p90_m": round(float(np.percentile(e, 90)), 3), "within_1m": round(float((e < 1.0).mean()), 4)}


def decode_says(rcl_path: str | os.PathLike[str], *, truth: str | os.PathLike[str] | None = None) -> dict:
    """Decode every say of an rcl log; counts per team and type, decode rate, failures by reason.

    Returns a JSON-ready dict: ``says`` (player says), ``decoded``, ``decode_rate`` (decoded /
    says; 1.0 when there are none), ``messages`` (says by their first header), ``items`` (all
    items by header), ``undecoded`` (by reason) and ``examples`` (a few ``{line, text, why}`` per
    reason), the same per team under ``teams``, ``coach`` (coach says: ``freeform`` and
    ``other``), ``rcl`` (lines, bad lines, an ``error`` if the file is cut short) and, with
    ``truth``, ``accuracy`` (decoded ball and player positions against the true state of the
    next frame, metres). ``FileNotFoundError`` if a file is missing.
    """
    tr = _load_truth(truth) if truth is not None else None
    sides = {str(tr["teams"][0]): "l", str(tr["teams"][1]): "r"} if tr is not None else {}
    teams: dict[str, dict] = {}
    coach = Counter()
    acc: dict[str, list] = {"ball": [], "player": []}
    stats: dict = {}
    error = None
    try:
        for cmd in read_rcl(rcl_path, tolerant=True, stats=stats):
            if not isinstance(cmd, RclCommand) or cmd.name != "say":
                continue
            if cmd.unum == 0:
                coach["freeform" if cmd.args.startswith("(freeform") else "other"] += 1
                continue
            st = teams.setdefault(cmd.team, _team_stats())
            st["says"] += 1
            try:
                items = decode_say(cmd.args, sender=cmd.unum)
            except SayDecodeError as exc:
                st["undecoded"][exc.reason] += 1
                if len(st["examples"][exc.reason]) < _EXAMPLES:
                    st["examples"][exc.reason].append({"line": cmd.line, "text": cmd.args, "why": str(exc)})
                continue
            st["decoded"] += 1
            st["messages"][cmd.args[0]] += 1
            st["items"].update(_headers(cmd.args, items))
            if tr is not None and cmd.team in sides:
                _errors(tr, cmd, sides[cmd.team], items, acc)
    except RclError as exc:
        error = str(exc)
    out = _totals(teams)
    out.update(file=str(rcl_path), coach=dict(coach),
               rcl={"lines": stats.get("lines", 0), "bad_lines": stats.get("bad_lines", 0),
                    "first_bad": stats.get("first_bad", []), "error": error})
    if tr is not None:
        out["accuracy"] = {"frame": "said at frame f, compared with the truth of frame f + 1",
                           "ball": _summary(acc["ball"]), "player": _summary(acc["player"])}
    return out


def _headers(text: str, items: list) -> list[str]:
    """The header characters of the decoded ``items`` of ``text``, in order."""
    heads, i = [], 0
    for _ in items:
        heads.append(text[i])
        i += SAY_FORMATS[text[i]].length
    return heads


def _rate(decoded: int, says: int) -> float:
    return round(decoded / says, 6) if says else 1.0


def _finish(st: dict) -> dict:
    return {"says": st["says"], "decoded": st["decoded"], "decode_rate": _rate(st["decoded"], st["says"]),
            "messages": dict(st["messages"].most_common()), "items": dict(st["items"].most_common()),
            "undecoded": dict(st["undecoded"]), "examples": dict(st["examples"])}


def _totals(teams: dict) -> dict:
    total = _team_stats()
    for st in teams.values():
        total["says"] += st["says"]
        total["decoded"] += st["decoded"]
        for key in ("messages", "items", "undecoded"):
            total[key].update(st[key])
        for reason, ex in st["examples"].items():
            total["examples"][reason].extend(ex[:_EXAMPLES - len(total["examples"][reason])])
    out = _finish(total)
    out["teams"] = {name: _finish(st) for name, st in teams.items()}
    return out


def says_in_game_dir(game_dir: str | os.PathLike[str]) -> dict:
    """:func:`decode_says` on ``GAME_DIR/raw/game.rcl[.gz]``, with ``GAME_DIR/truth.npz`` when present."""
    game_dir = Path(game_dir)
    if not game_dir.is_dir():
        raise FileNotFoundError(f"{game_dir}: no such game folder")
    for name in ("game.rcl.gz", "game.rcl"):
        rcl = game_dir / "raw" / name
        if rcl.exists():
            break
    else:
        raise FileNotFoundError(f"{game_dir}: no raw/game.rcl.gz or raw/game.rcl")
    truth = game_dir / "truth.npz"
    return decode_says(rcl, truth=truth if truth.exists() else None)


def format_says(res: dict) -> str:
    """A few lines for the terminal: decode rate and counts per team, failures, accuracy."""
    lines = [f"{res['file']}: {res['decoded']}/{res['says']} player says decoded "
             f"(decode_rate {res['decode_rate']:.4f}); coach says {res['coach'] or 0}"]
    for name, st in res["teams"].items():
        lines.append(f"  {name}: {st['decoded']}/{st['says']} ({st['decode_rate']:.4f}) messages "
                     + " ".join(f"{h}:{n}" for h, n in st["messages"].items()))
        if st["undecoded"]:
            lines.append("    undecoded " + " ".join(f"{k}:{n}" for k, n in st["undecoded"].items()))
    if res["rcl"]["bad_lines"] or res["rcl"]["error"]:
        lines.append(f"  rcl: {res['rcl']['bad_lines']} bad lines; {res['rcl']['error'] or 'read to the end'}")
    for kind, s in res.get("accuracy", {}).items():
        if isinstance(s, dict) and s.get("n"):
            lines.append(f"  {kind} positions vs truth of the next frame: median {s['median_m']} m, "
                         f"p90 {s['p90_m']} m (n={s['n']})")
    return "\n".join(lines)
