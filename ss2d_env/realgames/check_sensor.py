"""Replay real games through the sensor: compare with what the real server sent the players.

``check_sensor(GAME_DIR)`` reads the game log (``raw/game.rcg[.gz]``) and each
``see_<side>_<unum>.csv.gz`` of a game folder in the layout of
``../shared/data/helios_games/game1`` (FORMAT.md there), runs the project's sensor on every
frame's logged true state with the observer's logged view width, neck and focus, and compares
the ball and player sightings message by message: object kinds and teams in order, distance and
direction tokens, and dist_chg/dir_chg/body/head where both carry them. The logged truth is
rounded to 1e-4 m / 1e-3 deg, so a few tokens near rounding boundaries differ, as in the
log-rounded probe frames (docs/sensor.md).
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np

from ss2d_env.core.params import ServerParams
from ss2d_env.core.see_message import message_objects, see_full
from ss2d_env.core.sensor import VIEW_CONE_DEG, deg2rad
from ss2d_env.io.rcg import PLAYER_FIELDS, read_rcg
from ss2d_env.realgames.game_dir import check_frames, load_see_csv, observer_files, parse_observer, rcg_path

__all__ = ["check_sensor", "load_see_csv"]

_F = {n: i for i, n in enumerate(PLAYER_FIELDS)}
_WIDTH = {w: i for i, w in enumerate(VIEW_CONE_DEG)}  # logged view width [deg] -> 0/1/2


def check_sensor(game_dir, observers: list[str] | None = None, *, seed: int = 0, max_frames: int | None = None) -> dict:
    """Token match fractions of the project's sensor against the recorded see messages.

    ``observers`` (``["l_9", ...]``, default: every observer with a see log) must each have a
    ``see_<side>_<unum>.csv.gz``; a missing one raises ``FileNotFoundError`` listing those there.
    """
    game_dir = Path(game_dir)
    files = observer_files(game_dir, observers, ("see",))
    log = rcg_path(game_dir)
    header, frames = read_rcg(log)
    teams = header.teams
    frame_list = []
    for fr in frames:
        frame_list.append(fr)
        if max_frames and len(frame_list) >= max_frames:
            break
    params = ServerParams()
    rng = np.random.default_rng(seed)
    tally = Counter()
    mismatches = []
    for name, paths in files.items():
        obs_index = parse_observer(name)
        rows_by_frame = load_see_csv(paths["see"])
        if not max_frames:
            check_frames(paths["see"], rows_by_frame, len(frame_list), log)
        sel = [f for f in sorted(rows_by_frame) if f < len(frame_list)]
        for f in sel:
            fr = frame_list[f]
            pos = np.zeros((23, 2))
            vel = np.zeros((23, 2))
            body = np.zeros(23)
            neck = np.zeros(23)
            pos[0], vel[0] = fr.ball[:2], fr.ball[2:]
            p = fr.players
            pos[1:] = p[:, [_F["x"], _F["y"]]]
            vel[1:] = p[:, [_F["vx"], _F["vy"]]]
            body[1:] = deg2rad(p[:, _F["body"]])
            neck[1:] = deg2rad(p[:, _F["neck"]])
            me = obs_index - 1
            width = _WIDTH.get(float(p[me, _F["view_width"]]), 1)
            fd, fdir = p[me, _F["focus_dist"]], deg2rad(p[me, _F["focus_dir"]])
            batch = see_full(params, rng, observer_index=np.array([obs_index]), pos=pos, vel=vel, body=body,
                             neck=neck, view_width=np.array([width]), focus_dist=np.array([fd]),
                             focus_dir=np.array([fdir]), with_landmarks=False)
            pred = [o for o in message_objects(batch, 0, team_names=teams) if o["kind"] in (
                "ball", "player", "close_ball", "close_player")]
            rec = rows_by_frame[f]
            tally["messages"] += 1
            kinds_p = [(o["kind"], o.get("team")) for o in pred]
            kinds_r = [({"ball": "ball", "player": "player", "ball_close": "close_ball",
                         "player_close": "close_player"}[r["obj"]], r["team"] or None) for r in rec]
            if len(kinds_p) != len(kinds_r) or any(a[0] != b[0] or (a[1] and b[1] and a[1] != b[1])
                                                   for a, b in zip(kinds_p, kinds_r)):
                if len(mismatches) < 20:
                    mismatches.append({"observer": name, "frame": f, "what": "object list",
                                       "recorded": kinds_r, "predicted": kinds_p})
                continue
            tally["lists_ok"] += 1
            for o, r in zip(pred, rec):
                for key, col in (("dist", "dist"), ("dir", "dir"), ("dist_chg", "dist_chg"), ("dir_chg", "dir_chg"),
                                 ("body_dir", "body_dir"), ("head_dir", "head_dir")):
                    rv = r[col]
                    if key not in o or rv is None:
                        continue
                    cls = {"dist_chg": "chg", "dir_chg": "chg", "body_dir": "bodyhead", "head_dir": "bodyhead"}.get(
                        key, key)
                    tally[cls + "_n"] += 1
                    if abs(float(o[key]) - rv) < 1e-6:
                        tally[cls + "_ok"] += 1
                    elif len(mismatches) < 20:
                        mismatches.append({"observer": name, "frame": f, "what": f"{o['kind']}.{key}",
                                           "recorded": rv, "predicted": float(o[key])})
    out = {"messages": tally["messages"], "object_lists": tally["lists_ok"] / max(tally["messages"], 1)}
    for cls in ("dist", "dir", "chg", "bodyhead"):
        out[cls] = tally[cls + "_ok"] / max(tally[cls + "_n"], 1)
        out[cls + "_n"] = tally[cls + "_n"]
    out["first_mismatches"] = mismatches
    return out
