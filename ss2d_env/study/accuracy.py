"""The CYRUS benchmark (``ss2d benchmark``): estimator errors by pos_count and distance.

Tables (mean/median/p90 error [m] and row counts by pos_count bucket and by distance bucket,
for players and for the ball), the paper's heatmaps (error over pos_count x distance per
estimator; pairwise "which is better" maps, black where a bin has fewer than ``min_n`` rows)
for the paper's pair (observer left_9, target left_5) and for all pairs, inference speed, and a
Markdown summary. Everything lands in ``out`` with the config beside it.

Buckets: ``POS_BUCKETS`` hold whole pos_counts ``lo <= c <= hi`` (0, 1, 2, 3, 4, 5, 6-10, >10);
``DIST_BUCKETS`` hold true observer-to-target distances ``lo <= d < hi`` [m] (0-10, 10-20,
20-40, >40; so 10.0 m is in 10-20 and 40.0 m in >40).

Missing and non-finite values (the rule every table, map and summary follows):

* a cell with no rows has ``n = 0`` and ``mean``/``median``/``p90`` ``null`` in JSON, empty in
  the CSV, ``-`` in Markdown;
* a missing estimate (NaN) on a scored row is scored as a centre-spot guess
  (:func:`ss2d_env.study.evaluate.position_errors`) and counted per estimator in
  ``summary["missing_estimates"]``;
* a non-finite error (an infinite estimate, a non-finite truth) is never averaged: its cell has
  ``nonfinite = k`` and ``null`` statistics (``nan(k)`` in Markdown), ``summary["nonfinite_errors"]``
  counts them per estimator, ``summary.md`` says so, and heatmap bins holding one are black like
  bins with fewer than ``min_n`` rows.

``summary.json`` and ``config.json`` are strict JSON (no NaN or Infinity). The output folder must
not be the data folder (refused before anything is read or written).
"""

from __future__ import annotations

import json
import math
import os
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from estimators.base import estimator_with_checkpoints
from ss2d_env.io.atomic import atomic_write, atomic_write_text
from ss2d_env.io.episodes import episode_paths, read_episode
from ss2d_env.io.paths import check_output_dir
from ss2d_env.study.evaluate import ErrorRows, evaluate_episode

__all__ = ["POS_BUCKETS", "DIST_BUCKETS", "bucket_table", "nonfinite_counts", "run_benchmark", "format_summary"]

POS_BUCKETS = (("0", 0, 0), ("1", 1, 1), ("2", 2, 2), ("3", 3, 3), ("4", 4, 4), ("5", 5, 5), ("6-10", 6, 10),
               (">10", 11, 10**9))
DIST_BUCKETS = (("0-10", 0.0, 10.0), ("10-20", 10.0, 20.0), ("20-40", 20.0, 40.0), (">40", 40.0, np.inf))


def _stats(e: np.ndarray) -> dict:
    e = np.asarray(e, dtype=float)
    bad = int((~np.isfinite(e)).sum())
    out = {"mean": None, "median": None, "p90": None, "n": int(len(e)), "nonfinite": bad}
    if len(e) and not bad:
        with np.errstate(over="ignore"):
            vals = {"mean": float(e.mean()), "median": float(np.median(e)), "p90": float(np.percentile(e, 90))}
        out.update({k: v if math.isfinite(v) else None for k, v in vals.items()})
    return out


def nonfinite_counts(errors: dict) -> dict:
    """``{estimator: number of non-finite errors}`` of ``{estimator: errors (n,)}``."""
    return {k: int((~np.isfinite(np.asarray(v, dtype=float))).sum()) for k, v in errors.items()}


def bucket_table(values: np.ndarray, errors: dict, buckets) -> dict:
    """``{bucket: {estimator: {mean, median, p90, n, nonfinite}}}`` of the rows in each bucket.

    A bucket ``(name, lo, hi)`` with an integer ``hi`` holds ``lo <= value <= hi``, with a float
    ``hi`` ``lo <= value < hi``. Empty cells and non-finite errors follow the module's rule.
    """
    out = {}
    for name, lo, hi in buckets:
        sel = (values >= lo) & (values <= hi) if isinstance(hi, int) else (values >= lo) & (values < hi)
        out[name] = {est: _stats(e[sel]) for est, e in errors.items()}
    return out


def _grid(a: dict, sel: np.ndarray, errors: np.ndarray, min_n: int) -> np.ndarray:
    g = np.full((len(POS_BUCKETS), len(DIST_BUCKETS)), np.nan)
    for i, (_, plo, phi) in enumerate(POS_BUCKETS):
        for j, (_, dlo, dhi) in enumerate(DIST_BUCKETS):
            cell = sel & (a["pos_count"] >= plo) & (a["pos_count"] <= phi) & (a["distance"] >= dlo) & (
                a["distance"] < dhi)
            if cell.sum() >= min_n and np.isfinite(errors[cell]).all():
                g[i, j] = errors[cell].mean()
    return g


def _heatmaps(a: dict, sel: np.ndarray, title: str, path: Path, min_n: int) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(a["errors"])
    grids = {n: _grid(a, sel, a["errors"][n], min_n) for n in names}
    vmax = np.nanmax([np.nanmax(g) if np.isfinite(g).any() else 0 for g in grids.values()] + [1.0])
    # one 4-column x 8-row panel per estimator, shared y labels, the colorbar right beside them
    fig, axes = plt.subplots(1, len(names), figsize=(0.6 + 2.1 * len(names) + 0.8, 4.0), squeeze=False,
                             sharey=True, layout="constrained")
    cmap = plt.get_cmap("viridis").with_extremes(bad="black")
    for ax, n in zip(axes[0], names):
        im = ax.imshow(np.ma.masked_invalid(grids[n]), cmap=cmap, vmin=0, vmax=vmax, aspect="auto", origin="lower")
        ax.set_title(n, fontsize=9)
        ax.set_xticks(range(len(DIST_BUCKETS)), [d[0] for d in DIST_BUCKETS], fontsize=7)
        ax.set_yticks(range(len(POS_BUCKETS)), [p[0] for p in POS_BUCKETS], fontsize=7)
        ax.set_xlabel("distance [m]", fontsize=8)
        for (i, j), v in np.ndenumerate(grids[n]):
            if np.isfinite(v):
                ax.text(j, i, f"{v:.1f}", ha="center", va="center", fontsize=6, color="w" if v < vmax * 0.6 else "k")
    axes[0][0].set_ylabel("pos_count", fontsize=8)
    cbar = fig.colorbar(im, ax=axes[0].tolist(), fraction=0.9 / (2.1 * len(names) + 1.4), pad=0.01, aspect=30)
    cbar.set_label("mean error [m]", fontsize=8)
    cbar.ax.tick_params(labelsize=7)
    title = f"{title}\n(black: fewer than {min_n} rows or a non-finite error)"
    fig.suptitle(title, fontsize=9)
    _save_fig(fig, path)
    plt.close(fig)
    return {n: np.where(np.isfinite(g), g, None).tolist() for n, g in grids.items()}


def _pairwise(a: dict, sel: np.ndarray, title: str, path: Path, min_n: int) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    names = list(a["errors"])
    pairs = [(x, y) for i, x in enumerate(names) for y in names[i + 1:]]
    if not pairs:
        return
    cols = min(4, len(pairs))
    rows = int(np.ceil(len(pairs) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.0 * cols, 3.0 * rows), squeeze=False)
    cmap = ListedColormap(["#d95f02", "#bbbbbb", "#1b9e77"]).with_extremes(bad="black")
    for ax, (x, y) in zip(axes.flat, pairs):
        gx, gy = _grid(a, sel, a["errors"][x], min_n), _grid(a, sel, a["errors"][y], min_n)
        better = np.where(gx < gy * 0.97, 1.0, np.where(gy < gx * 0.97, -1.0, 0.0))
        better = np.ma.masked_where(~np.isfinite(gx) | ~np.isfinite(gy), better)
        ax.imshow(better, cmap=cmap, vmin=-1, vmax=1, aspect="auto", origin="lower")
        ax.set_title(f"green: {x} better\norange: {y} better", fontsize=7)
        ax.set_xticks(range(len(DIST_BUCKETS)), [d[0] for d in DIST_BUCKETS], fontsize=6)
        ax.set_yticks(range(len(POS_BUCKETS)), [p[0] for p in POS_BUCKETS], fontsize=6)
    for ax in list(axes.flat)[len(pairs):]:
        ax.axis("off")
    fig.suptitle(f"{title} (grey: within 3 %, black: < {min_n} rows)", fontsize=9)
    fig.tight_layout()
    _save_fig(fig, path)
    plt.close(fig)


def _save_fig(fig, path: Path) -> None:
    atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=110))


def run_benchmark(data: str | os.PathLike[str], estimators: list[str], out: str | os.PathLike[str], *,
                  checkpoint_dir: str | None = None, observers: list[int] | None = None, max_games: int | None = None,
                  min_n: int = 30, pair: tuple[int, int] = (9, 5), seed: int = 0, progress: bool = True) -> dict:
    """Score ``estimators`` on the games in ``data``; write tables, heatmaps and ``summary.json``.

    ``out`` must not be ``data`` (``ValueError`` before anything is read or written); it is
    created once every game has been scored.
    """
    if not estimators:
        raise ValueError("no estimators given")
    out = check_output_dir(out, [data])
    if min_n < 1:
        raise ValueError(f"min_n must be >= 1, got {min_n}")
    if len(pair) != 2 or not all(1 <= int(k) <= 22 for k in pair):
        raise ValueError(f"pair must be (observer, target) object indices 1..22, got {pair!r}")
    paths = episode_paths(data)
    if max_games:
        paths = paths[:max_games]
    if not paths:
        raise ValueError(f"no complete episodes in {data} (run `ss2d generate` first)")
    observers = observers or [pair[0]]
    ests = {n: estimator_with_checkpoints(n, checkpoint_dir) for n in estimators}
    rows = ErrorRows()
    t0 = time.perf_counter()
    for gi, p in enumerate(tqdm(paths, desc="benchmark", unit="game", disable=not progress)):
        evaluate_episode(read_episode(p), ests, observers, rows, game=gi)
    a = rows.arrays()
    if len(a["target"]) == 0:
        raise ValueError("no scored rows (no play_on cycles with seen objects)")
    players = a["target"] > 0
    ball = a["target"] == 0

    def part(sel):
        errs = {n: e[sel] for n, e in a["errors"].items()}
        return {"pos_count": bucket_table(a["pos_count"][sel], errs, POS_BUCKETS),
                "distance": bucket_table(a["distance"][sel], errs, DIST_BUCKETS)}

    summary = {"players": part(players), "ball": part(ball),
               "speed_ms": {n: rows.seconds[n] / max(rows.steps, 1) * 1e3 for n in estimators},
               "missing_estimates": {n: rows.missing.get(n, 0) for n in estimators},
               "nonfinite_errors": nonfinite_counts(a["errors"])}
    out.mkdir(parents=True, exist_ok=True)
    pair_sel = (a["observer"] == pair[0]) & (a["target"] == pair[1])
    summary["heatmaps"] = {
        "pair": _heatmaps(a, pair_sel, f"error by pos_count x distance, observer {pair[0]} -> target {pair[1]}",
                          out / "heatmap_pair.png", min_n),
        "all_players": _heatmaps(a, players, "error by pos_count x distance, all observer/target pairs",
                                 out / "heatmap_all.png", min_n),
    }
    _pairwise(a, players, "which estimator is better, all pairs", out / "better_all.png", min_n)
    _pairwise(a, pair_sel, f"which estimator is better, {pair[0]} -> {pair[1]}", out / "better_pair.png", min_n)
    config = {"data": str(data), "games": [p.name for p in paths], "estimators": estimators,
              "checkpoint_dir": str(checkpoint_dir) if checkpoint_dir else None, "observers": observers,
              "pair": list(pair), "min_n": min_n,
              "seed": seed, "rows": int(len(a["target"])), "wall_s": round(time.perf_counter() - t0, 2)}
    summary["config"] = config
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=1, allow_nan=False))
    atomic_write_text(out / "config.json", json.dumps(config, indent=1, allow_nan=False))
    atomic_write_text(out / "errors_by_bucket.csv", _csv(summary))
    md = format_summary(summary)
    atomic_write_text(out / "summary.md", md)
    return summary


def _csv(summary: dict) -> str:
    lines = ["object,axis,bucket,estimator,mean,median,p90,n,nonfinite"]
    for obj in ("players", "ball"):
        for axis in ("pos_count", "distance"):
            for b, per in summary[obj][axis].items():
                for est, s in per.items():
                    vals = ["" if s[k] is None else f"{s[k]:.4f}" for k in ("mean", "median", "p90")]
                    lines.append(",".join([obj, axis, b, est, *vals, str(s["n"]), str(s.get("nonfinite", 0))]))
    return "\n".join(lines) + "\n"


def _cell(s: dict) -> str:
    if s.get("nonfinite"):
        return f"nan({s['nonfinite']})"
    return "-" if s["mean"] is None else f"{s['mean']:.2f}"


def format_summary(summary: dict) -> str:
    """Markdown tables of mean error [m] (n rows) by pos_count and distance.

    ``-``: no rows; ``nan(k)``: k non-finite errors in the cell (never averaged).
    """
    ests = list(summary["speed_ms"])
    out = []
    bad = {k: v for k, v in summary.get("nonfinite_errors", {}).items() if v}
    if bad:
        out.append("\n**non-finite errors** (cells marked nan(k), not averaged): "
                   + ", ".join(f"{k} {v} rows" for k, v in bad.items()))
    missing = {k: v for k, v in summary.get("missing_estimates", {}).items() if v}
    if missing:
        out.append("\nmissing estimates (NaN, scored as a centre-spot guess): "
                   + ", ".join(f"{k} {v} rows" for k, v in missing.items()))
    for obj in ("players", "ball"):
        for axis in ("pos_count", "distance"):
            table = summary[obj][axis]
            out.append(f"\n### {obj}: mean error [m] by {axis}\n")
            out.append("| " + axis + " | n | " + " | ".join(ests) + " |")
            out.append("|" + "---|" * (len(ests) + 2))
            for b, per in table.items():
                n = next(iter(per.values()))["n"]
                cells = [_cell(per[e]) for e in ests]
                out.append(f"| {b} | {n} | " + " | ".join(cells) + " |")
    out.append("\n### inference speed [ms per observer-cycle]\n")
    out.append("| " + " | ".join(ests) + " |")
    out.append("|" + "---|" * len(ests))
    out.append("| " + " | ".join(f"{summary['speed_ms'][e]:.3f}" for e in ests) + " |")
    return "\n".join(out) + "\n"
