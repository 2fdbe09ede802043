"""Self-localisation from landmark sightings (flags, goals, lines), as a librcsc-style client does.

Face direction from a seen line (its direction token gives the angle between the gaze and the
line's normal), then the position as the error-weighted mean of ``flag - polar(dist, dir + face)``
over the seen flags, with librcsc's distance table (quantize_step_l = 0.01) for the distance
and +-0.5 deg for the direction. Global rcssserver frame, metres and radians.

This is the optional mode (``MatchConfig(self_localization=True)``); exact self pose is the
default. librcsc intersects sector regions on a grid instead of averaging; the averaged
estimate is simpler and, on the real server's messages, within ~0.1-0.2 m (docs/sensor.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .sensor import LINE_NAMES, LINE_NORMAL_RAD, SEEN, default_landmarks
from .tracker import unquantize_distance

__all__ = ["Pose", "localize_objects", "localize_batch", "face_from_line"]

_LINE_NORMAL = dict(zip(LINE_NAMES, LINE_NORMAL_RAD))  # outward normal of each line [rad]
_DIR_ERR = math.radians(0.5)


@dataclass
class Pose:
    """Estimated position (x, y) [m], head direction ``face`` [rad] and 1-sigma errors."""

    x: float
    y: float
    face: float
    pos_error: float
    n_flags: int


def face_from_line(name: str, dir_deg: float, *, outside: bool = False) -> float:
    """Head direction [rad] from one line sighting (token ``dir_deg``), global frame."""
    alpha = math.radians(dir_deg + 90.0) if dir_deg < 0 else math.radians(dir_deg - 90.0)
    normal = _LINE_NORMAL[name] + (math.pi if outside else 0.0)
    face = normal - alpha
    return math.atan2(math.sin(face), math.cos(face))


def _solve(flag_pos: np.ndarray, dist: np.ndarray, dir_deg: np.ndarray, face: float, qstep: float):
    avg, err = unquantize_distance(dist, qstep)
    g = np.deg2rad(dir_deg) + face
    est = flag_pos - avg[:, None] * np.stack([np.cos(g), np.sin(g)], axis=1)
    var = err ** 2 + (avg * _DIR_ERR) ** 2 + 1e-6
    w = 1.0 / var
    pos = (est * w[:, None]).sum(axis=0) / w.sum()
    resid = float((w * ((est - pos) ** 2).sum(axis=1)).sum())
    return pos, float(np.sqrt(1.0 / w.sum())), resid


def _best_pose(line_name: str, line_dir: float, n_lines: int, flag_pos, dist, dir_deg, qstep):
    """Face from the first line, position from the flags.

    Off the pitch (two lines) the line's normal may be flipped: the candidate whose flag
    estimates agree best wins.
    """
    options = (False, True) if n_lines > 1 else (False,)
    best = None
    for flip in options:
        face = face_from_line(line_name, line_dir, outside=flip)
        pos, err, resid = _solve(flag_pos, dist, dir_deg, face, qstep)
        if best is None or resid < best[3]:
            best = (pos, face, err, resid)
    return best


def localize_objects(objects: list[dict], *, qstep: float = 0.01) -> Pose | None:
    """Pose from one parsed see message (``objects[]`` as in the rcssserver recordings).

    Returns None without a line or without a flag in view.
    """
    lm = default_landmarks()
    index = {n: i for i, n in enumerate(lm.names)}
    lines = [o for o in objects if o["kind"] == "line"]
    flags = [o for o in objects if o["kind"] in ("flag", "goal") and o["name"] in index]
    if not lines or not flags:
        return None
    pos = np.array([lm.pos[index[o["name"]]] for o in flags])
    pos_est, face, err, _ = _best_pose(lines[0]["name"], float(lines[0]["dir"]), len(lines), pos,
                                       np.array([o["dist"] for o in flags], float),
                                       np.array([o["dir"] for o in flags], float), qstep)
    return Pose(float(pos_est[0]), float(pos_est[1]), face, err, len(flags))


def localize_batch(batch, qstep: float = 0.01):
    """Poses of the K observers of a SeeBatch with landmarks: arrays pos (K, 2), face (K,), ok (K,)."""
    if batch.landmarks is None or batch.lines is None:
        raise ValueError("self-localisation needs landmark sightings (MatchConfig(landmarks=True))")
    lm = default_landmarks()
    s, ln = batch.landmarks, batch.lines
    k = s.kind.shape[0]
    pos = np.full((k, 2), np.nan)
    face = np.full(k, np.nan)
    ok = np.zeros(k, dtype=bool)
    for r in range(k):
        seen_lines = np.nonzero(ln.seen[r])[0]
        flags = np.nonzero(s.kind[r] == SEEN)[0]
        if len(seen_lines) == 0 or len(flags) == 0:
            continue
        p, f, _, _ = _best_pose(LINE_NAMES[seen_lines[0]], float(ln.dir[r, seen_lines[0]]), len(seen_lines),
                                lm.pos[flags], s.dist[r, flags], s.dir[r, flags], qstep)
        pos[r], face[r], ok[r] = p, f, True
    return pos, face, ok
