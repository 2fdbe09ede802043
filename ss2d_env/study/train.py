"""Training of a learned estimator from user-level settings (``ss2d train``, experiments, users).

:func:`train_estimator` checks everything a user types (the estimator name, the observers, the
model-config JSON; the numbers through ``TrainConfig``) with one-line errors before any work, then calls
:func:`estimators.learned.train.train`. :func:`parse_model_config` reads the JSON overrides of
the model architecture (``ModelConfig`` fields) without importing torch.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

from ss2d_env.core.constants import player_index
from ss2d_env.io.paths import check_output_file
from ss2d_env.tools.extras import require

__all__ = ["train_estimator", "parse_model_config", "format_training"]


def parse_model_config(text: str | Mapping | None) -> dict:
    """JSON object text (or a mapping) -> a dict of model overrides; ``ValueError`` naming the problem."""
    if text is None or text == "":
        return {}
    if isinstance(text, Mapping):
        return dict(text)
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"--model-config is not valid JSON ({exc.msg} at character {exc.pos}): {text!r}") from None
    if not isinstance(value, dict):
        raise ValueError(f"--model-config must be a JSON object such as '{{\"hidden\": [128, 64]}}', got {text!r}")
    return value


def train_estimator(estimator: str, data: str | os.PathLike[str], out: str | os.PathLike[str], *,
                    epochs: int = 8, batch: int = 256, lr: float = 1e-3, patience: int = 2, seed: int = 0,
                    max_games: int | None = None, threads: int | None = None,
                    observers: Sequence[str | int] | None = None, paper_size: bool = False, device: str = "cpu",
                    model_config: str | Mapping | None = None, progress: bool = True, sample_every: int = 1) -> dict:
    """Train one learned estimator on a folder of episodes; write ``out.safetensors`` + ``.json`` + ``.log.csv``.

    Args:
        estimator: a trainable estimator's name (``estimators.base.trainable_estimators()``).
        data: folder of episodes (``ss2d generate``).
        out: checkpoint path prefix (``out.safetensors`` must be writable, not a folder, not ``data``).
        epochs, batch, patience: >= 1; ``lr`` > 0 and finite (Adam's learning rate).
        seed: seed of the split, the weights and the batches.
        max_games: use only the first N games (>= 1, or None for all).
        threads: torch threads (None: torch's default).
        observers: players whose world models give the training rows (``l_9``, ``r_5`` or 1..22;
            default all 22).
        paper_size: start from the CYRUS 2023 layer sizes (``PAPER_SIZES``).
        device: torch device (``cpu``, ``cuda``).
        model_config: JSON object text (or a mapping) of ``ModelConfig`` overrides, applied last.
        progress: show progress bars and per-epoch lines.
        sample_every: dnn/joint train on every n-th cycle (>= 1; the lstm on every cycle).

    Returns:
        The training summary of :func:`estimators.learned.train.train` (best validation error [m], ...).
    """
    from estimators.base import trainable_estimators

    if estimator not in trainable_estimators():
        raise ValueError(f"--estimator must be one of {', '.join(trainable_estimators())}, got {estimator!r}")
    if not os.path.isdir(data):
        raise FileNotFoundError(f"data folder not found: {data}")
    overrides = parse_model_config(model_config)
    indices = [player_index(o) for o in observers] if observers else list(range(1, 23))
    check_output_file(f"{out}.safetensors", inputs=[data])
    require("torch", "torch", what="ss2d train")
    require("safetensors", "torch", what="ss2d train")
    from estimators.learned.models import PAPER_SIZES, ModelConfig
    from estimators.learned.train import TrainConfig, train

    model = dict(PAPER_SIZES.get(estimator, {})) if paper_size else {}
    model.update(overrides)
    try:
        ModelConfig.from_dict(model, kind=estimator)  # unknown keys and bad values, before any work
    except ValueError as exc:
        raise ValueError(f"--model-config: {exc}") from None
    cfg = TrainConfig(estimator=estimator, data=str(data), out=str(out), epochs=epochs, batch=batch, lr=float(lr),
                      patience=patience, seed=seed, max_games=max_games, threads=threads, observers=indices,
                      model=model, device=device, sample_every=sample_every)
    if Path(data).resolve() in Path(f"{out}.safetensors").resolve().parents:
        raise ValueError(f"--out {out} is inside the data folder {data}: the checkpoint would change the data set; "
                         "write it elsewhere")
    return train(cfg, progress=progress)


def format_training(info: dict, out: str | os.PathLike[str]) -> str:
    """One line: what was written and how the training went (best validation error [m], speed)."""
    return (f"saved {out}.safetensors (+ .json, .log.csv): best validation error {info['best_val_error_m']:.2f} m "
            f"after {info['epochs_run']} epochs, {info['samples_per_s']:.0f} samples/s, {info['wall_s']:.0f} s")
