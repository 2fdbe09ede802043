"""Judge estimators against the real HELIOS (librcsc) world model on a real game.

``compare_beliefs(GAME_DIR, observers, estimators)``: for each observer, the see messages it
really received (``see_<side>_<unum>.csv.gz``) are fed, frame by frame, into our tracker (own pose
from the logged truth) and the estimators; each estimator's error against the truth is scored on
exactly the rows where the real agent held a belief about a known object (``belief_*.csv.gz``:
the ball, teammates and opponents with a known number), next to the real belief's own error
(``real_belief``), bucketed by the real belief's pos_count and the true distance. The real agents
also heard teammates' say messages (their pos_count is 1 after a heard position): the real belief
uses information the sensor alone does not give. With ``hear="recorded"`` (the default where the
observer has a ``heard_<side>_<unum>.txt.gz`` file) the teammate messages it really heard are
decoded (:mod:`ss2d_env.realgames.heard_feed`) and given to the estimators in the Observation's
heard fields, frame by frame; ``hear="off"`` gives none.

``summary.json`` also holds ``agreement`` (players) and ``agreement_ball``: ``{estimator:
{pos_count bucket: {"median": m, "within_1m": fraction, "n": rows}}}``, the distance [m] between
the estimator's position and the real belief's on the same rows (a missing estimate counts as
not within); ``observers``: per observer its players' pos_count table and agreement; ``field`` and
``goalie``: the tables pooled over field observers and over goalies (``?_1``) apart; ``hearing``:
per observer the mode used, a note where it fell back, and the decode counts.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from estimators.base import Observation, check_estimators, checked_estimate
from ss2d_env.core.constants import object_index
from ss2d_env.core.params import ServerParams
from ss2d_env.core.see_message import SeeBatch
from ss2d_env.core.sensor import CLOSE, SEEN, VIEW_CONE_DEG, Sightings
from ss2d_env.core.tracker import Tracker
from ss2d_env.io.atomic import atomic_write_text
from ss2d_env.io.paths import check_output_dir
from ss2d_env.io.rcg import PLAYER_FIELDS, read_rcg
from ss2d_env.realgames.check_hear import heard_paths, model_heard
from ss2d_env.realgames.game_dir import (
    check_frames,
    load_belief_csv,
    load_see_csv,
    observer_files,
    parse_observer,
    rcg_path,
    rcl_path,
)
from ss2d_env.study.accuracy import DIST_BUCKETS, POS_BUCKETS, bucket_table, format_summary, nonfinite_counts
from ss2d_env.study.evaluate import missing_rows, position_errors

from .heard_feed import HeardInput, heard_feed

__all__ = ["compare_beliefs", "sightings_from_rows", "agreement_table", "HEAR_MODES"]

HEAR_MODES = ("recorded", "model", "off")

_F = {n: i for i, n in enumerate(PLAYER_FIELDS)}
_WIDTH = {w: i for i, w in enumerate(VIEW_CONE_DEG)}  # logged view width [deg] -> 0/1/2


def sightings_from_rows(rows: list[dict], observer: int) -> Sightings:
    """One recorded see message (ball and player rows) as a (1, 23) Sightings for the tracker.

    Numbered players go to their own column; numberless ones to a free column of their team,
    anonymous ``(P)`` to any free player column (the tracker only reads the team from it).
    """
    shape = (1, 23)
    s = Sightings(np.zeros(shape, np.int8), np.full(shape, np.nan), np.full(shape, np.nan), np.full(shape, np.nan),
                  np.full(shape, np.nan), np.zeros(shape, bool), np.zeros(shape, bool), np.full(shape, np.nan),
                  np.full(shape, np.nan), np.ones(shape, bool))
    used = {observer}
    pending = []
    for r in rows:
        obj = r["obj"]
        if obj in ("ball", "ball_close"):
            j = 0
        elif r["target_unum"] > 0 and r["target_side"]:
            j = object_index(r["target_side"], int(r["target_unum"]))
        else:
            pending.append(r)
            continue
        used.add(j)
        _fill(s, j, r)
    for r in pending:
        side = r["target_side"]
        cols = range(1, 12) if side == "l" else range(12, 23) if side == "r" else range(1, 23)
        free = [c for c in cols if c not in used]
        if not free:
            continue
        j = free[0]
        used.add(j)
        _fill(s, j, r)
        s.team[0, j] = bool(side)
    return s


def _fill(s: Sightings, j: int, r: dict) -> None:
    close = r["obj"].endswith("_close")
    s.kind[0, j] = CLOSE if close else SEEN
    s.dist[0, j], s.dir[0, j] = r["dist"], r["dir"]
    ident = (j == 0 and not close) or r["target_unum"] > 0
    s.ident[0, j] = ident and not close
    if r["dist_chg"] is not None:
        s.chg[0, j] = True
        s.dist_chg[0, j], s.dir_chg[0, j] = r["dist_chg"], r["dir_chg"]
    if r["body_dir"] is not None:
        s.body_dir[0, j], s.head_dir[0, j] = r["body_dir"], r["head_dir"]


def agreement_table(pos_count: np.ndarray, dist: dict) -> dict:
    """``{estimator: {bucket: {"median", "within_1m", "n"}}}`` of distances [m] to the real belief.

    ``pos_count`` (n,) are the real belief's counts, ``dist`` ``{estimator: (n,)}`` the
    distances (NaN or inf = missing estimate: never within 1 m; a median that is not finite is
    None). Empty buckets give ``{"median": None, "within_1m": None, "n": 0}``.
    """
    out = {}
    for est, d in dist.items():
        d = np.where(np.isfinite(d), d, np.inf)
        per = {}
        for name, lo, hi in POS_BUCKETS:
            x = d[(pos_count >= lo) & (pos_count <= hi)]
            med = float(np.median(x)) if len(x) else None
            per[name] = {"median": med if med is not None and np.isfinite(med) else None,
                         "within_1m": float((x <= 1.0).mean()) if len(x) else None, "n": int(len(x))}
        out[est] = per
    return out


def _hear_plan(game_dir: Path, names, hear: str | None) -> dict:
    """``{observer: {"mode", "note", "path"}}``: recorded where asked (or by default) and a file exists."""
    if hear is not None and hear not in HEAR_MODES:
        raise ValueError(f"hear must be one of {', '.join(HEAR_MODES)}, got {hear!r}")
    files = heard_paths(game_dir)
    plan = {}
    for n in names:
        if hear == "off":
            plan[n] = {"mode": "off", "note": None, "path": None}
        elif hear == "model":
            plan[n] = {"mode": "model", "note": "heard by the hearing rules from the rcl's says", "path": None}
        elif n in files:
            plan[n] = {"mode": "recorded", "note": None, "path": files[n]}
        elif hear is None and _has_rcl(game_dir):
            plan[n] = {"mode": "model", "note": f"no heard_{n}.txt.gz in {game_dir}: heard by the hearing rules "
                       "from the rcl's says", "path": None}
        else:
            plan[n] = {"mode": "off", "note": f"no heard_{n}.txt.gz in {game_dir}: not hearing", "path": None}
    return plan


def _has_rcl(game_dir: Path) -> bool:
    try:
        rcl_path(game_dir)
    except FileNotFoundError:
        return False
    return True


def compare_beliefs(game_dir, observers: list[str], estimators: list[str], out, *, checkpoint_dir=None,
                    progress: bool = True, score_frames: tuple[int, int] | None = None,
                    hear: str | None = None, hear_tracker: bool = True) -> dict:
    """Score estimators and the real belief on the real belief's rows; write summary.json etc.

    ``score_frames`` = (first, stop): score only those frames (e.g. the second half, for models
    trained on the first); the trackers and estimators still run from the first frame.
    ``observers`` (``["l_9", ...]``) must each have a see and a belief file (else
    ``FileNotFoundError`` listing those that do); ``out`` must not be ``game_dir`` (checked before
    anything is read or written). Statistics follow :mod:`ss2d_env.study.accuracy`'s rule for empty
    cells and non-finite errors; ``summary.json`` is strict JSON. ``hear``: ``"recorded"`` or
    ``"model"`` (what the hearing rules deliver from the rcl's says: ``check_hear.model_heard``)
    or ``"off"``; None (default) = recorded where the observer has a heard file, else off with a note.
    ``hear_tracker``: the tracker hears too (librcsc: a heard position becomes the slot's position
    with pos_count 1, the centre of the next association gate, ``Tracker.hear``); False keeps the
    tracker sight-only (the estimators still get the heard fields), to measure what it brings.
    """
    game_dir, out = Path(game_dir), Path(out)
    check_output_dir(out, [game_dir])
    ests = check_estimators(estimators, checkpoint_dir)  # every checkpoint loaded before the first frame
    if score_frames is not None and (len(score_frames) != 2 or not 0 <= score_frames[0] < score_frames[1]):
        raise ValueError(f"score_frames must be (first, stop) with 0 <= first < stop, got {score_frames!r}")
    files = observer_files(game_dir, observers, ("see", "belief"))
    plan = _hear_plan(game_dir, files, hear)
    feeds = {n: heard_feed(h["path"], n) for n, h in plan.items() if h["mode"] == "recorded"}
    feeds.update({n: heard_feed(None, n, messages=model_heard(game_dir, n, seed=0))
                  for n, h in plan.items() if h["mode"] == "model"})
    t0 = time.perf_counter()
    log = rcg_path(game_dir)
    _, frames = read_rcg(log)
    frames = list(frames)
    sees = {n: load_see_csv(f["see"]) for n, f in files.items()}  # every file checked before the long run
    beliefs = {n: load_belief_csv(f["belief"]) for n, f in files.items()}
    for n, f in files.items():
        check_frames(f["see"], sees[n], len(frames), log)
        check_frames(f["belief"], beliefs[n], len(frames), log)
    params = ServerParams()
    cols = {n: [] for n in ("target", "pos_count", "distance", "observer")}
    errors: dict[str, list] = {n: [] for n in ["real_belief", *estimators]}
    agree: dict[str, list] = {n: [] for n in estimators}
    seconds = dict.fromkeys(estimators, 0.0)
    steps = 0
    missing = dict.fromkeys(estimators, 0)
    for name in files:
        me = parse_observer(name)
        tracker = Tracker(params, np.array([me]))
        for e in ests.values():
            e.reset(params=params)
        heard = HeardInput() if name in feeds else None
        for f, fr in enumerate(tqdm(frames, desc=f"observer {name}", unit="frame", disable=not progress)):
            pos = np.zeros((23, 2))
            vel = np.zeros((23, 2))
            body = np.zeros(23)
            pos[0], vel[0] = fr.ball[:2], fr.ball[2:]
            pos[1:] = fr.players[:, [_F["x"], _F["y"]]]
            vel[1:] = fr.players[:, [_F["vx"], _F["vy"]]]
            body[1:] = np.deg2rad(fr.players[:, _F["body"]])
            face = body[me] + np.deg2rad(fr.players[me - 1, _F["neck"]])
            tracker.tick()
            if fr.play_mode == "before_kick_off" or fr.play_mode.startswith("goal_"):
                tracker.forget_players()  # librcsc clears its players before a kick-off and after a goal
            tracker.set_self(pos, vel, body)
            saw = f in sees[name]
            if saw:
                batch = SeeBatch(None, sightings_from_rows(sees[name][f], me), None, np.array([me]))
                tracker.update(batch, pos[[me]], vel[[me]], np.array([face]))
            width = _WIDTH.get(float(fr.players[me - 1, _F["view_width"]]), 1)
            h = None
            if heard is not None:
                objs = feeds[name].frames.get(f, [])
                h = (*heard.step(objs), any(o.index == 0 and o.item == "Pass" for o in objs))
                if hear_tracker:
                    tracker.hear(me, h[0], h[1])  # heard teammates centre the next association gates
            obs = Observation.from_arrays(f, me, tracker.pos[0], tracker.vel[0], tracker.body[0], tracker.counts[:, 0],
                                          tracker.seen[0], tracker.ident[0], saw=saw, view_width=width, face=face,
                                          dist_error=tracker.dist_error[0], heard=h)
            preds = {}
            for n, e in ests.items():
                t1 = time.perf_counter()
                e.update(obs)
                preds[n] = checked_estimate(e, n).pos
                seconds[n] += time.perf_counter() - t1
            steps += 1
            rows = [b for b in beliefs[name].get(f, []) if b[0] != me]
            if fr.play_mode != "play_on" or not rows:
                continue
            if score_frames is not None and not score_frames[0] <= f < score_frames[1]:
                continue
            j = np.array([b[0] for b in rows])
            real = np.array([[b[1], b[2]] for b in rows])
            cols["target"].append(j)
            cols["pos_count"].append(np.array([b[3] for b in rows]))
            cols["distance"].append(np.hypot(*(pos[j] - pos[me]).T))
            cols["observer"].append(np.full(len(j), me))
            errors["real_belief"].append(np.hypot(*(real - pos[j]).T))
            for n in estimators:
                errors[n].append(position_errors(preds[n][j], pos[j]))
                missing[n] += missing_rows(preds[n][j])
                agree[n].append(np.hypot(*(preds[n][j] - real).T))
    if not cols["target"]:
        span = f" in frames {score_frames[0]}..{score_frames[1] - 1}" if score_frames else ""
        raise ValueError(f"{game_dir}: no scored rows (no play_on frame{span} where the belief of "
                         f"{', '.join(files)} holds a known object)")
    a = {k: np.concatenate(v) for k, v in cols.items()}
    e = {k: np.concatenate(v) for k, v in errors.items()}
    g = {k: np.concatenate(v) for k, v in agree.items()}

    def part(sel):
        errs = {n: v[sel] for n, v in e.items()}
        return {"pos_count": bucket_table(a["pos_count"][sel], errs, POS_BUCKETS),
                "distance": bucket_table(a["distance"][sel], errs, DIST_BUCKETS)}

    summary = {"players": part(a["target"] > 0), "ball": part(a["target"] == 0),
               "speed_ms": {"real_belief": 0.0, **{n: seconds[n] / max(steps, 1) * 1e3 for n in estimators}}}
    pl = a["target"] > 0
    summary["agreement"] = agreement_table(a["pos_count"][pl], {n: v[pl] for n, v in g.items()})
    summary["agreement_ball"] = agreement_table(a["pos_count"][~pl], {n: v[~pl] for n, v in g.items()})
    summary["observers"] = {}
    for name in files:
        sel = pl & (a["observer"] == parse_observer(name))
        summary["observers"][name] = {
            "players": bucket_table(a["pos_count"][sel], {n: v[sel] for n, v in e.items()}, POS_BUCKETS),
            "agreement": agreement_table(a["pos_count"][sel], {n: v[sel] for n, v in g.items()})}
    goalie = np.isin(a["observer"], [parse_observer(n) for n in files if n.endswith("_1")])
    for role, sel in (("field", pl & ~goalie), ("goalie", pl & goalie)):
        summary[role] = {"players": bucket_table(a["pos_count"][sel], {n: v[sel] for n, v in e.items()}, POS_BUCKETS),
                         "agreement": agreement_table(a["pos_count"][sel], {n: v[sel] for n, v in g.items()}),
                         "rows": int(sel.sum())}
    summary["hearing"] = {n: {"mode": h["mode"], "note": h["note"],
                              "counts": feeds[n].counts if n in feeds else None} for n, h in plan.items()}
    summary["missing_estimates"] = missing
    summary["nonfinite_errors"] = nonfinite_counts(e)
    summary["config"] = {"game_dir": str(game_dir), "observers": list(files), "estimators": estimators,
                         "checkpoint_dir": str(checkpoint_dir) if checkpoint_dir else None,
                         "rows": int(len(a["target"])),
                         "score_frames": list(score_frames) if score_frames else None,
                         "wall_s": round(time.perf_counter() - t0, 1)}
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=1, allow_nan=False))
    atomic_write_text(out / "summary.md", format_summary(summary) + format_agreement(summary))
    return summary


def format_agreement(summary: dict) -> str:
    """Markdown: hearing per observer, then median distance to the real belief [m] / share within 1 m."""
    out = ["\n### hearing\n"]
    for n, h in summary["hearing"].items():
        c = h["counts"]
        got = (f"{c['messages']} teammate messages, decode rate {c['decode_rate']:.1%}, {c['objects']} objects"
               if c and c["messages"] else "no messages")
        out.append(f"- {n}: {h['mode']}" + (f" ({got})" if h["mode"] == "recorded" else f" ({h['note']})"
                                             if h["note"] else ""))
    for key, title in (("agreement", "players"), ("agreement_ball", "ball")):
        table = summary[key]
        ests = list(table)
        out.append(f"\n### {title}: agreement with the real belief (median [m] / within 1 m)\n")
        out.append("| pos_count | n | " + " | ".join(ests) + " |")
        out.append("|" + "---|" * (len(ests) + 2))
        for b, _, _ in POS_BUCKETS:
            n = table[ests[0]][b]["n"] if ests else 0
            cells = []
            for x in ests:
                c = table[x][b]
                med = "-" if c["median"] is None else f"{c['median']:.2f}"
                cells.append("-" if c["n"] == 0 else f"{med} / {c['within_1m']:.0%}")
            out.append(f"| {b} | {n} | " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"
