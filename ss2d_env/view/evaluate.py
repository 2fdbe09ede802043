"""``ss2d view evaluate``: estimation error and view-width use of view policies.

For every policy and every seeded episode, the agent (default left_9) looks with the policy
while both scripted teams play; an estimator (default ``helios``) runs on the agent's tracker.
Errors [m] are against the truth, over the objects the agent has seen at least once (its own slot
excluded), every cycle; ``weighted_error`` is the reward's measure of SS2DVision-v0 (ball weight 2,
players by closeness to the ball). Goal difference is the agent's team's; here the teams decide
from the true state, so it cannot change — ``ss2d view goals`` (``view_goals.py``) lets belief
teams play.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from tqdm import tqdm

from estimators.base import Observation, checked_estimate, make_estimator
from ss2d_env.core.constants import COUNT_MAX
from ss2d_env.core.match import Match, MatchConfig
from ss2d_env.envs.common import EnvConfig, weighted_error
from ss2d_env.io.atomic import atomic_write, atomic_write_text
from ss2d_env.io.paths import check_output_dir
from ss2d_env.study.accuracy import POS_BUCKETS
from ss2d_env.study.evaluate import position_errors
from ss2d_env.view.policies import look_commands, make_policy

__all__ = ["evaluate_policies", "check_names", "check_count", "short_labels"]


def check_names(names, what: str) -> None:
    """Raise a one-line ValueError unless ``names`` is a non-empty list of distinct non-empty strings."""
    if isinstance(names, str) or not isinstance(names, (list, tuple)) or not names:
        raise ValueError(f"{what} must be a non-empty list of names, got {names!r}")
    for n in names:
        if not isinstance(n, str) or not n.strip():
            raise ValueError(f"{what}: empty name {n!r} in {list(names)!r}")
    dup = sorted({n for n in names if list(names).count(n) > 1})
    if dup:
        raise ValueError(f"{what}: {dup} listed more than once")


def check_count(arg: str, value) -> None:
    """Raise a one-line ValueError naming ``arg`` unless ``value`` is an integer >= 1."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{arg} must be an integer >= 1, got {value!r}")


def _run(policy, estimator, seed: int, cycles: int, agent: int):
    match = Match(MatchConfig(max_cycles=cycles), seed=seed)
    policy.reset(seed)
    estimator.reset(params=match.params)
    errs, pcs, kinds, widths, weighted = [], [], [], np.zeros(3), []
    reward_cfg = EnvConfig()
    estimator.update(Observation.from_match(match, agent))  # the kick-off senses (cycle 0)
    while not match.done:
        width, neck = policy.act(match, agent)
        view, neck_cmd = look_commands(match, {agent: (width, neck)})
        match.step(view=view, neck=neck_cmd)
        obs = Observation.from_match(match, agent)
        estimator.update(obs)
        pred = checked_estimate(estimator).pos
        weighted.append(weighted_error(match, agent, pred, reward_cfg))
        widths[int(match.view_width[agent])] += 1
        sel = obs.pos_count < COUNT_MAX
        sel[agent] = False
        j = np.nonzero(sel)[0]
        errs.append(position_errors(pred[j], match.field.pos[j]))
        pcs.append(obs.pos_count[j])
        kinds.append(j)
    side = 0 if agent <= 11 else 1
    score = match.referee.score
    return (np.concatenate(errs), np.concatenate(pcs), np.concatenate(kinds), widths, score[side] - score[1 - side],
            float(np.mean(weighted)))


def evaluate_policies(policies: list[str], *, episodes: int = 3, seed: int = 0, cycles: int = 1000,
                      agent: int = 9, estimator: str = "helios", out: str | None = None, progress: bool = True) -> dict:
    """Evaluate view policies; optionally write summary.json, summary.md and a plot into ``out``.

    ``policies``: names or policy file paths (:func:`~ss2d_env.view.policies.make_policy`), all
    loaded before any episode runs; ``agent``: the observing player's object index (1..22);
    ``episodes``, ``cycles`` >= 1. Bad values raise a one-line ``ValueError``.
    """
    check_names(policies, "policies")
    for arg, v in (("episodes", episodes), ("cycles", cycles)):
        check_count(arg, v)
    if isinstance(agent, bool) or not isinstance(agent, (int, np.integer)) or not 1 <= agent <= 22:
        raise ValueError(f"agent must be a player's object index 1..22 (0 is the ball), got {agent!r}")
    if out is not None:
        check_output_dir(out)
    pols = {name: make_policy(name) for name in policies}  # every name checked before any episode
    make_estimator(estimator)
    summary: dict = {}
    by_pc: dict = {}
    for name, pol in pols.items():
        est = make_estimator(estimator)
        all_e, all_pc, all_j, widths, gd, wtd = [], [], [], np.zeros(3), [], []
        for ep in tqdm(range(episodes), desc=name, unit="episode", disable=not progress):
            e, pc, j, w, g, we = _run(pol, est, seed + ep, cycles, agent)
            wtd.append(we)
            all_e.append(e)
            all_pc.append(pc)
            all_j.append(j)
            widths += w
            gd.append(g)
        e, pc, j = np.concatenate(all_e), np.concatenate(all_pc), np.concatenate(all_j)
        summary[name] = {"mean_error": _mean(e), "ball_error": _mean(e[j == 0]), "players_error": _mean(e[j > 0]),
                         "width_share": dict(zip(("narrow", "normal", "wide"), (widths / widths.sum()).tolist())),
                         "goal_diff": float(np.mean(gd)), "weighted_error": float(np.mean(wtd)),
                         "weighted_error_per_episode": wtd}
        by_pc[name] = {b: _mean(e[(pc >= lo) & (pc <= hi)]) for b, lo, hi in POS_BUCKETS}
    if out:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out / "summary.json", json.dumps(summary, indent=1, allow_nan=False))
        atomic_write_text(out / "by_pos_count.json", json.dumps(by_pc, indent=1, allow_nan=False))
        atomic_write_text(out / "config.json", json.dumps({"policies": policies, "episodes": episodes, "seed": seed,
                                                           "cycles": cycles, "agent": agent,
                                                           "estimator": estimator}, indent=1))
        atomic_write_text(out / "summary.md", format_table(summary))
        plot_summary(summary, out / "policies.png")
    return summary


def _mean(x: np.ndarray) -> float | None:
    """Mean error, or None (null in the strict JSON) if there is none or one is infinite."""
    return float(x.mean()) if len(x) and np.isfinite(x).all() else None


def format_table(summary: dict) -> str:
    """Markdown table of the evaluation."""
    lines = ["| policy | mean error [m] | ball | players | narrow | normal | wide | goal diff |",
             "|---|---|---|---|---|---|---|---|"]
    for n, s in summary.items():
        w = s["width_share"]
        m, b, p = (("-" if v is None else f"{v:.2f}") for v in (s["mean_error"], s["ball_error"], s["players_error"]))
        lines.append(f"| {n} | {m} | {b} | {p} | "
                     f"{w['narrow']:.2f} | {w['normal']:.2f} | {w['wide']:.2f} | {s['goal_diff']:+.2f} |")
    return "\n".join(lines) + "\n"


def short_labels(names: list[str], width: int = 12) -> list[str]:
    """Short plot labels of policy names and file paths, wrapped at ``width`` characters.

    A policy file becomes its stem, or ``<run>/best`` / ``<run>/final`` for a run folder's
    ``best_model``/``final_model`` (``<run>`` = ``algo__seed`` of CleanRL's run name);
    duplicates get ``#2``, ``#3``.
    """
    import textwrap

    out = []
    for n in names:
        p = Path(n)
        label = n
        if p.suffix in (".zip", ".safetensors") or "/" in n:
            label = p.stem if p.suffix else p.name
            if label in ("best_model", "final_model") and p.parent.name:
                parts = p.parent.name.split("__")
                run = "__".join(parts[1:3]) if len(parts) >= 3 else p.parent.name
                label = f"{run}/{label.replace('_model', '')}"
        out.append(label)
    seen: dict = {}
    for i, label in enumerate(out):
        seen[label] = seen.get(label, 0) + 1
        if seen[label] > 1:
            out[i] = f"{label}#{seen[label]}"
    return ["\n".join(textwrap.wrap(label, width, break_on_hyphens=False)) or label for label in out]


def plot_summary(summary: dict, path: Path) -> None:
    """Bar plots of the errors and the width shares of evaluated policies (PNG, atomic).

    Policies given as file paths are labelled by :func:`short_labels`.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = list(summary)
    names = short_labels(keys)
    x = np.arange(len(keys))
    lines = max(label.count("\n") + 1 for label in names)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(max(9.0, 2 * (0.9 * len(keys) + 0.8)), 3.4 + 0.15 * lines))
    a1.bar(x, [summary[n]["players_error"] or 0.0 for n in keys], color="#1b9e77", label="players")
    a1.plot(x, [np.nan if summary[n]["ball_error"] is None else summary[n]["ball_error"] for n in keys], "ko",
            label="ball")
    a1.set_ylabel("mean error [m]")
    a1.legend(fontsize=7, ncol=2, loc="lower center", bbox_to_anchor=(0.5, 1.0), frameon=False)
    bottom = np.zeros(len(keys))
    for k, c in zip(("narrow", "normal", "wide"), ("#66c2a5", "#fc8d62", "#8da0cb")):
        v = np.array([summary[n]["width_share"][k] for n in keys])
        a2.bar(x, v, bottom=bottom, color=c, label=k)
        bottom += v
    a2.set_ylabel("share of cycles")
    a2.legend(fontsize=7, ncol=3, loc="lower center", bbox_to_anchor=(0.5, 1.0), frameon=False)
    for ax in (a1, a2):
        ax.set_xticks(x, names, fontsize=8)
    fig.tight_layout()
    atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=110))
    plt.close(fig)
