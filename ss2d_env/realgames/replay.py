"""A real game log through the whole estimation study (``ss2d rcg replay``), and report formatters.

:func:`replay_rcg` turns a ``.rcg`` into episodes (the log's true states through the project's
sensor and tracker, :func:`ss2d_env.io.rcg.rcg_episodes`) and scores estimators on them with
the accuracy benchmark. :func:`format_check_sensor` prints the summary of
:func:`ss2d_env.realgames.check_sensor.check_sensor`.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence
from pathlib import Path

from ss2d_env.core.constants import player_index
from ss2d_env.io.paths import check_output_dir

__all__ = ["replay_rcg", "format_check_sensor"]


def replay_rcg(game: str | os.PathLike[str], estimators: Sequence[str], out: str | os.PathLike[str], *,
               observers: Sequence[str | int] = ("l_9",), checkpoint_dir: str | None = None, min_n: int = 30,
               progress: bool = True) -> dict:
    """Score ``estimators`` on a real game's true states seen through the project's sensor.

    Args:
        game: the game log (``.rcg`` or ``.rcg.gz``, ULG4/5/6).
        estimators: registered estimator names (learned ones need ``checkpoint_dir``).
        out: output folder (summary.json, summary.md, heatmaps, pairwise maps); never the log.
        observers: players whose world models are scored: ``l_9``, ``right_5`` or indices 1..22.
        checkpoint_dir: folder with ``NAME.safetensors`` for the learned estimators.
        min_n: rows a heatmap bin needs to be drawn (>= 1).
        progress: show progress bars.

    Returns:
        The benchmark summary (:func:`ss2d_env.study.accuracy.run_benchmark`).
    """
    from ss2d_env.io.episodes import write_episode
    from ss2d_env.io.rcg import rcg_episodes
    from ss2d_env.study.accuracy import run_benchmark

    from .check_hear import model_heard_logs

    game = Path(game)
    if not game.is_file():
        raise FileNotFoundError(f"game log not found: {game}")
    if not estimators:
        raise ValueError("no estimators given")
    if min_n < 1:
        raise ValueError(f"min_n must be >= 1, got {min_n}")
    indices = [player_index(o) for o in observers]
    if not indices:
        raise ValueError("no observers given")
    check_output_dir(out, inputs=[game])
    from estimators.base import check_estimators

    check_estimators(estimators, checkpoint_dir)  # a bad checkpoint fails now, not after the conversion
    with tempfile.TemporaryDirectory() as tmp:
        for i, ep in enumerate(rcg_episodes(game, hearing=model_heard_logs)):
            write_episode(Path(tmp) / f"game_{i:05d}.npz", ep)
        return run_benchmark(tmp, list(estimators), out, checkpoint_dir=checkpoint_dir, observers=indices,
                             min_n=min_n, progress=progress)


def format_check_sensor(summary: dict, max_mismatches: int = 10) -> str:
    """The token match fractions of ``check_sensor`` [%] and its first mismatches, as text lines."""
    lines = [f"{summary['messages']} see messages replayed: object lists {100 * summary['object_lists']:.4f} %"]
    for cls in ("dist", "dir", "chg", "bodyhead"):
        lines.append(f"  {cls:9s} {100 * summary[cls]:.4f} % of {summary[cls + '_n']}")
    for m in summary["first_mismatches"][:max_mismatches]:
        lines.append(f"  {m['observer']} frame {m['frame']} {m['what']}: recorded {m['recorded']} "
                     f"vs {m['predicted']}")
    return "\n".join(lines)
