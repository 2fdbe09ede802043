"""How much a world model lives on hearing: one measure for real beliefs and simulated trackers.

A librcsc world model sets a player's ``pos_count`` to 0 when it sees it and to 1 when a heard
position replaces it (FORMAT.md); otherwise the count grows by one per cycle. From a player's
``pos_count`` series alone, frame by frame:

- a **heard update** is a frame where the count is 1 while the previous frame's was not 0 (not
  seen last frame, so the 1 is not one cycle of ageing) or the player was absent;
- each row with a count >= 1 was **last updated** by a sighting (the run of counts goes back to
  a 0) or by hearing (it goes back to a heard update); rows whose origin is unknown (the series
  starts above 0, or the player reappears above 1) are left out, and a count of 1 in the first
  frame is not counted as an update.

:func:`hearing_stats` gives the heard updates per frame (per observer: summed over its players)
and, per pos_count bucket (1-2, 3-5, 6-10, >10), the share of rows last updated by hearing —
the figures the hearing issue states for the real games (0.60-0.68 updates per frame per field
player; ~10 / 27 / 47 / 39 %). The same function reads a real belief file
(:func:`belief_pos_counts`) and a simulated match's trackers (:func:`simulated_pos_counts`), so
the two are compared like for like. Players are forgotten at ``pos_count`` 30 (librcsc drops
them; the simulated tracker's slots are treated the same).
"""

from __future__ import annotations

import csv
import gzip
import os
from pathlib import Path

import numpy as np

from .ball_watch import REAL_OBSERVERS, ball_watch_shares, count_ball_watch

__all__ = ["BUCKETS", "FORGET", "hearing_stats", "belief_pos_counts", "simulated_pos_counts", "real_hearing_stats",
           "simulated_hearing_stats", "mean_stats", "format_hearing", "REAL_OBSERVERS", "SIM_OBSERVERS"]

BUCKETS = (("1-2", 1, 2), ("3-5", 3, 5), ("6-10", 6, 10), (">10", 11, 29))
FORGET = 30  # [cycles] a player with this pos_count is dropped from the world model
ABSENT = -1
_UNKNOWN = -2  # before the first frame: whatever came before is not known
SIM_OBSERVERS = (5, 9, 10, 16, 20)  # the same shirts in a simulated match (object indices)


def hearing_stats(pos_count: np.ndarray, counted: np.ndarray | None = None) -> dict:
    """Heard updates per frame and the share of rows last updated by hearing, from pos_count series.

    Args:
        pos_count: (T, M) int, one column per tracked player of one observer, consecutive frames;
            ``-1`` (or anything >= 30) where the player is not in the world model.
        counted: (T,) bool, the frames to count (all by default); the others still carry the
            series (e.g. stopped frames of a real game).

    Returns:
        ``{"frames", "updates", "updates_per_frame", "share": {bucket: fraction or None},
        "rows": {bucket: n}}``.
    """
    pc = np.asarray(pos_count)
    if pc.ndim != 2:
        raise ValueError(f"pos_count must be (frames, players), got shape {pc.shape}")
    pc = np.where((pc < 0) | (pc >= FORGET), ABSENT, pc).astype(np.int64)
    t_n, m = pc.shape
    use = np.ones(t_n, dtype=bool) if counted is None else np.asarray(counted, dtype=bool)
    if use.shape != (t_n,):
        raise ValueError(f"counted must have one entry per frame ({t_n}), got shape {use.shape}")
    prev = np.vstack([np.full((1, m), _UNKNOWN), pc[:-1]]) if t_n else pc
    heard = (pc == 1) & (prev != 0) & (prev != _UNKNOWN)
    # origin of each row: 1 seen, 2 heard, 0 unknown; carried along the run of growing counts
    origin = np.zeros((t_n, m), dtype=np.int8)
    last = np.zeros(m, dtype=np.int8)
    for t in range(t_n):
        last = np.where(pc[t] == 0, 1, np.where(heard[t], 2, np.where(prev[t] < 0, 0, last)))
        last = np.where(pc[t] == ABSENT, 0, last).astype(np.int8)
        origin[t] = last
    share, rows = {}, {}
    for name, lo, hi in BUCKETS:
        sel = (pc >= lo) & (pc <= hi) & (origin > 0) & use[:, None]
        n = int(sel.sum())
        rows[name] = n
        share[name] = float((origin[sel] == 2).mean()) if n else None
    frames = int(use.sum())
    updates = int(heard[use].sum())
    return {"frames": frames, "updates": updates, "updates_per_frame": updates / frames if frames else None,
            "share": share, "rows": rows}


def belief_pos_counts(path: str | os.PathLike[str]) -> tuple[np.ndarray, np.ndarray]:
    """(pos_count (T, 21), counted (T,)) of the numbered players in a real ``belief_<side>_<unum>.csv.gz``.

    Frames 0..last in order (rows of frame -1 are skipped); columns: the observer's teammates
    then the opponents by shirt number, the observer itself left out; -1 where the belief holds
    no numbered row for that player. ``counted``: frames with ``stopped == 0`` (the clock ran).
    """
    path = Path(path)
    name = path.name
    try:
        side, unum = name.removeprefix("belief_").split(".")[0].split("_")
        me = (side, int(unum))
    except ValueError:
        raise ValueError(f"{path}: not a belief_<side>_<unum>.csv.gz file name") from None
    cols = [(s, u) for s in ((side, "r" if side == "l" else "l")) for u in range(1, 12) if (s, u) != me]
    col = {k: j for j, k in enumerate(cols)}
    rows: dict[int, list] = {}
    stopped: dict[int, bool] = {}
    try:
        with gzip.open(path, "rt", newline="") as fh:
            reader = csv.DictReader(fh)
            for line, r in enumerate(reader, start=2):
                try:
                    frame = int(r["frame"])
                    if frame < 0:
                        continue
                    stopped[frame] = r["stopped"] != "0"
                    if r["kind"] not in ("t", "o"):
                        continue
                    key = (r["target_side"], int(r["target_unum"]))
                    if key in col:
                        rows.setdefault(frame, []).append((col[key], int(r["pos_count"])))
                except (KeyError, ValueError, TypeError) as exc:
                    raise ValueError(f"{path}:{line}: bad belief row ({exc})") from None
    except FileNotFoundError:
        raise
    except (EOFError, OSError, UnicodeDecodeError, csv.Error) as exc:  # cut short, not gzip, not text
        raise ValueError(f"{path}: unreadable belief file ({exc})") from None
    if not stopped:
        raise ValueError(f"{path}: no belief rows")
    n = max(stopped) + 1
    pc = np.full((n, len(cols)), ABSENT, dtype=np.int64)
    for frame, items in rows.items():
        for j, c in items:
            pc[frame, j] = c
    counted = np.array([not stopped.get(f, True) for f in range(n)])
    return pc, counted


def real_hearing_stats(game_dir: str | os.PathLike[str], observers=REAL_OBSERVERS) -> dict:
    """:func:`hearing_stats` of each real observer's belief file in ``game_dir`` that exists, and their mean."""
    game_dir = Path(game_dir)
    per = {}
    for name in observers:
        path = game_dir / f"belief_{name}.csv.gz"
        if path.exists():
            per[name] = hearing_stats(*belief_pos_counts(path))
    if not per:
        raise FileNotFoundError(f"{game_dir}: none of belief_{{{','.join(observers)}}}.csv.gz")
    return {"observers": per, "mean": mean_stats(list(per.values()))}


def mean_stats(stats: list[dict]) -> dict:
    """The mean over observers of :func:`hearing_stats` results (updates per frame and each share)."""
    share = {}
    for name, _, _ in BUCKETS:
        vals = [s["share"][name] for s in stats if s["share"][name] is not None]
        share[name] = float(np.mean(vals)) if vals else None
    ups = [s["updates_per_frame"] for s in stats if s["updates_per_frame"] is not None]
    return {"updates_per_frame": float(np.mean(ups)) if ups else None, "share": share, "observers": len(stats)}


def simulated_pos_counts(match, observers, ball_watch: dict | None = None) -> np.ndarray:
    """Play ``match`` to its end; (T, len(observers), 23) each observer's tracker ``pos_count`` after every cycle.

    ``ball_watch``: a dict to gather the observers' play_on sees that showed the ball
    (``realgames.ball_watch.count_ball_watch``).
    """
    obs = np.asarray(observers, dtype=np.int64)
    rows = np.asarray(match.tracker.rows(obs))
    out = []
    while not match.done:
        match.step()
        out.append(match.tracker.pos_count[rows].copy())
        if ball_watch is not None:
            count_ball_watch(match, rows, obs, ball_watch)
    return np.array(out)


def simulated_hearing_stats(*, games: int = 2, cycles: int = 3000, seed: int = 100, observers=SIM_OBSERVERS,
                            config: dict | None = None, progress: bool = False) -> dict:
    """:func:`hearing_stats` of simulated games (default match with communication), per observer and mean.

    ``observers``: object indices 1..22 (default: shirts 5, 9, 10 of the left team and 5, 9 of the
    right, the real games' field observers); all field players' mean is given too (``all_field``),
    and the share of the field players' play_on sees that showed the ball (``ball_watch``,
    ``realgames.ball_watch``).
    Games use seeds ``seed``, ``seed + 1``, ...
    """
    from tqdm import tqdm

    from ss2d_env.core.match import Match, MatchConfig

    if games < 1 or cycles < 1:
        raise ValueError(f"games and cycles must be >= 1, got games={games}, cycles={cycles}")
    field = [i for i in range(1, 23) if i not in (1, 12)]
    per: dict[int, list] = {o: [] for o in observers}
    every: list[dict] = []
    watch: dict = {}
    for g in tqdm(range(games), desc="simulated games", unit="game", disable=not progress):
        match = Match(MatchConfig(**{**(config or {}), "max_cycles": cycles}), seed=seed + g)
        pc = simulated_pos_counts(match, field, watch)
        for k, o in enumerate(field):
            st = hearing_stats(pc[:, k, [j for j in range(1, 23) if j != o]])
            every.append(st)
            if o in per:
                per[o].append(st)
    return {"observers": {str(o): mean_stats(v) for o, v in per.items()},
            "mean": mean_stats([s for v in per.values() for s in v]), "all_field": mean_stats(every),
            "ball_watch": ball_watch_shares(watch) if watch.get("sees") else None,
            "games": games, "cycles": cycles, "seed": seed}


def _cell(x, pct: bool) -> str:
    if x is None:
        return "-"
    return f"{100 * x:.1f} %" if pct else f"{x:.3f}"


def format_hearing(rows: dict, reference: str | None = None, tolerance: float = 0.25) -> str:
    """A markdown table of ``{label: mean_stats(...)}``; with ``reference`` (a label), each other row's ratio to it.

    Ratio rows mark a value within ``tolerance`` (25 %) of the reference with ``ok``.
    """
    head = ["", "heard updates / frame"] + [f"heard share {b}" for b, _, _ in BUCKETS]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    ref = rows.get(reference) if reference else None
    for label, st in rows.items():
        vals = [_cell(st["updates_per_frame"], False)] + [_cell(st["share"][b], True) for b, _, _ in BUCKETS]
        out.append(f"| {label} | " + " | ".join(vals) + " |")
        if ref is not None and label != reference:
            ratios = []
            for a, b in [(st["updates_per_frame"], ref["updates_per_frame"])] + [
                    (st["share"][k], ref["share"][k]) for k, _, _ in BUCKETS]:
                if a is None or not b:
                    ratios.append("-")
                else:
                    r = a / b
                    ratios.append(f"{r:.2f}" + (" ok" if abs(r - 1.0) <= tolerance else ""))
            out.append(f"| {label} / {reference} | " + " | ".join(ratios) + " |")
    return "\n".join(out)
