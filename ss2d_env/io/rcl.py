"""Streaming reader of rcssserver text logs (``.rcl``): every command the clients sent, the referee.

A line is ``T,S<TAB>Recv NAME: (cmd ...)(cmd ...)...`` (a client's commands, received in cycle
``T`` at stoppage step ``S``) or ``T,S<TAB>(referee MODE)``. ``NAME`` is ``TEAM_UNUM`` for a
player (the team name may hold underscores) or ``TEAM_Coach``. Commands are top-level
parenthesised groups; a ``say`` message is a double-quoted string that may hold parentheses
(``(say "RE8I(3-/oT")``). The reader is one pass over each line with a small state machine
(quotes, nesting depth): linear-time, no regular expression meets the user's text. Every error
names the file and line; ``tolerant=True`` counts bad lines in ``stats`` and goes on.

A command stamped ``T,0`` acts on the state of rcg frame ``T`` and shapes frame ``T+1``; a say
sent at ``T,S`` is heard at the next step: cycle ``T+1`` in play, ``T,S+1`` during a stoppage
(measured on real heard files: ``ss2d_env.realgames.check_hear``).
"""

from __future__ import annotations

import gzip
import io
import os
from collections.abc import Iterator
from dataclasses import dataclass

__all__ = ["RclError", "RclCommand", "RclReferee", "read_rcl", "split_commands", "MAX_LINE"]

MAX_LINE = 1 << 16  # [characters] a longer line is refused (a real line is < 300)


class RclError(ValueError):
    """A malformed rcl line (the message names the file and line)."""


@dataclass(frozen=True)
class RclCommand:
    """One command of one client: ``(name args)`` received at ``cycle``, ``stopped``.

    ``unum`` is 1..11 for a player, 0 for the coach; ``args`` the command's argument text as
    sent (for ``say``: the message without its quotes; nested groups kept as text).
    """

    cycle: int
    stopped: int
    team: str
    unum: int
    name: str
    args: str
    line: int


@dataclass(frozen=True)
class RclReferee:
    """A referee message (a play mode such as ``play_on``, ``goal_l_1``) at ``cycle``, ``stopped``."""

    cycle: int
    stopped: int
    mode: str
    line: int


def _open(path) -> io.TextIOBase:
    raw = open(path, "rb")  # noqa: SIM115  (closed by the wrapper)
    if raw.read(2) == b"\x1f\x8b":
        raw.seek(0)
        return io.TextIOWrapper(gzip.GzipFile(fileobj=raw), encoding="latin-1", newline="\n")
    raw.seek(0)
    return io.TextIOWrapper(raw, encoding="latin-1", newline="\n")


def split_commands(text: str) -> list[tuple[str, str]]:
    """``(dash 100)(say "a(b")(ear (off opp))`` -> ``[("dash", "100"), ("say", "a(b"), ("ear", "(off opp)")]``.

    One pass; raises ``ValueError`` for unbalanced parentheses, an unclosed quote, text outside
    the groups or an empty group.

    >>> split_commands('(turn 30)(say "x)y")')
    [('turn', '30'), ('say', 'x)y')]
    """
    out: list[tuple[str, str]] = []
    depth, start, quoted = 0, -1, False
    for i, ch in enumerate(text):
        if quoted:
            if ch == '"':
                quoted = False
            continue
        if ch == '"':
            if depth == 0:
                raise ValueError(f"quote outside a command at column {i + 1}")
            quoted = True
        elif ch == "(":
            if depth == 0:
                start = i + 1
            depth += 1
        elif ch == ")":
            depth -= 1
            if depth < 0:
                raise ValueError(f"unbalanced ')' at column {i + 1}")
            if depth == 0:
                out.append(_command(text[start:i]))
        elif depth == 0 and not ch.isspace():
            raise ValueError(f"text outside a command at column {i + 1}: {text[i:i + 20]!r}")
    if quoted:
        raise ValueError("unclosed '\"' (a line cut short?)")
    if depth:
        raise ValueError("unbalanced '(' (a line cut short?)")
    return out


def _command(body: str) -> tuple[str, str]:
    body = body.strip()
    name, _, args = body.partition(" ")
    if not name:
        raise ValueError("empty command '()'")
    args = args.strip()
    if name == "say" and len(args) >= 2 and args[0] == '"' and args[-1] == '"':
        args = args[1:-1]
    return name, args


def _stamp(text: str) -> tuple[int, int]:
    cycle, sep, stopped = text.partition(",")
    if not sep or not cycle.isdigit() or not stopped.isdigit():
        raise ValueError(f"bad time stamp {text!r} (want CYCLE,STOPPED)")
    return int(cycle), int(stopped)


def _client(name: str) -> tuple[str, int]:
    team, sep, who = name.rpartition("_")
    if not sep or not team:
        raise ValueError(f"bad client name {name!r} (want TEAM_UNUM or TEAM_Coach)")
    if who == "Coach":
        return team, 0
    if not who.isdigit() or not 1 <= int(who) <= 11:
        raise ValueError(f"bad player number in {name!r} (want 1..11)")
    return team, int(who)


def read_rcl(path: str | os.PathLike[str], *, tolerant: bool = False,
             stats: dict | None = None) -> Iterator[RclCommand | RclReferee]:
    """Yield the commands and referee messages of an rcl log in file order.

    ``stats`` (if given) gets ``lines``, ``commands``, ``referee``, ``bad_lines`` and
    ``first_bad`` (the first few "line N: why"). Other kinds of lines (a log's own notes)
    count as bad.
    """
    st = stats if stats is not None else {}
    st.update(lines=0, commands=0, referee=0, bad_lines=0, first_bad=[])
    try:
        fh = _open(path)
    except OSError as exc:
        raise FileNotFoundError(f"{path}: cannot open ({exc.strerror or exc})") from None
    with fh:
        lineno = 0
        try:
            for lineno, line in enumerate(fh, 1):  # noqa: B007  (lineno used after the loop for errors)
                st["lines"] = lineno
                line = line.rstrip("\r\n")
                if not line:
                    continue
                try:
                    yield from _parse_line(line, lineno, st)
                except ValueError as exc:
                    if not tolerant:
                        raise RclError(f"{path}:{lineno}: {exc}") from None
                    st["bad_lines"] += 1
                    if len(st["first_bad"]) < 5:
                        st["first_bad"].append(f"line {lineno}: {exc}")
        except (EOFError, gzip.BadGzipFile, OSError) as exc:
            raise RclError(f"{path}:{lineno + 1}: corrupt or truncated file ({exc})") from None


def _parse_line(line: str, lineno: int, st: dict):
    if len(line) > MAX_LINE:
        raise ValueError(f"line longer than {MAX_LINE} characters")
    stamp, tab, rest = line.partition("\t")
    if not tab:
        raise ValueError("no tab after the time stamp")
    cycle, stopped = _stamp(stamp)
    if rest.startswith("Recv "):
        name, colon, cmds = rest[5:].partition(": ")
        if not colon:
            raise ValueError("no ': ' after the client name")
        team, unum = _client(name)
        parsed = split_commands(cmds)
        for cmd, args in parsed:
            st["commands"] += 1
            yield RclCommand(cycle, stopped, team, unum, cmd, args, lineno)
    elif rest.startswith("(referee "):
        parsed = split_commands(rest)
        if len(parsed) != 1 or not parsed[0][1] or " " in parsed[0][1]:
            raise ValueError(f"bad referee message {rest[:60]!r}")
        st["referee"] += 1
        yield RclReferee(cycle, stopped, parsed[0][1], lineno)
    else:
        raise ValueError(f"neither 'Recv NAME: ...' nor '(referee ...)': {rest[:40]!r}")
