"""``ss2d view goals``: does looking change the score? Belief teams against a true-state team.

The left team plays on its beliefs (``decision_hook=BeliefPlay(("left",))``: every player decides
from its own tracker + estimator) and all 11 of its players look with one view policy; the
right team decides from the true state. Both sides play the same scripted style, so the
true-state condition (both sides on the truth) is the even reference. The same seeds are used
for every condition (paired games). Goals are the left team's for / against per game.
"""

from __future__ import annotations

import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from tqdm import tqdm

from estimators.base import make_estimator
from ss2d_env.core.match import Match, MatchConfig
from ss2d_env.envs.belief_team import BeliefPlay
from ss2d_env.io.atomic import atomic_write, atomic_write_text
from ss2d_env.io.paths import check_output_dir
from ss2d_env.view.evaluate import check_count, check_names, short_labels
from ss2d_env.view.policies import look_commands, make_policy

__all__ = ["play_game", "evaluate_goals", "TRUE_STATE"]

TRUE_STATE = "true_state"


def play_game(condition: str, seed: int, cycles: int, style: str = "possession",
              estimator: str = "helios") -> dict:
    """One game; ``condition`` is ``true_state`` or a view policy name/path for the belief team."""
    belief = condition != TRUE_STATE
    cfg = MatchConfig(max_cycles=cycles, left_team=style, right_team=style)
    match = Match(cfg, seed=seed, decision_hook=BeliefPlay(("left",), estimator) if belief else None)
    agents = list(range(1, 12))
    policy = make_policy(condition) if belief else None
    if policy is not None:
        policy.reset(seed)
    widths = np.zeros(3)
    while not match.done:
        choices = {} if policy is None else dict(zip(agents, policy.act_many(match, agents)))
        match.step(*look_commands(match, choices))
        widths += np.bincount(match.view_width[1:12], minlength=3)
    score = match.referee.score
    return {"condition": condition, "seed": seed, "goals_for": int(score[0]), "goals_against": int(score[1]),
            "width_share": (widths / widths.sum()).tolist()}


def _play(job):
    try:  # worker processes: one torch thread each (policy MLPs are tiny)
        import torch

        torch.set_num_threads(1)
    except ImportError:
        pass
    return play_game(*job)


def evaluate_goals(conditions: list[str], *, games: int = 4, seed: int = 0, cycles: int = 6000,
                   style: str = "possession", estimator: str = "helios", workers: int = 1,
                   out: str | None = None, progress: bool = True) -> dict:
    """Goals for/against of the left team per condition over ``games`` paired games.

    ``conditions``: ``true_state`` and/or view policy names or files, all checked before any game;
    ``games``, ``cycles``, ``workers`` >= 1. Bad values raise a one-line ``ValueError``.
    """
    check_names(conditions, "conditions")
    for arg, v in (("games", games), ("cycles", cycles), ("workers", workers)):
        check_count(arg, v)
    if out is not None:
        check_output_dir(out)
    make_estimator(estimator)
    for c in conditions:  # fail before any game is played
        if c != TRUE_STATE:
            make_policy(c)
    jobs = [(c, seed + g, cycles, style, estimator) for c in conditions for g in range(games)]
    bar = tqdm(total=len(jobs), desc="games", unit="game", disable=not progress)
    results = []
    if workers == 1:
        for j in jobs:
            results.append(_play(j))
            bar.update()
    else:
        with ProcessPoolExecutor(workers) as pool:
            for r in pool.map(_play, jobs):
                results.append(r)
                bar.update()
    bar.close()
    summary = {}
    for c in conditions:
        rs = [r for r in results if r["condition"] == c]
        gf = np.array([r["goals_for"] for r in rs])
        ga = np.array([r["goals_against"] for r in rs])
        share = np.mean([r["width_share"] for r in rs], axis=0)
        summary[c] = {"goals_for": float(gf.mean()), "goals_against": float(ga.mean()),
                      "goal_diff": float((gf - ga).mean()), "goal_diff_sd": float((gf - ga).std(ddof=1))
                      if len(rs) > 1 else None,
                      "per_game": [[int(a), int(b)] for a, b in zip(gf, ga)],
                      "width_share": dict(zip(("narrow", "normal", "wide"), share.tolist()))}
    if out:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out / "goals.json", json.dumps(summary, indent=1))
        atomic_write_text(out / "config.json", json.dumps({"conditions": conditions, "games": games, "seed": seed,
                                                           "cycles": cycles, "style": style,
                                                           "estimator": estimator}, indent=1))
        atomic_write_text(out / "goals.md", format_goals(summary))
        _plot(summary, out / "goals.png")
    return summary


def format_goals(summary: dict) -> str:
    """Markdown table: goals for/against and difference per condition."""
    lines = ["| left team | goals for | goals against | goal diff (sd) | narrow/normal/wide |",
             "|---|---|---|---|---|"]
    for c, s in summary.items():
        sd = "" if s["goal_diff_sd"] is None else f" ({s['goal_diff_sd']:.2f})"
        w = s["width_share"]
        name = "true state" if c == TRUE_STATE else f"beliefs, view {c}"
        lines.append(f"| {name} | {s['goals_for']:.2f} | {s['goals_against']:.2f} | {s['goal_diff']:+.2f}{sd} | "
                     f"{w['narrow']:.2f}/{w['normal']:.2f}/{w['wide']:.2f} |")
    return "\n".join(lines) + "\n"


def _plot(summary: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(summary)
    x = np.arange(len(names))
    fig, ax = plt.subplots(figsize=(1.4 * len(names) + 2, 3.2))
    ax.bar(x - 0.2, [summary[n]["goals_for"] for n in names], 0.4, label="for", color="#1b9e77")
    ax.bar(x + 0.2, [summary[n]["goals_against"] for n in names], 0.4, label="against", color="#d95f02")
    ax.set_xticks(x, short_labels(names), fontsize=8)
    ax.set_ylabel("goals per game (left team)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=110))
    plt.close(fig)
