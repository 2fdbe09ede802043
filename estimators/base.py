"""Estimator protocol and registry (DESIGN.md section 7).

An estimator turns one observer's per-cycle observation into believed global positions of
all 23 objects (ball, left_1..11, right_1..11) in metres, global rcssserver frame.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

__all__ = ["Observation", "WorldEstimate", "Estimator", "REGISTRY", "make_estimator", "register"]


@dataclass
class Observation:
    """One observer's tracker slots for one cycle (arrays over the 23 objects).

    ``pos`` (23, 2) [m] and ``vel`` (23, 2) [m/cycle] are the last seen values (NaN where never
    seen), ``body`` (23,) [rad]; counts are cycles since the information was refreshed.
    """

    cycle: int
    observer: int  # object index of the observer (1..22)
    pos: np.ndarray
    vel: np.ndarray
    body: np.ndarray
    pos_count: np.ndarray
    vel_count: np.ndarray
    body_count: np.ndarray
    seen: np.ndarray  # (23,) bool, seen in this cycle
    ident: np.ndarray  # (23,) bool, identity confirmed by the last sighting
    saw: bool = False  # the observer received a see this cycle
    view_width: int = 1  # 0 narrow, 1 normal, 2 wide (in force for that see)
    face: float = 0.0  # observer head direction (body + neck) [rad], global
    dist_error: np.ndarray | None = None  # (23,) half-width of the last distance interval [m]

    @property
    def self_pos(self) -> np.ndarray:
        """The observer's own position (its slot) [m]."""
        return self.pos[self.observer]

    @classmethod
    def from_arrays(cls, cycle: int, observer: int, pos, vel, body, counts, seen, ident, *, saw=False,
                    view_width=1, face=0.0, dist_error=None) -> Observation:
        """From tracker rows (``counts`` = (4, 23): pos, seen_pos, vel, body counts).

        Never-seen slots (pos_count = 1000) get NaN positions and velocities.
        """
        known = counts[0] < 1000
        pos = np.where(known[:, None], pos, np.nan)
        vel = np.where((counts[2] < 1000)[:, None], vel, np.nan)
        return cls(cycle, observer, pos, vel, np.asarray(body, float), counts[0].copy(), counts[2].copy(),
                   counts[3].copy(), np.asarray(seen, bool), np.asarray(ident, bool), bool(saw), int(view_width),
                   float(face), dist_error)


@dataclass
class WorldEstimate:
    """Believed positions (23, 2) [m], velocities (23, 2) [m/cycle] and 1-sigma error (23,) [m]."""

    pos: np.ndarray
    vel: np.ndarray
    error: np.ndarray


@runtime_checkable
class Estimator(Protocol):
    """Per-observer estimator: ``reset`` once per game, ``update`` every cycle, then ``predict``."""

    def reset(self, *, params: Any, seed: int | None = None) -> None:
        """Forget the previous game; ``params`` are the ServerParams of the new one."""

    def update(self, obs: Observation) -> None:
        """Take this cycle's observation (call once per cycle, with or without a see)."""

    def predict(self) -> WorldEstimate:
        """Believed state of the 23 objects now."""


REGISTRY: dict[str, str] = {
    "last_seen": "estimators.last_seen:LastSeen",
    "helios": "estimators.helios:Helios",
    "kalman": "estimators.kalman:Kalman",
    "dnn": "estimators.learned.dnn:DNNEstimator",
    "lstm": "estimators.learned.lstm:LSTMEstimator",
    "joint": "estimators.learned.joint:JointEstimator",
}


def register(name: str, target: str) -> None:
    """Register ``name -> "module:Class"`` (idempotent for the same target)."""
    if name in REGISTRY and REGISTRY[name] != target:
        raise ValueError(f"estimator {name!r} is already registered as {REGISTRY[name]!r}")
    REGISTRY[name] = target


def _load(target: str) -> type:
    module, _, attr = target.partition(":")
    if not attr:
        raise ValueError(f"estimator target must look like 'module:Class', got {target!r}")
    return getattr(importlib.import_module(module), attr)


def make_estimator(name: str | type, **kwargs: Any) -> Estimator:
    """Build an estimator from a registered name, a ``"module:Class"`` string or a class."""
    if isinstance(name, type):
        return name(**kwargs)
    if name in REGISTRY:
        return _load(REGISTRY[name])(**kwargs)
    if ":" in name:
        return _load(name)(**kwargs)
    raise ValueError(f"unknown estimator {name!r}; known: {sorted(REGISTRY)}")
