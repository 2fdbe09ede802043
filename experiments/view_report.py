"""Report trained view policies across training seeds against the baselines, without test-set selection.

For every run folder (``RUN/best_model.zip`` and ``RUN/final_model.zip``), the better of the two
on *validation* episodes (``--val-seed``) is kept; then the baselines and the kept models are
scored on *test* episodes (``--test-seed``, never used for any choice) with ``ss2d view
evaluate``'s measure. Runs are grouped by their folder's parent (e.g. ``runs/view_dqn``) and
reported as mean +- sd over seeds. Writes ``report.json``, ``report.md`` and ``policies.png``
(labels ``group/seed``) into ``--out``;
``--ship PATH`` copies the group's best run on validation to PATH (``X.zip`` or ``X.safetensors``:
the SB3 zip, the safetensors pair and the normaliser, whichever exist).
Policies are read without unpickling: ``X.safetensors`` when the run wrote it, else ``X.zip``.
Tiny: ``python experiments/view_report.py --runs "" --baselines wide,helios --episodes 1 --cycles 50``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import tyro


@dataclass
class Args:
    """Validation-selected, test-scored report of trained view policies."""

    out: str = "out/view_report"
    """output folder"""
    runs: str = ""
    """comma-separated run folders (empty: baselines only)"""
    baselines: str = "narrow,normal,wide,round_robin,random,helios,wide_scan"
    """comma-separated baseline names"""
    episodes: int = 6
    """test episodes (validation uses the same number)"""
    cycles: int = 1000
    """cycles per episode"""
    test_seed: int = 100
    """first test episode seed"""
    val_seed: int = 200
    """first validation episode seed"""
    ship: str = ""
    """copy the best run (by validation) of the first group here"""


def main(args: Args) -> dict:
    import torch

    torch.set_num_threads(1)  # policy MLPs are tiny
    from ss2d_env.io.atomic import atomic_write_bytes, atomic_write_text
    from ss2d_env.view.evaluate import evaluate_policies, plot_summary

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    runs = [Path(r) for r in args.runs.split(",") if r.strip()]
    chosen, val = {}, {}
    for run in runs:
        cands = [_policy_file(run / f) for f in ("best_model", "final_model")]
        cands = [c for c in cands if c]
        if not cands:
            raise SystemExit(f"{run}: no best_model.zip or final_model.zip")
        s = evaluate_policies(cands, episodes=args.episodes, seed=args.val_seed, cycles=args.cycles, progress=False)
        pick = min(cands, key=lambda c: s[c]["mean_error"])
        chosen[str(run)], val[str(run)] = pick, s[pick]["mean_error"]
    names = [b for b in args.baselines.split(",") if b.strip()] + list(chosen.values())
    test = evaluate_policies(names, episodes=args.episodes, seed=args.test_seed, cycles=args.cycles, progress=True)
    groups: dict = {}
    for run, pick in chosen.items():
        groups.setdefault(str(Path(run).parent), []).append((run, pick))
    report = {"baselines": {b: _row(test[b]) for b in names if b not in chosen.values()}, "groups": {}}
    for g, members in groups.items():
        rows = {run: {**_row(test[pick]), "model": Path(pick).name, "val_mean_error": val[run]}
                for run, pick in members}
        me = np.array([r["mean_error"] for r in rows.values()])
        we = np.array([r["weighted_error"] for r in rows.values()])
        report["groups"][g] = {"runs": rows, "mean_error": float(me.mean()),
                               "mean_error_sd": float(me.std(ddof=1)) if len(me) > 1 else None,
                               "weighted_error": float(we.mean()),
                               "weighted_error_sd": float(we.std(ddof=1)) if len(we) > 1 else None}
    report["config"] = {k: getattr(args, k) for k in ("episodes", "cycles", "test_seed", "val_seed")}
    atomic_write_text(out / "report.json", json.dumps(report, indent=1))
    atomic_write_text(out / "report.md", _markdown(report))
    label = {pick: f"{Path(run).parent.name}/{Path(run).name.split('__')[2] if '__' in run else Path(run).name}"
             for run, pick in chosen.items()}
    plot_summary({label.get(n, n): test[n] for n in names}, out / "policies.png")
    print(_markdown(report))
    if args.ship and groups:
        first = next(iter(groups.values()))
        run, pick = min(first, key=lambda m: val[m[0]])
        src, dest = Path(pick).with_suffix(""), Path(args.ship).with_suffix("")
        for suffix in (".zip", ".safetensors", ".policy.json", ".normalize.json"):
            if src.with_suffix(suffix).exists():
                atomic_write_bytes(dest.with_suffix(suffix), src.with_suffix(suffix).read_bytes())
        print(f"shipped {src}.* -> {dest}.*")
    return report


def _policy_file(stem: Path) -> str | None:
    """``stem.safetensors`` if the run wrote it (nothing in it can execute), else ``stem.zip``, else None."""
    for suffix in (".safetensors", ".zip"):
        if stem.with_suffix(suffix).exists():
            return str(stem.with_suffix(suffix))
    return None


def _row(s: dict) -> dict:
    return {"mean_error": s["mean_error"], "ball_error": s["ball_error"], "players_error": s["players_error"],
            "weighted_error": s["weighted_error"], "width_share": s["width_share"]}


def _markdown(r: dict) -> str:
    lines = ["| policy | mean error [m] | ball | players | weighted (reward) | narrow/normal/wide |",
             "|---|---|---|---|---|---|"]

    def add(name, s):
        w = s["width_share"]
        lines.append(f"| {name} | {s['mean_error']:.2f} | {s['ball_error']:.2f} | {s['players_error']:.2f} | "
                     f"{s['weighted_error']:.2f} | {w['narrow']:.2f}/{w['normal']:.2f}/{w['wide']:.2f} |")

    for b, s in r["baselines"].items():
        add(b, s)
    for g, gs in r["groups"].items():
        for run, s in gs["runs"].items():
            add(f"{Path(run).name} ({s['model']})", s)
        sd = "" if gs["mean_error_sd"] is None else f" +- {gs['mean_error_sd']:.2f}"
        wsd = "" if gs["weighted_error_sd"] is None else f" +- {gs['weighted_error_sd']:.2f}"
        lines.append(f"| **{Path(g).name}: mean over {len(gs['runs'])} seeds** | **{gs['mean_error']:.2f}{sd}** "
                     f"| | | {gs['weighted_error']:.2f}{wsd} | |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main(tyro.cli(Args))
