"""``ss2d rcg check-hear``: rcssserver's say/hear rules (``core.hear``) against what real players heard.

For every observer with a ``heard_<side>_<unum>.txt.gz`` in a game folder, the rules are run on
the rcl's ``say``, ``attentionto`` and ``ear`` commands and the rcg's states, step by step, and
the model's delivery is compared with the teammate message the player really heard in each step
(frames >= 0; the before-kick-off steps have no state in the rcg). A listener-step is

- ``attention``: the attended teammate's say is cached (it spoke within range): one choice;
- ``single``: one teammate's say is cached and none of the attended one: one choice;
- ``random``: several are cached and none of the attended one: the server draws one;
- ``none``: nothing is cached.

Metrics (fractions; the goalie observers ``?_1`` apart from the field players):
``determined_precision`` (attention/single steps whose delivered message — speaker, text,
direction — is the one really heard), ``determined_recall`` (really heard messages outside random
steps that the model delivered so), ``candidate_recall`` (on random steps, the heard message is
among the cached ones), ``presence_agreement`` (message or none, every step), the shares of each
kind among the heard messages, the direction error, the self messages, and ``decode_rate`` (None:
the say decoder is another module's).
"""

from __future__ import annotations

import gzip
import io
import zlib
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ss2d_env.core.hear import (
    HearRules,
    deliver,
    draw,
    full_slots,
    hear_candidates,
    hear_direction,
    say_accepted,
    update_capacity,
)
from ss2d_env.io.rcg import PLAYER_FIELDS, read_rcg
from ss2d_env.io.rcl import RclCommand, read_rcl

from .game_dir import heard_paths, observer_files, parse_observer, rcg_path, rcl_path

__all__ = ["HeardMessage", "read_heard", "heard_paths", "rcl_path", "check_hear", "format_check_hear", "KINDS",
           "model_heard", "model_heard_logs"]

KINDS = ("attention", "single", "random", "none")
DIR_TOL = 1  # [deg] a delivered direction within this of the heard one matches (the log rounds positions)
_X, _Y, _BODY = (PLAYER_FIELDS.index(k) for k in ("x", "y", "body"))


@dataclass(frozen=True)
class HeardMessage:
    """One ``(hear ...)`` line of a heard file.

    ``kind``: ``our`` (a teammate's say: ``direction`` [deg, relative to the body], ``unum``,
    ``text``), ``self`` (its own say: ``text``), ``opp``, ``referee`` (``text`` = play mode) or
    ``other`` (coach messages, short forms). ``frame`` is -1 where the rcg has no show.
    """

    frame: int
    cycle: int
    stopped: int
    kind: str
    direction: int | None
    unum: int
    text: str
    line: int


def _quoted(body: str) -> tuple[str, str]:
    """``'"MSG")'`` -> (``MSG``, what follows the closing quote)."""
    if not body.startswith('"'):
        raise ValueError(f"expected a quoted message, got {body[:20]!r}")
    end = body.rfind('"')
    if end == 0:
        raise ValueError("unclosed '\"' in the message")
    return body[1:end], body[end + 1:]


def _parse_hear(msg: str) -> tuple[int, str, int | None, int, str]:
    if not msg.startswith("(hear ") or not msg.endswith(")"):
        raise ValueError(f"not a (hear ...) message: {msg[:40]!r}")
    t, _, rest = msg[6:-1].partition(" ")
    if not t.lstrip("-").isdigit():
        raise ValueError(f"bad time {t!r} in {msg[:40]!r}")
    who, _, rest = rest.partition(" ")
    if who == "self":
        text, tail = _quoted(rest)
        if tail:
            raise ValueError(f"text after the message: {tail[:20]!r}")
        return int(t), "self", None, 0, text
    if who == "referee":
        return int(t), "referee", None, 0, rest
    if who.lstrip("-").isdigit():
        team, _, rest = rest.partition(" ")
        if team == "our":
            unum, _, rest = rest.partition(" ")
            if not unum.isdigit() or not 1 <= int(unum) <= 11:
                raise ValueError(f"bad teammate number {unum!r}")
            text, tail = _quoted(rest)
            if tail:
                raise ValueError(f"text after the message: {tail[:20]!r}")
            return int(t), "our", int(who), int(unum), text
        if team == "opp":
            return int(t), "opp", int(who), 0, _quoted(rest)[0]
        raise ValueError(f"expected 'our' or 'opp' after the direction, got {team!r}")
    return int(t), "other", None, 0, f"{who} {rest}".strip()


def read_heard(path: str | Path) -> list[HeardMessage]:
    """The lines of a heard file (``frame<TAB>cycle<TAB>stopped<TAB>(hear ...)``), in order.

    One pass, linear in the file; a missing file raises ``FileNotFoundError``, a malformed or
    corrupt one ``ValueError`` naming the file and line.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"heard file not found: {path}")
    out: list[HeardMessage] = []
    lineno = 0
    try:
        with io.TextIOWrapper(gzip.open(path, "rb"), encoding="latin-1", newline="\n") as fh:
            for lineno, line in enumerate(fh, 1):  # noqa: B007  (lineno used after the loop for errors)
                line = line.rstrip("\r\n")
                if not line:
                    continue
                parts = line.split("\t", 3)
                try:
                    if len(parts) != 4:
                        raise ValueError("want frame<TAB>cycle<TAB>stopped<TAB>message")
                    frame, cycle, stopped = (int(p) for p in parts[:3])
                    t, kind, direction, unum, text = _parse_hear(parts[3])
                    if t != cycle:
                        raise ValueError(f"message time {t} is not the line's cycle {cycle}")
                except ValueError as exc:
                    raise ValueError(f"{path}:{lineno}: {exc}") from None
                out.append(HeardMessage(frame, cycle, stopped, kind, direction, unum, text, lineno))
    except (OSError, EOFError, zlib.error) as exc:
        raise ValueError(f"{path}:{lineno + 1}: corrupt or truncated heard file ({exc})") from None
    return out


# ----------------------------------------------------------------------------------------------
# the game's says, attention and ears, step by step
# ----------------------------------------------------------------------------------------------

@dataclass
class _Game:
    stamps: list  # every step (cycle, stopped) in time order
    frame_of: dict  # (cycle, stopped) -> rcg frame index
    xy: np.ndarray  # (N, 22, 2) [m]
    body: np.ndarray  # (N, 22) [deg]
    says: dict  # step -> [(player id 0..21, text)]
    focus: dict  # step -> {player id: focused player id or None}, the state after the step's commands
    ear: dict  # step -> {player id: (left on, right on)} where changed
    rules: HearRules
    rcg_attention: dict  # frame -> (22,) focused player id or -1, as logged


def _side_of(team: str, teams: tuple[str, str]) -> int | None:
    return 0 if team == teams[0] else 1 if team == teams[1] else None


def _attention(args: str, me: int, teams) -> int | None | str:
    """The focused player id, None for off, "keep" when the server ignores the command."""
    words = args.split()
    if words == ["off"]:
        return None
    if len(words) != 2 or not words[1].isdigit() or not 1 <= int(words[1]) <= 11:
        return "keep"
    own = me // 11
    who = words[0]
    side = {"our": own, "opp": 1 - own, "l": 0, "left": 0, "r": 1, "right": 1}.get(who, _side_of(who, teams))
    if side is None:
        return "keep"
    target = side * 11 + int(words[1]) - 1
    return "keep" if target == me else target


def _ear(args: str, me: int, teams, state: tuple[bool, bool]) -> tuple[bool, bool]:
    """The (left, right) complete-ear state after ``(ear (on|off TEAM [complete|partial]))``."""
    words = args.strip().strip("()").split()
    if len(words) < 2 or words[0] not in ("on", "off"):
        return state
    own = me // 11
    who = words[1]
    side = {"our": own, "opp": 1 - own, "left": 0, "l": 0, "right": 1, "r": 1}.get(who, _side_of(who, teams))
    if side is None or (len(words) > 2 and words[2] == "partial"):
        return state
    on = words[0] == "on"
    return (on, state[1]) if side == 0 else (state[0], on)


def _load_game(game_dir: Path) -> _Game:
    return _load_logs(rcg_path(game_dir), rcl_path(game_dir))


def _load_logs(rcg: Path, rcl: Path, parsed=None) -> _Game:
    """The game of the logs ``rcg`` and ``rcl``; ``parsed``: ``(header, frames)`` of ``rcg`` already read."""
    header, frames = read_rcg(rcg) if parsed is None else parsed
    rules = HearRules.from_mapping(header.server_param)
    frame_of, xy, body, att = {}, [], [], {}
    for fr in frames:
        frame_of[(fr.cycle, fr.stopped)] = fr.frame
        xy.append(fr.players[:, [_X, _Y]])
        body.append(fr.players[:, _BODY])
        if fr.attention is not None:
            a = fr.attention
            att[fr.frame] = np.where(a[:, 1] > 0, a[:, 0] * 11 + a[:, 1] - 1, -1)
    teams = header.teams
    stamps = set(frame_of)
    says, focus, ear = defaultdict(list), defaultdict(dict), defaultdict(dict)
    for c in read_rcl(rcl):
        if not isinstance(c, RclCommand) or c.unum == 0:
            continue
        side = _side_of(c.team, teams)
        if side is None:
            continue
        me, st = side * 11 + c.unum - 1, (c.cycle, c.stopped)
        stamps.add(st)
        if c.name == "say":
            if say_accepted(c.args, rules):
                says[st].append((me, c.args))
        elif c.name == "attentionto":
            f = _attention(c.args, me, teams)
            if f != "keep":
                focus[st][me] = f
        elif c.name == "ear":
            ear[st][me] = c.args
    if not frame_of:
        raise ValueError(f"{rcg}: no (show ...) frames")
    game = _Game(sorted(stamps), frame_of, np.array(xy), np.array(body), says, focus, {}, rules, att)
    state = {}
    for st in game.stamps:  # resolve the ear commands in time order
        for me, args in ear.get(st, {}).items():
            state[me] = game.ear.setdefault(st, {})[me] = _ear(args, me, teams, state.get(me, (True, True)))
    return game


# ----------------------------------------------------------------------------------------------
# the comparison
# ----------------------------------------------------------------------------------------------

def _ratio(a: int, b: int) -> float | None:
    return a / b if b else None


def _same(m: tuple[int, str, int], h: HeardMessage, dir_err: list) -> bool:
    """Is the delivered (unum, text, direction) the heard message? Records the direction error."""
    if m[0] != h.unum or m[1] != h.text:
        return False
    dir_err.append(m[2] - h.direction)
    return abs(m[2] - h.direction) <= DIR_TOL


def _observer(game: _Game, name: str, path: Path) -> dict:
    me = parse_observer(name) - 1  # object index (ball 0) -> player id 0..21
    real, real_self, other_frames = defaultdict(list), defaultdict(list), 0
    n_frames = len(game.xy)
    for h in read_heard(path):
        if h.frame >= n_frames:
            raise ValueError(f"{path}:{h.line}: frame {h.frame}, but the game log has {n_frames} frames "
                             "(a heard file of another game?)")
        if h.frame < 0:
            other_frames += h.kind in ("our", "self")
            continue
        if game.frame_of.get((h.cycle, h.stopped)) != h.frame:
            raise ValueError(f"{path}:{h.line}: frame {h.frame} is not cycle {h.cycle}, stopped {h.stopped} "
                             "in the game log (a heard file of another game?)")
        if h.kind == "our":
            real[h.frame].append(h)
        elif h.kind == "self":
            real_self[h.frame].append(h.text)
    n = defaultdict(int)
    dir_err = []
    for _st, _nxt, f_hear, says, mate_says, d, focus in _steps(game, me):
        if f_hear is None:
            continue
        if game.rcg_attention and f_hear in game.rcg_attention:
            logged = int(game.rcg_attention[f_hear][me])
            n["attention_logged"] += 1
            n["attention_agree"] += logged == (-1 if focus is None else focus)
        own = [t for p, t in says if p == me]
        n["self_model"] += len(own)
        n["self_real"] += len(real_self.get(f_hear, []))
        n["self_match"] += sum(t in real_self.get(f_hear, []) for t in own)
        heard = real.get(f_hear, [])
        n["steps"] += 1
        n["heard"] += len(heard)
        n["multi"] += len(heard) > 1
        n["presence_agree"] += bool(heard) == bool(mate_says)
        if not mate_says:
            kind = "none"
        elif d.n_draw:
            kind = "random"
        else:
            kind = "attention" if any(s[0] == focus for s in mate_says) else "single"
        n[f"steps_{kind}"] += 1
        n[f"heard_{kind}"] += len(heard)
        msgs = [(mate_says[i][0] % 11 + 1, mate_says[i][1], int(hear_direction(
            game.xy[f_hear, me], game.body[f_hear, me], game.xy[f_hear, mate_says[i][0]])[0]))
            for i in d.candidates()]
        same = [[_same(m, h, dir_err) for m in msgs] for h in heard]
        if kind in ("attention", "single"):
            hit = sum(map(any, same))
            n["determined_steps"] += 1
            n["determined_hit"] += hit > 0
            n["determined_real_hit"] += hit
        elif kind == "random":
            n["candidate_hit"] += sum(map(any, same))
    err = np.abs(np.array(dir_err, dtype=float))
    heard_n = n["heard"]
    return {
        "listener_steps": n["steps"],
        "heard_messages": heard_n,
        "determined_recall": _ratio(n["determined_real_hit"], heard_n - n["heard_random"]),
        "determined_precision": _ratio(n["determined_hit"], n["determined_steps"]),
        "candidate_recall": _ratio(n["candidate_hit"], n["heard_random"]),
        "presence_agreement": _ratio(n["presence_agree"], n["steps"]),
        "decode_rate": None,
        "shares": {k: _ratio(n[f"heard_{k}"], heard_n) for k in KINDS},
        "step_shares": {k: _ratio(n[f"steps_{k}"], n["steps"]) for k in KINDS},
        "direction_exact": _ratio(int((err == 0).sum()), len(err)),
        "direction_within_2deg": _ratio(int((err <= 2).sum()), len(err)),
        "self_recall": _ratio(n["self_match"], n["self_real"]),
        "self_precision": _ratio(n["self_match"], n["self_model"]),
        "attention_rcg_agreement": _ratio(n["attention_agree"], n["attention_logged"]),
        "steps_with_several_heard": n["multi"],
        "heard_without_frame": other_frames,
        "_counts": dict(n),
    }


def _steps(game: _Game, me: int):
    """The hearing rules for listener ``me`` (player id 0..21), step by step.

    Yields ``(step, next step, frame the next step is heard in (or None), the step's says, the
    teammate says the listener caches (in range, ear on), the Delivery, the attention focus)``;
    the team capacity is updated as the server does (the delivered count, random picks included).
    """
    mine = me // 11
    cap = (game.rules.hear_max, game.rules.hear_max)
    focus, ear = None, (True, True)
    for k, st in enumerate(game.stamps[:-1]):
        focus = game.focus.get(st, {}).get(me, focus)
        ear = game.ear.get(st, {}).get(me, ear)
        nxt = game.stamps[k + 1]
        cap = (update_capacity(cap[0], game.rules), update_capacity(cap[1], game.rules))
        says = game.says.get(st, [])
        f_say, f_hear = game.frame_of.get(st), game.frame_of.get(nxt)
        f_pos = f_say if f_say is not None else f_hear
        mate_says = []
        if says and f_pos is not None:
            ids = np.array([s[0] for s in says])
            ok = hear_candidates(game.xy[f_pos, ids], ids // 11, ids, game.xy[f_pos, me], mine, me,
                                 ear=(ear[mine], ear[1 - mine]), rules=game.rules)
            mate_says = [says[i] for i in np.flatnonzero(ok) if ids[i] // 11 == mine]
        slots, left = full_slots(cap[0], game.rules)
        d = deliver([s[0] for s in mate_says], focus, slots)
        delivered = len(d.sure) + d.n_draw
        if delivered:
            cap = (left + (slots - delivered) * game.rules.hear_decay, cap[1])
        yield st, nxt, f_hear, says, mate_says, d, focus


def model_heard(game_dir: str | Path, listener: str, *, seed: int = 0) -> list[HeardMessage]:
    """What ``listener`` (``"l_9"``) would have heard by the hearing rules, from the rcl's says and the rcg's states.

    The same rules as :func:`check_hear` (range in the say's state, ear switches, attention,
    capacity), with the server's random pick among several candidates drawn from
    ``np.random.default_rng(seed)``; the direction from the heard frame's state. Returns the
    teammate messages as :class:`HeardMessage` records (``kind`` "our", ``line`` 0), in time
    order, ready for :func:`~ss2d_env.realgames.heard_feed.heard_feed`'s ``messages``.
    """
    return _model_heard(_load_game(Path(game_dir)), parse_observer(listener) - 1, seed)


def model_heard_logs(rcg: str | Path, rcl: str | Path, *, seed: int = 0, parsed=None) -> dict[int, list[HeardMessage]]:
    """:func:`model_heard` of every player of the logs ``rcg`` and ``rcl``: ``{object index 1..22: messages}``.

    Each listener's random picks come from its own ``np.random.default_rng(seed)``, so a listener
    hears exactly what ``model_heard(game_dir, name, seed=seed)`` gives it (``compare-beliefs
    --hear model``). ``parsed``: ``(header, frames)`` of ``rcg`` already read (it is not read
    again). A malformed or truncated rcl raises ``ValueError`` (``RclError``) naming the file.
    """
    game = _load_logs(Path(rcg), Path(rcl), parsed)
    return {me + 1: _model_heard(game, me, seed) for me in range(22)}


def _model_heard(game: _Game, me: int, seed: int) -> list[HeardMessage]:
    rng = np.random.default_rng(seed)
    out: list[HeardMessage] = []
    for _st, nxt, f_hear, _says, mate_says, d, _focus in _steps(game, me):
        if f_hear is None or not mate_says:
            continue
        for i in draw(d, rng):
            who, text = mate_says[i]
            direction = int(hear_direction(game.xy[f_hear, me], game.body[f_hear, me], game.xy[f_hear, who])[0])
            out.append(HeardMessage(f_hear, nxt[0], nxt[1], "our", direction, who % 11 + 1, text, 0))
    return out


def _pool(rows: list[dict]) -> dict | None:
    """The metrics over several observers, from their summed counts."""
    if not rows:
        return None
    n = defaultdict(int)
    for r in rows:
        for k, v in r["_counts"].items():
            n[k] += v
    heard = n["heard"]
    return {"observers": len(rows), "listener_steps": n["steps"], "heard_messages": heard,
            "determined_recall": _ratio(n["determined_real_hit"], heard - n["heard_random"]),
            "determined_precision": _ratio(n["determined_hit"], n["determined_steps"]),
            "candidate_recall": _ratio(n["candidate_hit"], n["heard_random"]),
            "presence_agreement": _ratio(n["presence_agree"], n["steps"]),
            "decode_rate": None,
            "shares": {k: _ratio(n[f"heard_{k}"], heard) for k in KINDS}}


def check_hear(game_dir: str | Path, *, observers=None) -> dict:
    """Run the hear rules on a real game and compare with what its logged players heard.

    Args:
        game_dir: a folder in the layout of ``shared/data/helios_games/game0`` (``raw/game.rcg.gz``,
            ``raw/game.rcl.gz``, ``heard_<side>_<unum>.txt.gz``).
        observers: names such as ``["l_9", "r_1"]``; None takes every heard file.

    Returns:
        ``{"game", "rules", "observers": {name: metrics}, "field": pooled metrics of the field
        players, "goalie": pooled metrics of the goalies (?_1) or None}``; the metrics are described
        in the module docstring. Missing files raise ``FileNotFoundError``, bad ones ``ValueError``
        naming the file and line.
    """
    game_dir = Path(game_dir)
    files = observer_files(game_dir, observers, ("heard",))
    names = list(files)
    game = _load_game(game_dir)
    rows = {}
    for o in names:
        rows[o] = _observer(game, o, files[o]["heard"])
    field = [r for o, r in rows.items() if not o.endswith("_1")]
    goalie = [r for o, r in rows.items() if o.endswith("_1")]
    return {"game": str(game_dir), "rules": vars(game.rules).copy(),
            "observers": {o: {k: v for k, v in r.items() if k != "_counts"} for o, r in rows.items()},
            "field": _pool(field), "goalie": _pool(goalie)}


def _pct(v) -> str:
    return "   -  " if v is None else f"{100 * v:6.2f}"


def format_check_hear(r: dict) -> str:
    """A table of :func:`check_hear`'s result: one row per observer, then the pooled rows [%]."""
    head = (f"{'observer':10s} {'heard':>6s} {'det_rec':>7s} {'det_pre':>7s} {'cand_rec':>8s} {'presence':>8s} "
            f"{'attn%':>6s} {'single%':>7s} {'random%':>7s} {'dir<=2':>7s}")
    lines = [f"check-hear {r['game']} (audio_cut_dist {r['rules']['audio_cut_dist']:g} m, "
             f"hear_max/inc/decay {r['rules']['hear_max']}/{r['rules']['hear_inc']}/{r['rules']['hear_decay']})",
             head]

    def row(name, m, extra=" " * 8):
        s = m["shares"]
        return (f"{name:10s} {m['heard_messages']:6d} {_pct(m['determined_recall']):>7s} "
                f"{_pct(m['determined_precision']):>7s} {_pct(m['candidate_recall']):>8s} "
                f"{_pct(m['presence_agreement']):>8s} {_pct(s['attention']):>6s} {_pct(s['single']):>7s} "
                f"{_pct(s['random']):>7s}{extra}")
    for o, m in r["observers"].items():
        lines.append(row(o, m, f" {_pct(m['direction_within_2deg']):>7s}"))
    for name in ("field", "goalie"):
        if r[name]:
            lines.append(row(f"[{name}]", r[name]))
    lines.append("decode_rate: not measured here (the say decoder is another module's)")
    return "\n".join(lines)
