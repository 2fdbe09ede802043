"""Reproduce the CYRUS 2023 study on ss2d-vision: generate games, train DNN/LSTM (+ joint), benchmark.

Readable top to bottom; every step is a library call, so the CLI (`ss2d pipeline`) and this
script run the same code. Tiny: `python experiments/cyrus_benchmark.py --games 3 --cycles 200
--epochs 1`; the paper's set: `--games 400 --cycles 6000 --paper-size --device cuda`.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import tyro

from estimators.base import learned_estimators, online_estimators, trainable_estimators
from estimators.learned.models import PAPER_SIZES
from estimators.learned.train import TrainConfig, train
from ss2d_env.core.constants import player_index
from ss2d_env.study.accuracy import format_summary, run_benchmark
from ss2d_env.study.generate import generate


@dataclass
class Args:
    """CYRUS benchmark on ss2d-vision."""

    out: str = "runs/cyrus"
    """output folder"""
    games: int = 8
    """training games"""
    test_games: int = 2
    """held-out games (same styles) and unseen-style games (each)"""
    cycles: int = 3000
    """cycles per game (6000 = a full game)"""
    epochs: int = 6
    """training epochs (early stopping may end sooner)"""
    seed: int = 0
    """seed of games, splits and weights"""
    paper_size: bool = False
    """CYRUS layer sizes for dnn and lstm"""
    device: str = "cpu"
    """torch device for training"""
    observers: tuple[str, ...] = ("l_9",)
    """benchmark observers: l_9, r_5 or indices 1..22 (the paper: l_9)"""


def main(args: Args) -> None:
    run = Path(args.out) / f"cyrus__{args.seed}__{int(time.time())}"
    run.mkdir(parents=True, exist_ok=True)
    (run / "args.json").write_text(json.dumps(asdict(args), indent=1))
    # 1. data: training games, held-out games, games against an unseen style
    train_dir, test_dir, unseen_dir = run / "train", run / "test", run / "unseen"
    generate(args.games, train_dir, cycles=args.cycles, seed=args.seed)
    generate(args.test_games, test_dir, cycles=args.cycles, seed=args.seed + 1000)
    generate(args.test_games, unseen_dir, teams=("possession", "counter"), cycles=args.cycles, seed=args.seed + 2000)
    # 2. train the learned estimators
    learned = learned_estimators()  # dnn, lstm, joint, dnn_online (+ any registered through entry points)
    for kind in trainable_estimators():  # dnn_online runs the dnn's checkpoint
        model = dict(PAPER_SIZES.get(kind, {})) if args.paper_size else {}
        train(TrainConfig(estimator=kind, data=str(train_dir), out=str(run / "ckpt" / kind), epochs=args.epochs,
                          seed=args.seed, model=model, device=args.device, sample_every=4 if kind == "joint" else 1))
    # 3. benchmark all estimators on both test sets
    observers = [player_index(o) for o in args.observers]
    for name, folder in (("held_out", test_dir), ("unseen_style", unseen_dir)):
        summary = run_benchmark(folder, [*online_estimators(), *learned], run / name,
                                checkpoint_dir=str(run / "ckpt"), observers=observers, min_n=20)
        print(f"\n## {name}\n" + format_summary(summary))
    print(f"results in {run}")


if __name__ == "__main__":
    main(tyro.cli(Args))
