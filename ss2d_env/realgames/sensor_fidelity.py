"""Check the sensor against recorded rcssserver see messages (``ss2d fidelity``).

Input records follow ``../shared/data/rcssserver/FORMAT.md`` (``raw`` and ``objects`` optional
for :func:`predict`). :func:`predict_records` produces the project's own message for each
record's true state; :func:`score_records` compares it with the recorded one token by token.
"""

from __future__ import annotations

import gzip
import io
import json
import math
import os
import re
import zlib
from collections import Counter
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field

import numpy as np

from ss2d_env.core.constants import object_index
from ss2d_env.core.params import ServerParams
from ss2d_env.core.see_message import message_objects, see_full, token_text
from ss2d_env.core.sensor import VIEW_WIDTHS, deg2rad, omission_probability
from ss2d_env.io.atomic import atomic_write_text
from ss2d_env.io.paths import check_output_file

__all__ = ["read_records", "Record", "predict_records", "predict_file", "score_records", "FidelityReport",
           "parse_raw_see"]

_MODES = ("main", "focus", "gauss")
TOKEN_CLASSES = ("dist", "dir", "chg", "bodyhead")


def _open_text(path: str | os.PathLike[str]) -> io.TextIOBase:
    path = os.fspath(path)
    if path.endswith(".gz"):
        return io.TextIOWrapper(gzip.open(path, "rb"), encoding="utf-8")
    return open(path, encoding="utf-8")


class Record(dict):
    """One record of a recordings file (a plain dict) that knows where it was read: ``file:line``."""

    __slots__ = ("where",)

    def __init__(self, data: dict, where: str) -> None:
        super().__init__(data)
        self.where = where


def _reject_constant(name: str):
    raise ValueError(f"non-finite number {name} (NaN and Infinity are not allowed)")


def _finite_float(text: str) -> float:
    v = float(text)
    if not math.isfinite(v):
        raise ValueError(f"number {text} is out of range")
    return v


def read_records(path: str | os.PathLike[str], *, stats: dict | None = None) -> Iterator[Record]:
    """Yield the records of a ``.jsonl`` / ``.jsonl.gz`` file (one JSON object per line), checked.

    Blank lines are skipped and counted in ``stats["blank_lines"]`` (records in
    ``stats["records"]``). A missing file raises ``FileNotFoundError``; a bad gzip, invalid JSON,
    a line that is not an object, a missing field, a wrong type or a non-finite number raises
    ``ValueError`` naming the file and line. Each record is a :class:`Record` (a dict).
    """
    stats = stats if stats is not None else {}
    stats.setdefault("blank_lines", 0)
    stats.setdefault("records", 0)
    lineno = 0
    try:
        with _open_text(path) as fh:
            for lineno, line in enumerate(fh, 1):
                if not line.strip():
                    stats["blank_lines"] += 1
                    continue
                where = f"{path}:{lineno}"
                try:
                    rec = json.loads(line, parse_constant=_reject_constant, parse_float=_finite_float)
                except json.JSONDecodeError as exc:
                    raise ValueError(f"{where}: not valid JSON ({exc.msg})") from None
                except ValueError as exc:
                    raise ValueError(f"{where}: {exc}") from None
                _check_record(rec, where)
                stats["records"] += 1
                yield Record(rec, where)
    except (EOFError, OSError, UnicodeDecodeError, zlib.error) as exc:
        if isinstance(exc, FileNotFoundError):
            raise
        raise ValueError(f"{path}: corrupt or truncated file after line {lineno} ({exc})") from None


_OBJECT_KINDS = ("flag", "goal", "ball", "player", "line", "close_flag", "close_goal", "close_ball", "close_player")
_TOKEN_KEYS = ("dist", "dir", "dist_chg", "dir_chg", "body_dir", "head_dir")


def _mapping(value, where: str, what: str) -> dict:
    if not isinstance(value, dict):
        raise ValueError(f"{where}: {what} must be a JSON object, got {type(value).__name__}")
    return value


def _numbers(d: dict, keys: tuple[str, ...], where: str, what: str, *, optional: bool = False) -> None:
    for k in keys:
        if k not in d:
            if optional:
                continue
            raise ValueError(f"{where}: {what} lacks the field {k!r}")
        v = d[k]
        ok = isinstance(v, (int, float)) and not isinstance(v, bool)
        try:
            ok = ok and math.isfinite(v)
        except OverflowError:
            ok = False
        if not ok:
            raise ValueError(f"{where}: {what}.{k} must be a finite number, got {v!r}")


def _player(d, where: str, what: str) -> tuple[str, int]:
    d = _mapping(d, where, what)
    side, unum = d.get("side"), d.get("unum")
    if side not in ("l", "r") or isinstance(unum, bool) or not isinstance(unum, int) or not 1 <= unum <= 11:
        raise ValueError(f"{where}: {what} needs side 'l'/'r' and unum 1..11, got {side!r}, {unum!r}")
    return side, unum


def _check_record(rec, where: str) -> None:
    rec = _mapping(rec, where, "a record")
    for key in ("id", "run", "observer", "view", "observer_state", "truth"):
        if key not in rec:
            raise ValueError(f"{where}: record lacks the field {key!r}")
    if isinstance(rec["id"], bool) or not isinstance(rec["id"], (int, str)):
        raise ValueError(f"{where}: id must be an integer or a string, got {rec['id']!r}")
    if rec["run"] not in _MODES:
        raise ValueError(f"{where}: run must be one of {_MODES}, got {rec['run']!r}")
    _player(rec["observer"], where, "observer")
    if _mapping(rec["view"], where, "view").get("width") not in VIEW_WIDTHS:
        raise ValueError(f"{where}: view.width must be one of {VIEW_WIDTHS}")
    st = _mapping(rec["observer_state"], where, "observer_state")
    _numbers(st, ("x", "y", "vx", "vy", "body_deg", "neck_rad"), where, "observer_state")
    _numbers(st, ("focus_dist", "focus_dir_rad"), where, "observer_state", optional=True)
    truth = _mapping(rec["truth"], where, "truth")
    _numbers(_mapping(truth.get("ball"), where, "truth.ball"), ("x", "y", "vx", "vy"), where, "truth.ball")
    players = truth.get("players")
    if not isinstance(players, list) or len(players) != 22:
        raise ValueError(f"{where}: truth must hold the ball and 22 players")
    ids = set()
    for i, p in enumerate(players):
        ids.add(_player(p, where, f"truth.players[{i}]"))
        _numbers(p, ("x", "y", "vx", "vy", "body_deg", "neck_rad"), where, f"truth.players[{i}]")
    if len(ids) != 22:
        raise ValueError(f"{where}: truth.players must hold each side's players 1..11 once")
    objs = rec.get("objects")
    if objs is not None:
        if not isinstance(objs, list):
            raise ValueError(f"{where}: objects must be a list, got {type(objs).__name__}")
        for i, o in enumerate(objs):
            o = _mapping(o, where, f"objects[{i}]")
            if not isinstance(o.get("name"), str) or o.get("kind") not in _OBJECT_KINDS:
                raise ValueError(f"{where}: objects[{i}] needs a name and a kind among {', '.join(_OBJECT_KINDS)}")
            _numbers(o, ("dist", "dir"), where, f"objects[{i}]")
            _numbers(o, _TOKEN_KEYS[2:], where, f"objects[{i}]", optional=True)
    if not isinstance(rec.get("raw", ""), str):
        raise ValueError(f"{where}: raw must be a string")


def _arrays(records: list[dict]):
    r = len(records)
    pos = np.zeros((r, 23, 2))
    vel = np.zeros((r, 23, 2))
    body = np.zeros((r, 23))
    neck = np.zeros((r, 23))
    obs = np.zeros(r, dtype=np.int64)
    width = np.zeros(r, dtype=np.int64)
    fdist = np.zeros(r)
    fdir = np.zeros(r)
    for i, rec in enumerate(records):
        b = rec["truth"]["ball"]
        pos[i, 0] = b["x"], b["y"]
        vel[i, 0] = b["vx"], b["vy"]
        for p in rec["truth"]["players"]:
            j = object_index(p["side"], int(p["unum"]))
            pos[i, j] = p["x"], p["y"]
            vel[i, j] = p["vx"], p["vy"]
            body[i, j] = deg2rad(p["body_deg"])
            neck[i, j] = p["neck_rad"]
        o = rec["observer"]
        obs[i] = object_index(o["side"], int(o["unum"]))
        st = rec["observer_state"]
        # the observer's own state as recorded (identical to its truth row)
        pos[i, obs[i]] = st["x"], st["y"]
        vel[i, obs[i]] = st["vx"], st["vy"]
        body[i, obs[i]] = deg2rad(st["body_deg"])
        neck[i, obs[i]] = st["neck_rad"]
        width[i] = VIEW_WIDTHS.index(rec["view"]["width"])
        if rec["run"] == "focus":
            fdist[i] = st.get("focus_dist", 0.0)
            fdir[i] = st.get("focus_dir_rad", 0.0)
    return pos, vel, body, neck, obs, width, fdist, fdir


def _team_names(records: list[dict]) -> tuple[str, str]:
    names = {"l": "TeamA", "r": "TeamB"}
    for rec in records:
        o = rec["observer"]
        names[o["side"]] = o.get("team", names[o["side"]])
    return names["l"], names["r"]


def predict_records(records: list[dict], *, params: ServerParams | None = None, seed: int = 0,
                    tokens: bool = False) -> list[list[dict]]:
    """The project's see message (``objects[]``) for each record's true state and mode."""
    params = params or ServerParams()
    rng = np.random.default_rng(seed)
    out: list[list[dict] | None] = [None] * len(records)
    teams = _team_names(records)
    for mode in _MODES:
        sel = [i for i, rec in enumerate(records) if rec["run"] == mode]
        if not sel:
            continue
        sub = [records[i] for i in sel]
        pos, vel, body, neck, obs, width, fdist, fdir = _arrays(sub)
        batch = see_full(params, rng, observer_index=obs, pos=pos, vel=vel, body=body, neck=neck,
                         view_width=width, focus_dist=fdist, focus_dir=fdir,
                         gaussian=(mode == "gauss"))
        for k, i in enumerate(sel):
            out[i] = message_objects(batch, k, team_names=teams, tokens=tokens)
    return out  # type: ignore[return-value]


def predict_file(src: str | os.PathLike[str], dst: str | os.PathLike[str], *, seed: int = 0,
                 chunk: int = 2000, params: ServerParams | None = None) -> int:
    """Write ``{"id", "objects"}`` per record of ``src`` to ``dst`` (atomically); return the count.

    ``dst`` must not be ``src`` (nor a folder, nor unwritable): refused before anything is read.
    """
    check_output_file(dst, [src])
    lines: list[str] = []
    buf: list[dict] = []
    n = 0

    def flush():
        for rec, objs in zip(buf, predict_records(buf, params=params, seed=seed + n)):
            lines.append(json.dumps({"id": rec["id"], "objects": objs}))
        buf.clear()

    for rec in read_records(src):
        buf.append(rec)
        if len(buf) >= chunk:
            flush()
            n += 1
    flush()
    atomic_write_text(dst, "\n".join(lines) + ("\n" if lines else ""))
    return len(lines)


_RAW_OBJ = re.compile(r"\(\(([^()]*)\)([^()]*)\)")


def parse_raw_see(raw: str) -> list[tuple[str, list[str]]]:
    """Split a raw see message into ``(name, [tokens...])`` in message order."""
    return [(m.group(1), m.group(2).split()) for m in _RAW_OBJ.finditer(raw)]


def _token_strings(obj: dict) -> dict[str, str]:
    return {k: token_text(obj, k) for k in _TOKEN_KEYS if k in obj}


def _is_number(tok: str) -> bool:
    try:
        return math.isfinite(float(tok))
    except ValueError:
        return False


def _recorded_tokens(rec: dict) -> list[tuple[dict, dict[str, str]]]:
    """Each recorded object with its token texts: from ``raw`` where it agrees with ``objects``."""
    objs = rec.get("objects")
    if objs is None:
        where = getattr(rec, "where", f"record id {rec.get('id')!r}")
        raise ValueError(f"{where}: no 'objects' to score against")
    raw = rec.get("raw")
    if raw:
        parsed = parse_raw_see(raw)
        if len(parsed) == len(objs):
            out = []
            for o, (_, toks) in zip(objs, parsed):
                present = [k for k in _TOKEN_KEYS if k in o]
                if len(toks) < len(present) or not all(_is_number(t) for t in toks[:len(present)]):
                    break  # raw disagrees with objects: score the parsed objects instead
                out.append((o, dict(zip(present, toks))))
            else:
                return out
    return [(o, _token_strings(o)) for o in objs]


@dataclass
class _Tally:
    match: Counter = field(default_factory=Counter)
    total: Counter = field(default_factory=Counter)
    lists_ok: int = 0
    lists: int = 0


@dataclass
class FidelityReport:
    """Comparison of predicted and recorded see messages (fractions in [0, 1])."""

    exact: _Tally = field(default_factory=_Tally)
    other: _Tally = field(default_factory=_Tally)
    violations: int = 0  # identities shown/omitted where the rules forbid
    band_players: int = 0  # recorded players with 20 < D < 40
    band_omitted: int = 0
    band_expected: float = 0.0
    gauss_z: list = field(default_factory=list)
    gauss_dir: Counter = field(default_factory=Counter)
    mismatches: list = field(default_factory=list)

    def as_dict(self) -> dict:
        """JSON-ready summary."""
        out: dict = {}
        for name, t in (("truth_exact", self.exact), ("other", self.other)):
            out[name] = {
                "messages": t.lists,
                "object_lists": _frac(t.lists_ok, t.lists),
                **{c: _frac(t.match[c], t.total[c]) for c in TOKEN_CLASSES},
                "counts": {c: [t.match[c], t.total[c]] for c in TOKEN_CLASSES},
            }
        out["identity_violations"] = self.violations
        out["unum_band_20_40"] = {"players": self.band_players, "omitted": self.band_omitted,
                                  "expected": round(self.band_expected, 1)}
        if self.gauss_z:
            z = np.asarray(self.gauss_z)
            out["gauss"] = {"n": len(z), "z_sd": float(z.std()), "z_mean": float(z.mean()),
                            "within_1sd": float((np.abs(z) < 1).mean()),
                            "dir_exact": _frac(self.gauss_dir["ok"], self.gauss_dir["n"])}
        out["first_mismatches"] = self.mismatches[:20]
        return out


def _frac(a: int, b: int) -> float | None:
    return None if b == 0 else a / b


def _true_distances(rec: dict) -> dict[int, float]:
    st = rec["observer_state"]
    out = {0: math.hypot(rec["truth"]["ball"]["x"] - st["x"], rec["truth"]["ball"]["y"] - st["y"])}
    for p in rec["truth"]["players"]:
        out[object_index(p["side"], int(p["unum"]))] = math.hypot(p["x"] - st["x"], p["y"] - st["y"])
    return out


def score_records(records: Iterable[dict], *, params: ServerParams | None = None, seed: int = 0,
                  chunk: int = 2000, report: FidelityReport | None = None) -> FidelityReport:
    """Predict every record and compare with its recorded message."""
    params = params or ServerParams()
    rep = report or FidelityReport()
    buf: list[dict] = []
    n = 0
    for rec in records:
        buf.append(rec)
        if len(buf) >= chunk:
            _score_chunk(buf, params, seed + n, rep)
            buf = []
            n += 1
    if buf:
        _score_chunk(buf, params, seed + n, rep)
    return rep


def _score_chunk(records: list[dict], params: ServerParams, seed: int, rep: FidelityReport) -> None:
    preds = predict_records(records, params=params, seed=seed, tokens=True)
    for rec, pred in zip(records, preds):
        tally = rep.exact if rec.get("truth_exact") else rep.other
        recorded = _recorded_tokens(rec)
        tally.lists += 1
        gauss = rec["run"] == "gauss"
        # the team may be dropped at random beyond team_far_length (gaussian noise can push D
        # there): compare teams where both messages show one, judge the omission by the rule
        same = len(pred) == len(recorded) and all(
            p["kind"] == r["kind"] and (p.get("team") == r.get("team") or "team" not in p or "team" not in r)
            for p, (r, _) in zip(pred, recorded))
        if not same:
            _note(rep, rec, "object_list", [o["name"] for o, _ in recorded], [o["name"] for o in pred])
            continue
        tally.lists_ok += 1
        true_d = _true_distances(rec) if gauss else None
        pj = _player_slots(pred)
        for p, (r, rtok) in zip(pred, recorded):
            ptok = _token_strings(p)
            if r["kind"] == "player":
                _check_identity(rep, rec, p, r)
            if gauss:
                rep.gauss_dir["n"] += 1
                rep.gauss_dir["ok"] += ptok["dir"] == rtok["dir"]
                if r["kind"] in ("player", "ball") and true_d is not None:
                    j = pj.get(id(p))
                    if j is not None:
                        d = true_d[j]
                        sigma = d * params.dist_noise_rate * 2.0  # default focus: f = d
                        if sigma > 0:
                            rep.gauss_z.append((float(rtok["dist"]) - d) / sigma)
                continue
            classes = (("dist", ("dist",)), ("dir", ("dir",)), ("chg", ("dist_chg", "dir_chg")),
                       ("bodyhead", ("body_dir", "head_dir")))
            for cls, keys in classes:
                for key in keys:
                    if key in rtok and key in ptok:
                        tally.total[cls] += 1
                        if rtok[key] == ptok[key]:
                            tally.match[cls] += 1
                        else:
                            _note(rep, rec, f"{r['name']}.{key}", rtok[key], ptok[key])


def _player_slots(pred: list[dict]) -> dict[int, int]:
    """Map predicted entries (by id) of ball/players to object indices, in message order."""
    return {id(o): o["_slot"] for o in pred if "_slot" in o}


def _check_identity(rep: FidelityReport, rec: dict, p: dict, r: dict) -> None:
    d = float(r["dist"])
    if "team" not in r and d <= 125.096:
        rep.violations += 1
        _note(rep, rec, f"{r['name']}.team", "omitted", f"D={d}")
    shown = "unum" in r
    if shown and d >= 40.0 or (not shown and d <= 20.0):
        rep.violations += 1
        _note(rep, rec, f"{r['name']}.identity", "shown" if shown else "omitted", f"D={d}")
    if 20.0 < d < 40.0:
        rep.band_players += 1
        rep.band_omitted += not shown
        rep.band_expected += float(omission_probability(d, 20.0, 40.0))


def _note(rep: FidelityReport, rec: dict, what: str, recorded, predicted) -> None:
    if len(rep.mismatches) < 200:
        rep.mismatches.append({"id": rec.get("id"), "exact": bool(rec.get("truth_exact")),
                               "what": what, "recorded": recorded, "predicted": predicted})


def format_report(rep: FidelityReport) -> str:
    """Human-readable table of :class:`FidelityReport`."""
    d = rep.as_dict()
    lines = [f"{'':14s}{'messages':>10s}{'lists':>10s}{'dist':>10s}{'dir':>10s}{'chg':>10s}{'body/head':>11s}"]
    for name in ("truth_exact", "other"):
        row = d[name]
        cells = [_pct(row[c]) for c in ("object_lists", "dist", "dir", "chg", "bodyhead")]
        lines.append(f"{name:14s}{row['messages']:>10d}" + "".join(f"{c:>10s}" for c in cells))
    band = d["unum_band_20_40"]
    lines.append(f"unum omitted in 20-40 m: {band['omitted']} of {band['players']} "
                 f"(expected {band['expected']}); identity rule violations: {d['identity_violations']}")
    if "gauss" in d:
        g = d["gauss"]
        lines.append(f"gaussian_see: n={g['n']} z sd={g['z_sd']:.3f} mean={g['z_mean']:+.3f} "
                     f"|z|<1 {g['within_1sd']:.3f}; directions exact {_pct(g['dir_exact'])}")
    if d["first_mismatches"]:
        lines.append("first mismatches (recorded vs predicted):")
        for m in d["first_mismatches"][:10]:
            lines.append(f"  id {m['id']} ({'exact' if m['exact'] else 'log'}) {m['what']}: "
                         f"{m['recorded']} vs {m['predicted']}")
    return "\n".join(lines)


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.4f}%"
