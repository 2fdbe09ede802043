"""Judge estimators against the real HELIOS (librcsc) world model on a real game.

``compare_beliefs(GAME_DIR, observers, estimators)``: for each observer, the see messages it
really received (``see_<side>_<unum>.csv.gz``) are fed, frame by frame, into our tracker (own pose
from the logged truth) and the estimators; each estimator's error against the truth is scored on
exactly the rows where the real agent held a belief about a known object (``belief_*.csv.gz``:
the ball, teammates and opponents with a known number), next to the real belief's own error
(``real_helios``), bucketed by the real belief's pos_count and the true distance. The real agents
also heard teammates' say messages (their pos_count is 1 after a heard position): the real belief
uses information the sensor alone does not give; both are reported as they are.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from estimators.base import Observation, estimator_with_checkpoints
from ss2d_env.core.constants import object_index
from ss2d_env.core.params import ServerParams
from ss2d_env.core.see_message import SeeBatch
from ss2d_env.core.sensor import CLOSE, SEEN, VIEW_CONE_DEG, Sightings
from ss2d_env.core.tracker import Tracker
from ss2d_env.io.atomic import atomic_write_text
from ss2d_env.io.paths import check_output_dir
from ss2d_env.io.rcg import PLAYER_FIELDS, read_rcg
from ss2d_env.realgames.game_dir import (
    check_frames,
    load_belief_csv,
    load_see_csv,
    observer_files,
    parse_observer,
    rcg_path,
)
from ss2d_env.study.accuracy import DIST_BUCKETS, POS_BUCKETS, bucket_table, format_summary, nonfinite_counts
from ss2d_env.study.evaluate import missing_rows, position_errors

__all__ = ["compare_beliefs", "sightings_from_rows"]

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


def compare_beliefs(game_dir, observers: list[str], estimators: list[str], out, *, checkpoint_dir=None,
                    progress: bool = True, score_frames: tuple[int, int] | None = None) -> dict:
    """Score estimators and the real belief on the real belief's rows; write summary.json etc.

    ``score_frames`` = (first, stop): score only those frames (e.g. the second half, for models
    trained on the first); the trackers and estimators still run from the first frame.
    ``observers`` (``["l_9", ...]``) must each have a see and a belief file (else
    ``FileNotFoundError`` listing those that do); ``out`` must not be ``game_dir`` (checked before
    anything is read or written). Statistics follow :mod:`ss2d_env.study.accuracy`'s rule for empty
    cells and non-finite errors; ``summary.json`` is strict JSON.
    """
    game_dir, out = Path(game_dir), Path(out)
    check_output_dir(out, [game_dir])
    if score_frames is not None and (len(score_frames) != 2 or not 0 <= score_frames[0] < score_frames[1]):
        raise ValueError(f"score_frames must be (first, stop) with 0 <= first < stop, got {score_frames!r}")
    files = observer_files(game_dir, observers, ("see", "belief"))
    t0 = time.perf_counter()
    log = rcg_path(game_dir)
    _, frames = read_rcg(log)
    frames = list(frames)
    sees = {n: load_see_csv(f["see"]) for n, f in files.items()}  # every file checked before the long run
    beliefs = {n: load_belief_csv(f["belief"]) for n, f in files.items()}
    for n, f in files.items():
        check_frames(f["see"], sees[n], len(frames), log)
        check_frames(f["belief"], beliefs[n], len(frames), log)
    ests = {n: estimator_with_checkpoints(n, checkpoint_dir) for n in estimators}
    params = ServerParams()
    cols = {n: [] for n in ("target", "pos_count", "distance")}
    errors: dict[str, list] = {n: [] for n in ["real_helios", *estimators]}
    seconds = dict.fromkeys(estimators, 0.0)
    steps = 0
    missing = dict.fromkeys(estimators, 0)
    for name in files:
        me = parse_observer(name)
        tracker = Tracker(params, np.array([me]))
        for e in ests.values():
            e.reset(params=params)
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
            tracker.set_self(pos, vel, body)
            saw = f in sees[name]
            if saw:
                batch = SeeBatch(None, sightings_from_rows(sees[name][f], me), None, np.array([me]))
                tracker.update(batch, pos[[me]], vel[[me]], np.array([face]))
            width = _WIDTH.get(float(fr.players[me - 1, _F["view_width"]]), 1)
            obs = Observation.from_arrays(f, me, tracker.pos[0], tracker.vel[0], tracker.body[0], tracker.counts[:, 0],
                                          tracker.seen[0], tracker.ident[0], saw=saw, view_width=width, face=face,
                                          dist_error=tracker.dist_error[0])
            preds = {}
            for n, e in ests.items():
                t1 = time.perf_counter()
                e.update(obs)
                preds[n] = e.predict().pos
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
            errors["real_helios"].append(np.hypot(*(real - pos[j]).T))
            for n in estimators:
                errors[n].append(position_errors(preds[n][j], pos[j]))
                missing[n] += missing_rows(preds[n][j])
    if not cols["target"]:
        span = f" in frames {score_frames[0]}..{score_frames[1] - 1}" if score_frames else ""
        raise ValueError(f"{game_dir}: no scored rows (no play_on frame{span} where the belief of "
                         f"{', '.join(files)} holds a known object)")
    a = {k: np.concatenate(v) for k, v in cols.items()}
    e = {k: np.concatenate(v) for k, v in errors.items()}

    def part(sel):
        errs = {n: v[sel] for n, v in e.items()}
        return {"pos_count": bucket_table(a["pos_count"][sel], errs, POS_BUCKETS),
                "distance": bucket_table(a["distance"][sel], errs, DIST_BUCKETS)}

    summary = {"players": part(a["target"] > 0), "ball": part(a["target"] == 0),
               "speed_ms": {"real_helios": 0.0, **{n: seconds[n] / max(steps, 1) * 1e3 for n in estimators}}}
    summary["missing_estimates"] = missing
    summary["nonfinite_errors"] = nonfinite_counts(e)
    summary["config"] = {"game_dir": str(game_dir), "observers": list(files), "estimators": estimators,
                         "checkpoint_dir": str(checkpoint_dir) if checkpoint_dir else None,
                         "rows": int(len(a["target"])),
                         "score_frames": list(score_frames) if score_frames else None,
                         "wall_s": round(time.perf_counter() - t0, 1)}
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=1, allow_nan=False))
    atomic_write_text(out / "summary.md", format_summary(summary))
    return summary
