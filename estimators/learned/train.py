"""Training of the learned estimators (``ss2d train``), streaming from episode files.

Games are split into training and validation **by game** (never by row). Each game is replayed
once into (inputs, targets, mask) for the chosen observers and kept in a bounded in-memory
cache (``cache_mb``); beyond it games are replayed again each epoch, so the data set never has to
fit in memory. The loss is the masked MSE of the normalised positions of every object the
observer has seen at least once (its own slot excluded). Early stopping on the validation loss
keeps the best weights; a CSV log, the checkpoint (safetensors + JSON) and the config are written
atomically.
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from ss2d_env.io.atomic import atomic_write_text
from ss2d_env.io.episodes import episode_paths, read_episode, replay_observations
from ss2d_env.io.paths import check_output_file

from ..base import COUNT_MAX
from .checkpoint import checkpoint_paths, save_checkpoint
from .features import SCALE, features_from_replay, own_order, targets_from_truth
from .models import MODEL_KINDS, ModelConfig, build_model

__all__ = ["TrainConfig", "train", "game_tensors", "split_games"]


@dataclass
class TrainConfig:
    """Settings of one training run (saved beside the checkpoint)."""

    estimator: str  # dnn | lstm | joint
    data: str  # folder of episodes (ss2d generate)
    out: str  # checkpoint path prefix
    observers: list = field(default_factory=lambda: list(range(1, 23)))  # object indices 1..22
    val_fraction: float = 0.2  # share of games held out for validation (by game)
    epochs: int = 8
    batch: int = 256
    lr: float = 1e-3
    patience: int = 2  # epochs without validation improvement before stopping
    chunk: int = 32  # lstm: cycles per training sequence (state carried through it)
    burn_in: int = 4  # lstm: first cycles of a chunk not scored
    seed: int = 0
    max_games: int | None = None
    cache_mb: int = 2048
    threads: int | None = None
    sample_every: int = 1  # dnn/joint: train on every n-th cycle (cheaper epochs; lstm uses all)
    device: str = "cpu"  # "cuda" for paper-size runs on a GPU; checkpoints are saved on the CPU
    model: dict = field(default_factory=dict)  # ModelConfig overrides (e.g. PAPER_SIZES)

    def __post_init__(self) -> None:
        if self.estimator not in MODEL_KINDS:
            raise ValueError(f"--estimator must be one of {', '.join(MODEL_KINDS)}, got {self.estimator!r}")
        if not 0.0 < self.val_fraction < 1.0:
            raise ValueError(f"val_fraction must be in (0, 1), got {self.val_fraction}")
        for name in ("epochs", "batch", "chunk", "patience"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if not self.observers or min(self.observers) < 1 or max(self.observers) > 22:
            raise ValueError(f"observers must be object indices 1..22, got {self.observers}")
        if not (isinstance(self.lr, (int, float)) and math.isfinite(self.lr) and self.lr > 0):
            raise ValueError(f"lr must be a finite number > 0, got {self.lr!r}")
        if self.sample_every < 1 or not 0 <= self.burn_in < self.chunk:
            raise ValueError(f"need sample_every >= 1 and 0 <= burn_in < chunk, got {self.sample_every}, "
                             f"{self.burn_in}, {self.chunk}")
        ModelConfig.from_dict(self.model, kind=self.estimator)  # ValueError naming a bad key
        _check_device(self.device)


def _check_device(device) -> None:
    """Raise ValueError for a device string torch does not know or that is not available here."""
    try:
        dev = torch.device(device)
    except (RuntimeError, TypeError, ValueError):
        raise ValueError(f"device must be 'cpu', 'cuda', 'cuda:N' or 'mps', got {device!r}") from None
    if dev.type == "cuda" and not torch.cuda.is_available():
        raise ValueError(f"device {device!r}: CUDA is not available on this machine; use 'cpu'")
    if dev.type == "cuda" and dev.index is not None and dev.index >= torch.cuda.device_count():
        raise ValueError(f"device {device!r}: only {torch.cuda.device_count()} CUDA device(s) here")
    if dev.type == "mps" and not torch.backends.mps.is_available():
        raise ValueError(f"device {device!r}: MPS is not available on this machine; use 'cpu'")
    if dev.type not in ("cpu", "cuda", "mps"):
        raise ValueError(f"device must be 'cpu', 'cuda', 'cuda:N' or 'mps', got {device!r}")


def split_games(paths: list[Path], val_fraction: float, seed: int) -> tuple[list[Path], list[Path]]:
    """Deterministic split by game; at least one game on each side."""
    if len(paths) < 2:
        raise ValueError(f"need at least 2 games to split into training and validation, got {len(paths)}")
    order = np.random.default_rng(seed).permutation(len(paths))
    n_val = min(len(paths) - 1, max(1, int(round(len(paths) * val_fraction))))
    val = sorted(paths[i] for i in order[:n_val])
    return sorted(paths[i] for i in order[n_val:]), val


def game_tensors(path: Path, observers: list[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inputs (T+1, K, 23, 8), targets (T+1, K, 23, 2), mask (T+1, K, 23) of one game."""
    ep = read_episode(path)
    rep = replay_observations(ep, observers)
    xs, ys, ms = [], [], []
    for k, o in enumerate(observers):
        xs.append(features_from_replay(rep["pos"][:, k], rep["vel"][:, k], rep["body"][:, k],
                                       rep["counts"][:, :, k], o))
        ys.append(targets_from_truth(ep.arrays["pos"], o))
        m = rep["counts"][:, 0, k] < COUNT_MAX
        m[:, o] = False
        ms.append(m[:, own_order(o)])
    return np.stack(xs, 1), np.stack(ys, 1), np.stack(ms, 1)


class _Games:
    """Bounded cache of replayed games."""

    def __init__(self, paths, observers, cache_mb):
        self.paths, self.observers = paths, observers
        self.cache: dict[Path, tuple] = {}
        self.limit = cache_mb * 2**20
        self.size = 0

    def get(self, path):
        if path in self.cache:
            return self.cache[path]
        t = game_tensors(path, self.observers)
        nbytes = sum(a.nbytes for a in t)
        if self.size + nbytes <= self.limit:
            self.cache[path] = t
            self.size += nbytes
        return t


def _masked_loss(pred, y, m):
    d = ((pred - y) ** 2).sum(-1)
    return (d * m).sum() / m.sum().clamp(min=1.0)


def _batches(kind, x, y, m, cfg: TrainConfig, mcfg: ModelConfig, rng, shuffle=True):
    """Yield (input, target, mask) tensors of one game for the model kind."""
    t_n, k_n = x.shape[:2]
    if kind == "dnn":
        step = cfg.sample_every if shuffle else 1
        xi, yi, mi = (x[::step].reshape(-1, 23, 8), y[::step].reshape(-1, 23, 2), m[::step].reshape(-1, 23))
        idx = rng.permutation(len(xi)) if shuffle else np.arange(len(xi))
        for s in range(0, len(idx), cfg.batch):
            b = idx[s:s + cfg.batch]
            yield torch.from_numpy(xi[b]), torch.from_numpy(yi[b]), torch.from_numpy(mi[b].astype(np.float32))
    elif kind == "lstm":
        starts = [(k, s) for k in range(k_n) for s in range(0, t_n - cfg.chunk + 1, cfg.chunk)]
        order = rng.permutation(len(starts)) if shuffle else np.arange(len(starts))
        per = max(1, cfg.batch // cfg.chunk)
        for s in range(0, len(order), per):
            sel = [starts[i] for i in order[s:s + per]]
            xb = np.stack([x[a:a + cfg.chunk, k] for k, a in sel])
            yb = np.stack([y[a:a + cfg.chunk, k] for k, a in sel])
            mb = np.stack([m[a:a + cfg.chunk, k] for k, a in sel]).astype(np.float32)
            mb[:, : cfg.burn_in] = 0.0
            yield torch.from_numpy(xb), torch.from_numpy(yb), torch.from_numpy(mb)
    else:
        w = mcfg.window
        step = cfg.sample_every if shuffle else 1
        pairs = np.array([(t, k) for t in range(w - 1, t_n, step) for k in range(k_n)])
        order = rng.permutation(len(pairs)) if shuffle else np.arange(len(pairs))
        for s in range(0, len(order), cfg.batch):
            pt = pairs[order[s:s + cfg.batch]]
            xb = np.stack([x[t - w + 1:t + 1, k] for t, k in pt])
            yield (torch.from_numpy(xb), torch.from_numpy(y[pt[:, 0], pt[:, 1]]),
                   torch.from_numpy(m[pt[:, 0], pt[:, 1]].astype(np.float32)))


def _forward(kind, model, xb):
    if kind == "lstm":
        return model(xb)[0]
    return model(xb)


def train(cfg: TrainConfig, progress: bool = True) -> dict:
    """Train; write the checkpoint, its config and a CSV log; return a summary.

    The output files are checked writable before any training; a run whose loss becomes NaN
    or inf raises ``ValueError`` ("training diverged ...") and writes nothing.
    """
    torch.manual_seed(cfg.seed)
    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    rng = np.random.default_rng(cfg.seed)
    paths = episode_paths(cfg.data)
    out = Path(cfg.out)
    for f in (*checkpoint_paths(out), out.with_suffix(".log.csv"), out.with_suffix(".train.json")):
        check_output_file(f, inputs=paths)
    if cfg.max_games:
        paths = paths[: cfg.max_games]
    tr_paths, va_paths = split_games(paths, cfg.val_fraction, cfg.seed)
    mcfg = ModelConfig.from_dict(cfg.model, kind=cfg.estimator)
    device = torch.device(cfg.device)
    model = build_model(mcfg).to(device)
    opt = torch.optim.Adam(model.parameters(), lr=cfg.lr)
    games = _Games(tr_paths + va_paths, cfg.observers, cfg.cache_mb)
    log_rows = []
    best, best_state, bad_epochs = np.inf, None, 0
    t_start = time.perf_counter()
    samples_total = 0
    for epoch in range(1, cfg.epochs + 1):
        model.train()
        t0 = time.perf_counter()
        tr_loss, n_b, samples = 0.0, 0, 0
        bar = tqdm(rng.permutation(len(tr_paths)), desc=f"epoch {epoch}", unit="game", disable=not progress,
                   leave=False)
        for gi in bar:
            x, y, m = games.get(tr_paths[gi])
            for xb, yb, mb in _batches(cfg.estimator, x, y, m, cfg, mcfg, rng):
                xb, yb, mb = xb.to(device), yb.to(device), mb.to(device)
                loss = _masked_loss(_forward(cfg.estimator, model, xb), yb, mb)
                if not torch.isfinite(loss):
                    raise ValueError(_diverged(epoch, loss.item()))
                opt.zero_grad()
                loss.backward()
                opt.step()
                tr_loss += loss.item()
                n_b += 1
                samples += int(np.prod(xb.shape[:2])) if cfg.estimator == "lstm" else len(xb)
            bar.set_postfix(loss=f"{tr_loss / max(n_b, 1):.5f}")
        dt = time.perf_counter() - t0
        samples_total += samples
        val_loss, val_err = _validate(cfg, mcfg, model, games, va_paths)
        if not (math.isfinite(val_loss) and math.isfinite(val_err)):
            raise ValueError(_diverged(epoch, val_loss, "validation loss"))
        log_rows.append({"epoch": epoch, "train_loss": tr_loss / max(n_b, 1), "val_loss": val_loss,
                         "val_error_m": val_err, "samples_per_s": samples / dt, "seconds": dt})
        if progress:
            print(f"epoch {epoch}: train {log_rows[-1]['train_loss']:.5f}  val {val_loss:.5f}  "
                  f"val error {val_err:.2f} m  {samples / dt:.0f} samples/s")
        if val_loss < best - 1e-7:
            best, bad_epochs = val_loss, 0
            best_state = {k: v.detach().clone() for k, v in model.state_dict().items()}
        else:
            bad_epochs += 1
            if bad_epochs >= cfg.patience:
                break
    model.load_state_dict(best_state)
    model = model.cpu()
    info = {"train_config": asdict(cfg), "train_games": [p.name for p in tr_paths],
            "val_games": [p.name for p in va_paths], "best_val_loss": best,
            "best_val_error_m": min(r["val_error_m"] for r in log_rows), "epochs_run": len(log_rows),
            "samples_per_s": samples_total / max(sum(r["seconds"] for r in log_rows), 1e-9),
            "wall_s": time.perf_counter() - t_start}
    save_checkpoint(out, model, mcfg, info)
    buf = io.StringIO()
    wr = csv.DictWriter(buf, fieldnames=list(log_rows[0]))
    wr.writeheader()
    wr.writerows(log_rows)
    atomic_write_text(out.with_suffix(".log.csv"), buf.getvalue())
    atomic_write_text(out.with_suffix(".train.json"), json.dumps(info, indent=1, default=str, allow_nan=False))
    return info


def _diverged(epoch: int, value: float, what: str = "loss") -> str:
    return f"training diverged at epoch {epoch} ({what} {'NaN' if math.isnan(value) else value}); try a lower --lr"


@torch.no_grad()
def _validate(cfg, mcfg, model, games, va_paths) -> tuple[float, float]:
    model.eval()
    tot, n, err_sum, err_n = 0.0, 0, 0.0, 0.0
    rng = np.random.default_rng(0)
    scale = torch.tensor(SCALE, dtype=torch.float32, device=next(model.parameters()).device)
    for p in va_paths:
        x, y, m = games.get(p)
        for xb, yb, mb in _batches(cfg.estimator, x, y, m, cfg, mcfg, rng, shuffle=False):
            device = next(model.parameters()).device
            xb, yb, mb = xb.to(device), yb.to(device), mb.to(device)
            pred = _forward(cfg.estimator, model, xb)
            tot += float(_masked_loss(pred, yb, mb)) * float(mb.sum())
            n += float(mb.sum())
            e = torch.linalg.norm((pred - yb) * scale, dim=-1)
            err_sum += float((e * mb).sum())
            err_n += float(mb.sum())
    if n == 0:
        raise ValueError(f"the validation games {[p.name for p in va_paths]} hold no scored rows (no object "
                         "seen by the observers); use more or longer games")
    return tot / n, err_sum / err_n
