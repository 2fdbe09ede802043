"""Torch networks of the learned estimators (inputs/targets: :mod:`.features`).

All three predict the 23 objects' positions in the observer's own frame, normalised by the half
pitch, as a correction added to the last seen position (``residual``) or directly (the paper).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields

import torch
from torch import nn

from .features import N_FEATURES, SCALE

__all__ = ["ModelConfig", "DNN", "LSTMNet", "JointNet", "build_model", "PAPER_SIZES", "MODEL_KINDS"]


@dataclass
class ModelConfig:
    """Architecture of a learned estimator (saved beside its weights as JSON)."""

    kind: str  # "dnn", "lstm" or "joint"
    hidden: list = field(default_factory=lambda: [256, 128, 64])  # dnn: MLP widths
    lstm_hidden: int = 128  # lstm: LSTM width
    dense: int = 64  # lstm: Dense width after the LSTM
    d_model: int = 64  # joint: token width
    heads: int = 4  # joint
    layers: int = 2  # joint
    window: int = 5  # joint: cycles of history per token (CYRUS's LSTM window)
    residual: bool = True  # predict a correction to the last seen position
    # bound the correction by what the object can have moved since its slot was refreshed: at most
    # reach_m0 + reach_per_cycle * pos_count metres per axis (tanh-squashed), so that a fresh sighting
    # is kept (the network cannot move a player seen this cycle by more than reach_m0)
    reach: bool = False
    reach_m0: float = 2.0  # [m] the sighting's own error (quantised distance, rounded direction, hearing)
    reach_per_cycle: float = 1.2  # [m/cycle] ~ player_speed_max x (1 + player_rand), rounded up

    def __post_init__(self) -> None:
        if self.kind not in MODEL_KINDS:
            raise ValueError(f"model kind must be one of {', '.join(MODEL_KINDS)}, got {self.kind!r}")
        if not isinstance(self.hidden, (list, tuple)) or not all(_positive_int(h) for h in self.hidden):
            raise ValueError(f"model key 'hidden' must be a list of integers >= 1, got {self.hidden!r}")
        for key in ("lstm_hidden", "dense", "d_model", "heads", "layers", "window"):
            if not _positive_int(getattr(self, key)):
                raise ValueError(f"model key {key!r} must be an integer >= 1, got {getattr(self, key)!r}")
        for key in ("residual", "reach"):
            if not isinstance(getattr(self, key), bool):
                raise ValueError(f"model key {key!r} must be true or false, got {getattr(self, key)!r}")
        for key in ("reach_m0", "reach_per_cycle"):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ValueError(f"model key {key!r} must be a finite number > 0, got {v!r}")
            setattr(self, key, float(v))
        if self.reach and not self.residual:
            raise ValueError("model key 'reach' needs 'residual': true (it bounds the correction)")
        if self.d_model % self.heads:
            raise ValueError(f"model key 'd_model' ({self.d_model}) must be a multiple of 'heads' ({self.heads})")
        self.hidden = list(self.hidden)

    @classmethod
    def from_dict(cls, d, kind: str | None = None) -> ModelConfig:
        """From a mapping (a checkpoint's or ``--model-config``'s); ValueError naming an unknown key."""
        if not isinstance(d, dict):
            raise ValueError(f"model config must be a JSON object, got {type(d).__name__}")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise ValueError(f"unknown model key(s) {unknown}; known: {sorted(known - {'kind'})}")
        if kind is not None:
            if d.get("kind", kind) != kind:
                raise ValueError(f"model key 'kind' is {d['kind']!r}, the estimator is {kind!r}")
            d = {**d, "kind": kind}
        return cls(**d)

    def to_dict(self) -> dict:
        """JSON-ready."""
        return asdict(self)


def _positive_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= 1


# the CYRUS 2023 sizes (DESIGN.md section 7): use as --config overrides for paper-size runs
PAPER_SIZES = {
    "dnn": {"hidden": [512, 256, 128, 64, 32], "residual": False},
    "lstm": {"lstm_hidden": 512, "dense": 256, "residual": False},
}


def _base(x: torch.Tensor) -> torch.Tensor:
    return x[..., 0:2]


_SCALE = torch.tensor(SCALE, dtype=torch.float32)


def _correct(x: torch.Tensor, out: torch.Tensor, cfg: ModelConfig) -> torch.Tensor:
    """The prediction from the network's raw output ``out`` (..., 23, 2) and the inputs ``x`` (..., 23, 8).

    Not residual: ``out`` itself. Residual: the slot's position plus ``out``. With ``reach``, the
    correction is ``tanh(out)`` times the reach ``reach_m0 + reach_per_cycle * pos_count`` [m] per axis
    (pos_count = 30 x the count feature; normalised by the half pitch): a sighting of this cycle moves
    by at most ``reach_m0``.
    """
    if not cfg.residual:
        return out
    if not cfg.reach:
        return out + _base(x)
    reach_m = cfg.reach_m0 + cfg.reach_per_cycle * 30.0 * x[..., 2:3]  # [m]
    return _base(x) + torch.tanh(out) * reach_m / _SCALE.to(x.device)


class DNN(nn.Module):
    """MLP over the 23 x 8 inputs of one cycle -> 23 x 2 positions."""

    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__()
        dims = [23 * N_FEATURES, *cfg.hidden]
        layers: list[nn.Module] = []
        for a, b in zip(dims[:-1], dims[1:]):
            layers += [nn.Linear(a, b), nn.ReLU()]
        layers.append(nn.Linear(dims[-1], 23 * 2))
        self.net = nn.Sequential(*layers)
        self.cfg = cfg

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """(B, 23, 8) -> (B, 23, 2)."""
        out = self.net(x.flatten(-2)).view(*x.shape[:-2], 23, 2)
        return _correct(x, out, self.cfg)


class LSTMNet(nn.Module):
    """LSTM over cycles (stateful: one step per cycle at run time) -> Dense -> 23 x 2."""

    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__()
        self.lstm = nn.LSTM(23 * N_FEATURES, cfg.lstm_hidden, batch_first=True)
        self.head = nn.Sequential(nn.Linear(cfg.lstm_hidden, cfg.dense), nn.ReLU(), nn.Linear(cfg.dense, 46))
        self.cfg = cfg

    def forward(self, x: torch.Tensor, state=None):
        """(B, T, 23, 8) -> ((B, T, 23, 2), state)."""
        h, state = self.lstm(x.flatten(-2), state)
        out = self.head(h).view(*x.shape[:-2], 23, 2)
        return _correct(x, out, self.cfg), state


class JointNet(nn.Module):
    """A small set transformer over the 23 slots, each token = its last ``window`` cycles.

    Attention lets an unseen player's estimate use the teammates', the ball's and the
    formation's structure (the slot identity is a learned embedding).
    """

    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__()
        self.window = cfg.window
        self.inp = nn.Linear(cfg.window * N_FEATURES, cfg.d_model)
        self.ident = nn.Parameter(torch.zeros(23, cfg.d_model))
        layer = nn.TransformerEncoderLayer(cfg.d_model, cfg.heads, dim_feedforward=2 * cfg.d_model, dropout=0.0,
                                           batch_first=True)
        self.encoder = nn.TransformerEncoder(layer, cfg.layers, enable_nested_tensor=False)
        self.out = nn.Linear(cfg.d_model, 2)
        self.cfg = cfg

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """(B, W, 23, 8), oldest cycle first -> (B, 23, 2)."""
        tokens = x.permute(0, 2, 1, 3).flatten(-2)  # (B, 23, W*8), oldest first
        h = self.encoder(self.inp(tokens) + self.ident)
        return _correct(x[:, -1], self.out(h), self.cfg)


def build_model(cfg: ModelConfig) -> nn.Module:
    """The network of ``cfg.kind``."""
    if cfg.kind not in MODEL_KINDS:
        raise ValueError(f"unknown learned model {cfg.kind!r}; known: {', '.join(MODEL_KINDS)}")
    return MODEL_KINDS[cfg.kind](cfg)


MODEL_KINDS = {"dnn": DNN, "lstm": LSTMNet, "joint": JointNet}  # the trainable networks, by estimator name
