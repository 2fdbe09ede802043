"""The whole CYRUS study on an embedded default (``ss2d pipeline``, the README's main job).

1. generate training games (possession vs pressing), held-out games of the same styles and
   games against the ``counter`` style that training never saw;
2. train the small DNN, LSTM and joint models (by-game validation split, early stopping);
3. benchmark last_seen, helios, kalman, dnn, lstm and joint on both test sets: tables by
   pos_count and distance, the paper's heatmaps and pairwise maps, inference speed.

Defaults take a few minutes on 2 CPU cores; ``--games``, ``--cycles`` and ``--epochs`` scale it
up (the paper's set is ``--games 400 --cycles 6000``, see docs/estimators.md).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from ss2d_env.io.atomic import atomic_write_text
from ss2d_env.study.accuracy import format_summary, run_benchmark
from ss2d_env.study.generate import generate
from ss2d_env.tools.extras import require

__all__ = ["run_pipeline", "format_pipeline", "PIPELINE_EXTRA"]

PIPELINE_EXTRA = {"torch": "study", "safetensors": "study", "matplotlib": "study"}  # module -> extra installing it

SMALL_MODELS = {"dnn": {}, "lstm": {}, "joint": {"d_model": 48, "heads": 4, "layers": 2}}  # trained, small sizes
ESTIMATORS = ["last_seen", "helios", "kalman", *SMALL_MODELS]


def run_pipeline(out: str | Path = "out/pipeline", *, games: int = 8, test_games: int = 2, cycles: int = 3000,
                 epochs: int = 6, seed: int = 0, workers: int | None = None, observers: list[int] | None = None,
                 progress: bool = True, communication: bool = True) -> dict:
    """Generate, train, benchmark; return {"held_out": summary, "unseen_style": summary}.

    ``communication``: the games are played with say/hear (the default, as real games) or sensor-only.

    Needs torch, safetensors and matplotlib (``pip install 'ss2d-vision[study]'``): checked first,
    before any game is played (``MissingExtra``).
    """
    for module, extra in PIPELINE_EXTRA.items():
        require(module, extra, what="ss2d pipeline")
    from estimators.learned.train import TrainConfig, train

    out = Path(out)
    t0 = time.perf_counter()
    timings = {}
    data = {"train": out / "data" / "train", "test": out / "data" / "test", "unseen": out / "data" / "unseen_style"}
    gen = {
        "train": generate(games, data["train"], cycles=cycles, seed=seed, workers=workers, progress=progress,
                          communication=communication),
        "test": generate(test_games, data["test"], cycles=cycles, seed=seed + 1000, workers=workers,
                         progress=progress, communication=communication),
        "unseen": generate(test_games, data["unseen"], teams=("possession", "counter"), cycles=cycles,
                           seed=seed + 2000, workers=workers, progress=progress, communication=communication),
    }
    timings["generate_s"] = round(time.perf_counter() - t0, 1)
    ck = out / "checkpoints"
    trained = {}
    for kind in SMALL_MODELS:
        t1 = time.perf_counter()
        cfg = TrainConfig(estimator=kind, data=str(data["train"]), out=str(ck / kind), epochs=epochs, seed=seed,
                          model=SMALL_MODELS[kind], sample_every=4 if kind == "joint" else 1,
                          val_fraction=0.25)
        info = train(cfg, progress=progress)
        trained[kind] = {"best_val_error_m": info["best_val_error_m"], "epochs": info["epochs_run"],
                         "samples_per_s": round(info["samples_per_s"]), "seconds": round(time.perf_counter() - t1, 1)}
    timings["train_s"] = round(sum(v["seconds"] for v in trained.values()), 1)
    t2 = time.perf_counter()
    observers = observers or [9]
    results = {}
    for name, folder in (("held_out", data["test"]), ("unseen_style", data["unseen"])):
        results[name] = run_benchmark(folder, ESTIMATORS, out / f"benchmark_{name}", checkpoint_dir=str(ck),
                                      observers=observers, progress=progress, min_n=20)
    timings["benchmark_s"] = round(time.perf_counter() - t2, 1)
    timings["total_s"] = round(time.perf_counter() - t0, 1)
    report = ["# ss2d-vision pipeline", "",
              f"{games} training games, {test_games} held-out and {test_games} unseen-style games of {cycles} "
              f"cycles; observers {observers}; timings {timings}.", "",
              "## Training", "", "| model | best validation error [m] | epochs | samples/s | s |",
              "|---|---|---|---|---|"]
    for k, v in trained.items():
        report.append(f"| {k} | {v['best_val_error_m']:.2f} | {v['epochs']} | {v['samples_per_s']} | {v['seconds']} |")
    for name, s in results.items():
        report += ["", f"## Benchmark: {name.replace('_', ' ')} games", format_summary(s)]
    atomic_write_text(out / "pipeline.md", "\n".join(report) + "\n")
    atomic_write_text(out / "pipeline.json", json.dumps({"generate": gen, "trained": trained, "timings": timings,
                                                         "observers": observers}, indent=1, default=str))
    return {"held_out": results["held_out"], "unseen_style": results["unseen_style"], "trained": trained,
            "timings": timings}


def format_pipeline(res: dict, out: str | Path) -> str:
    """The held-out table by pos_count (mean error [m] of players seen by the observers), timings, outputs."""
    table = format_summary(res["held_out"]).split("### players: mean error [m] by distance")[0]
    return (f"Held-out games, players seen by the observers, mean error [m]:\n{table}\n"
            f"timings: {res['timings']}\n"
            f"wrote {out}/pipeline.md and {out}/benchmark_*/ (summary.json, heatmaps, pairwise maps)")
