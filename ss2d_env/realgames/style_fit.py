"""Fit a team's style from its real game logs: ``ss2d style fit LOGS... --team NAME --out STYLE.json``.

What is fitted (own frame: the team attacks +x; metres), from every game and every side the team
plays (helios-base against itself gives two sides a game):

- **the formation**, per play-mode group (``teams.fitted.MODE_GROUPS``) and unum: where the player
  stands as a function of the ball position, on a uniform grid of ball positions. Each node's
  value is a Gaussian-kernel (Nadaraya-Watson) mean of the player's logged positions, weighted by
  how close the logged ball was to the node (``bandwidth`` m), shrunk towards a prior where the
  logs have few frames near the node (``prior_weight`` frames' worth): the wide-bandwidth map for
  play_on, the play_on map for the set-play and kick-off groups. Frames where the player is its
  team's nearest to the ball (the one chasing it or taking the set play) are left out: the
  scripted chase rule plays that part. This is the regression that a formation editor's
  Delaunay-triangulated ball-position samples express; no formation file is read.
- **kick-off places**: the mean place of each unum in the first frame of each kick-off.
- **movement**: ``walk_gain`` :data:`WALK_GAIN`, calibrated once on helios-base's speed percentiles.
- **set-play waits**: per kind (kick_in, corner_kick, goal_kick, free_kick, kick_off ...), the
  median length [frames] of the team's own set plays of that kind, less ``TAKE_CYCLES`` (the
  taker's own approach and kick, which the match plays), capped at ``MAX_WAIT``.

The result is a ``teams.fitted`` JSON document (``load_style`` reads and checks it), with its
provenance: the logs (path, sha256), the frames used per group, the fit's settings, the command.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np

from ..core.teams.fitted import KICK_OFF, MODE_GROUPS, PLAY_ON, SET_PLAY_KINDS, STYLE_FORMAT, load_style
from .team_frames import load_games, side_view, team_sides

__all__ = ["fit_style", "write_style", "GRID", "TAKE_CYCLES", "MAX_WAIT"]

GRID = {"x0": -52.5, "x1": 52.5, "nx": 22, "y0": -34.0, "y1": 34.0, "ny": 15}  # ball nodes every 5 m x 4.9 m
TAKE_CYCLES = 3  # [cycles] what a set play lasts after the wait: the taker's last steps and its kick
MAX_WAIT = 90  # [cycles] below the referee's drop-ball time (100)
_WIDE = 15.0  # [m] the bandwidth of the play_on prior
# [dash power per metre to the target] helios-base's players keep moving with the ball: the scripted
# walk_gain (14) leaves ours standing (speed p50 0.103 m/cycle against the real 0.176, game0); 40
# gives 0.160 (p90 0.292 vs 0.321), 100 gives 0.167 but spreads the roles more (docs/sim2real.md)
WALK_GAIN = 40.0


def fit_style(paths, team: str, *, bandwidth: float = 6.0, prior_weight: float = 10.0, base: str = "possession",
              command: str | None = None) -> dict:
    """The fitted style document of ``team`` from the games under ``paths`` (see the module docstring).

    Raises ValueError naming the problem: no game, or a team that plays in none of them.
    """
    if not (np.isfinite(bandwidth) and bandwidth > 0) or not (np.isfinite(prior_weight) and prior_weight > 0):
        raise ValueError(f"bandwidth and prior_weight must be > 0, got {bandwidth!r}, {prior_weight!r}")
    games, sources = [], []
    for p in [paths] if isinstance(paths, (str, Path)) else paths:
        found = load_games(p)
        games += found
    views = []
    for g in games:
        sides = team_sides(g, team)
        for s in sides:
            views.append(side_view(g, s))
        if sides:
            sources.append({"path": g.source, "sides": ["lr"[s] for s in sides], "teams": list(g.teams),
                            "sha256": _sha256(g.source)})
    if not views:
        seen = sorted({t for g in games for t in g.teams})
        raise ValueError(f"team {team!r} plays in none of the {len(games)} games given (teams seen: {', '.join(seen)})")
    ball = np.concatenate([v.ball for v in views])
    mates = np.concatenate([v.mates for v in views])
    group = np.concatenate([v.group for v in views])
    ok = np.isfinite(ball).all(axis=1) & np.isfinite(mates).all(axis=(1, 2))
    ball, mates, group = ball[ok], mates[ok], group[ok]
    d_ball = np.hypot(*(mates - ball[:, None, :]).transpose(2, 0, 1))
    chaser = np.zeros_like(d_ball, dtype=bool)
    chaser[np.arange(len(d_ball)), np.argmin(d_ball, axis=1)] = True
    nodes = _nodes(GRID)  # (nx, ny, 2)
    play_on = group == PLAY_ON
    tables = {}
    wide_prior = _nw(nodes, ball[play_on], mates[play_on], ~chaser[play_on], _WIDE, prior_weight,
                     prior=np.broadcast_to(_mean(mates[play_on], ~chaser[play_on]), (*nodes.shape[:2], 11, 2)))
    tables["play_on"] = _nw(nodes, ball[play_on], mates[play_on], ~chaser[play_on], bandwidth, prior_weight,
                            prior=wide_prior)
    for gi, name in enumerate(MODE_GROUPS):
        if gi == PLAY_ON:
            continue
        m = group == gi
        h = bandwidth if gi != KICK_OFF else 3.0 * bandwidth
        tables[name] = _nw(nodes, ball[m], mates[m], ~chaser[m], h, prior_weight, prior=tables["play_on"])
    frames = {name: int((group == gi).sum()) for gi, name in enumerate(MODE_GROUPS)}
    doc = {
        "format": STYLE_FORMAT, "version": 1, "team": team, "base": base, "grid": dict(GRID),
        "formation": {name: _rounded(tables[name].transpose(2, 0, 1, 3)) for name in MODE_GROUPS},
        "kickoff_positions": _rounded(_kickoff(views)),
        "set_play_wait": _waits(views),
        "style": {"walk_gain": WALK_GAIN},
        "provenance": {"command": command or " ".join(["ss2d", *sys.argv[1:]]), "games": sources,
                       "frames": frames, "bandwidth_m": bandwidth, "prior_weight": prior_weight,
                       "take_cycles": TAKE_CYCLES, "chaser_rule": "the team's nearest player to the ball left out"},
    }
    return doc


def write_style(doc: dict, out: str | Path) -> Path:
    """Write ``doc`` to ``out`` atomically (temp file + rename) after checking that it loads as a style."""
    from ..io.atomic import atomic_write

    out = Path(out)
    if out.exists() and not _is_style_file(out):
        raise ValueError(f"refusing to overwrite {out}: it is not a team style file (ss2d style fit writes one)")
    text = json.dumps(doc, separators=(",", ":")) + "\n"
    atomic_write(out, lambda fh: fh.write(text.encode("utf-8")))
    load_style(f"style:{out}")  # the file a team will play loads and checks
    return out


def _is_style_file(path: Path) -> bool:
    try:
        with open(path, "rb") as fh:
            head = fh.read(64)
    except OSError:
        return False
    return head.lstrip().startswith(b"{") and STYLE_FORMAT.encode() in head


def _sha256(path: str) -> str | None:
    if not Path(path).is_file():
        return None
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _nodes(grid: dict) -> np.ndarray:
    xs = np.linspace(grid["x0"], grid["x1"], grid["nx"])
    ys = np.linspace(grid["y0"], grid["y1"], grid["ny"])
    return np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1)


def _mean(mates: np.ndarray, use: np.ndarray | None = None) -> np.ndarray:
    """(11, 2) each player's mean place over the frames ``use`` (M, 11) marks (all by default)."""
    if use is None:
        use = np.ones(mates.shape[:2], dtype=bool)
    w = use.astype(np.float64)
    n = w.sum(axis=0)
    mean = np.einsum("mi,mik->ik", w, mates) / np.maximum(n, 1.0)[:, None]
    return np.where((n > 0)[:, None], mean, 0.0)


def _nw(nodes, ball, mates, use, h: float, k: float, *, prior) -> np.ndarray:
    """(nx, ny, 11, 2): the kernel mean at each node of each player's place, shrunk to ``prior`` by ``k`` frames."""
    flat = nodes.reshape(-1, 2)
    out = np.empty((len(flat), 11, 2))
    pri = np.asarray(prior).reshape(len(flat), 11, 2)
    w_use = use.astype(np.float64)  # (M, 11)
    for a in range(0, len(flat), 64):
        q = flat[a: a + 64]
        d2 = ((q[:, None, :] - ball[None, :, :]) ** 2).sum(-1)  # (Q, M)
        w = np.exp(-d2 / (2.0 * h * h))
        wi = w @ w_use  # (Q, 11): each player's weight
        s = np.einsum("qm,mi,mik->qik", w, w_use, mates)
        out[a: a + 64] = (s + k * pri[a: a + 64]) / (wi + k)[..., None]
    return out.reshape(*nodes.shape[:2], 11, 2)


def _runs(mode: np.ndarray):
    """(start, stop, mode) of each run of equal play modes."""
    change = np.flatnonzero(mode[1:] != mode[:-1]) + 1
    starts = np.r_[0, change]
    stops = np.r_[change, len(mode)]
    return [(int(a), int(b), str(mode[a])) for a, b in zip(starts, stops)]


def _kickoff(views) -> np.ndarray:
    first = []
    for v in views:
        for a, _, mode in _runs(v.play_mode):
            if mode.startswith("kick_off_") and np.isfinite(v.mates[a]).all():
                first.append(v.mates[a])
    if not first:
        return np.minimum(_mean(np.concatenate([v.mates for v in views])), -1.0)
    pos = np.mean(first, axis=0)
    pos[:, 0] = np.minimum(pos[:, 0], -0.5)
    return pos


def _waits(views) -> dict:
    lengths: dict[str, list[int]] = {}
    for v in views:
        own = "lr"[v.side]
        for a, b, mode in _runs(v.play_mode):
            kind, _, suffix = mode.rpartition("_")
            if suffix == own and kind in SET_PLAY_KINDS and b < len(v.play_mode):  # a run cut by the log's end: no
                lengths.setdefault(kind, []).append(b - a)
    return {k: int(min(max(round(float(np.median(v))) - TAKE_CYCLES, 0), MAX_WAIT)) for k, v in sorted(lengths.items())}


def _rounded(a: np.ndarray) -> list:
    return np.round(np.asarray(a, dtype=np.float64), 1).tolist()  # 0.1 m: far below what the fit can tell
