"""Checkpoints: ``NAME.safetensors`` (weights) + ``NAME.json`` (model config, training info).

Both are written atomically; loading checks both and names the problem (missing, corrupt or
truncated file, a config that does not match the weights).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import torch

from ss2d_env.io.atomic import atomic_write_bytes, atomic_write_text

from .models import ModelConfig, build_model

__all__ = ["save_checkpoint", "load_checkpoint", "checkpoint_paths", "resolve_checkpoint", "shipped_checkpoints",
           "FORMAT", "VERSION", "PRETRAINED", "PRETRAINED_DIR"]

FORMAT = "ss2d-vision estimator"
VERSION = 1  # checkpoints written before versions were recorded carry none and read as 1


PRETRAINED = "pretrained"  # the checkpoint name (and --checkpoint-dir) of the shipped, simulation-only ones
PRETRAINED_DIR = Path(__file__).parent / "pretrained"  # NAME.safetensors + NAME.json + provenance.json


def shipped_checkpoints() -> list[str]:
    """The learned estimators with a shipped pretrained checkpoint."""
    return sorted(p.stem for p in PRETRAINED_DIR.glob("*.safetensors") if p.with_suffix(".json").exists())


def resolve_checkpoint(path, kind: str):
    """``"pretrained"`` -> the shipped checkpoint of ``kind`` (ValueError if none ships); any other path as given.

    ``"pretrained"`` always means the shipped set; a folder of that name is ``./pretrained``.
    """
    if str(path) not in (PRETRAINED, f"{PRETRAINED}/{kind}"):
        return path
    if kind not in shipped_checkpoints():
        raise ValueError(f"no pretrained {kind!r} checkpoint ships with this package (shipped: "
                         f"{', '.join(shipped_checkpoints()) or 'none'}); train one with `ss2d train`")
    return PRETRAINED_DIR / kind


def checkpoint_paths(path: str | os.PathLike[str]) -> tuple[Path, Path]:
    """(weights, config) paths of a checkpoint given as ``NAME``, ``NAME.safetensors`` or ``NAME.json``."""
    p = Path(path)
    if p.suffix in (".safetensors", ".json"):
        p = p.with_suffix("")
    return p.with_suffix(".safetensors"), p.with_suffix(".json")


def save_checkpoint(path, model: torch.nn.Module, cfg: ModelConfig, info: dict | None = None) -> Path:
    """Write weights and config (strict JSON); return the weights path. NaN/inf weights are refused."""
    from safetensors.torch import save

    weights, config = checkpoint_paths(path)
    state = {k: v.detach().contiguous().cpu() for k, v in model.state_dict().items()}
    _check_finite(state, weights)
    text = json.dumps({"format": FORMAT, "version": VERSION, "model": cfg.to_dict(), "info": info or {}}, indent=1,
                      allow_nan=False, default=str)
    atomic_write_bytes(weights, save(state))
    atomic_write_text(config, text)
    return weights


def load_checkpoint(path) -> tuple[torch.nn.Module, ModelConfig, dict]:
    """Load (model in eval mode, config, info); clear errors for bad files."""
    from safetensors import SafetensorError
    from safetensors.torch import load

    weights, config = checkpoint_paths(path)
    for f in (weights, config):
        if not f.exists():
            raise FileNotFoundError(f"checkpoint file not found: {f}")
    try:
        meta = json.loads(config.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"{config}: corrupt checkpoint config ({exc})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        fmt = meta.get("format") if isinstance(meta, dict) else None
        raise ValueError(f"{config}: unknown checkpoint format {fmt!r} (expected {FORMAT!r})")
    if meta.get("version", 1) != VERSION:
        raise ValueError(f"{config}: unsupported checkpoint version {meta.get('version')!r} "
                         f"(this package reads version {VERSION})")
    try:
        cfg = ModelConfig.from_dict(meta["model"])
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{config}: {exc}") from None
    try:
        state = load(weights.read_bytes())
    except (SafetensorError, ValueError, OSError) as exc:
        raise ValueError(f"{weights}: corrupt or truncated checkpoint ({exc})") from None
    _check_finite(state, weights)
    model = build_model(cfg)
    try:
        model.load_state_dict(state, strict=True)
    except RuntimeError as exc:
        raise ValueError(f"{weights}: weights do not match the config in {config.name} ({exc})") from None
    model.eval()
    return model, cfg, meta.get("info", {})


def _check_finite(state: dict, path) -> None:
    """Raise ``ValueError`` naming the file and the first tensor holding NaN or inf values."""
    for k, v in state.items():
        if v.is_floating_point() and not torch.isfinite(v).all():
            raise ValueError(f"{path}: tensor {k} holds NaN or inf values (a diverged training?)")
