"""Estimator protocol and registry (DESIGN.md section 7).

An estimator turns one observer's per-cycle observation into believed global positions of
all 23 objects (ball, left_1..11, right_1..11) in metres, global rcssserver frame.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ss2d_env.core.constants import COUNT_MAX

__all__ = ["Observation", "WorldEstimate", "Estimator", "EstimatorEntry", "REGISTRY", "ENTRY_POINT_GROUP",
           "make_estimator", "register", "known_estimators", "learned_estimators", "online_estimators",
           "check_online_estimator", "check_estimators", "checked_estimate", "trainable_estimators",
           "estimator_with_checkpoints", "load_target", "COUNT_MAX"]


@dataclass
class Observation:
    """One observer's tracker slots for one cycle (arrays over the 23 objects).

    ``pos`` (23, 2) [m] and ``vel`` (23, 2) [m/cycle] are the last seen values (NaN where never
    seen), ``body`` (23,) [rad]; counts are cycles since the information was refreshed.

    Hearing (optional; None where the caller feeds none): ``heard_pos`` (23, 2) [m] global, a
    position heard from a teammate's say this cycle, NaN where nothing was heard; ``heard_vel``
    (23, 2) [m/cycle] global, NaN where the message had no velocity (only ball items carry one);
    ``heard_count`` (23,) cycles since the object was last heard of, capped at COUNT_MAX;
    ``heard_from`` (23,) object index (1..22) of the speaker of this cycle's heard position, -1
    where none; ``heard_pass``: the heard ball came with a pass. The tracker hears the players
    as librcsc does (``Tracker.hear``: a heard player position replaces a slot last seen 2+
    cycles ago and sets its ``pos_count`` to 1); the ball's heard rule, and any other use of the
    heard fields, is the estimators' own (``estimators.helios``: librcsc's).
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
    heard_pos: np.ndarray | None = None  # (23, 2) [m] heard this cycle, NaN elsewhere
    heard_vel: np.ndarray | None = None  # (23, 2) [m/cycle] heard this cycle, NaN elsewhere
    heard_count: np.ndarray | None = None  # (23,) [cycles] since last heard, capped at COUNT_MAX
    heard_from: np.ndarray | None = None  # (23,) speaker object index of this cycle's heard position, -1 none
    heard_pass: bool = False  # this cycle's heard ball came in a pass message (librcsc's pass rule)

    @property
    def self_pos(self) -> np.ndarray:
        """The observer's own position (its slot) [m]."""
        return self.pos[self.observer]

    @classmethod
    def from_arrays(cls, cycle: int, observer: int, pos, vel, body, counts, seen, ident, *, saw=False,
                    view_width=1, face=0.0, dist_error=None, heard=None) -> Observation:
        """From tracker rows (``counts`` = (4, 23): pos, seen_pos, vel, body counts).

        Never-seen slots (pos_count = COUNT_MAX) get NaN positions and velocities. ``heard`` is
        ``(heard_pos, heard_vel, heard_count, heard_from, heard_pass)`` (see the class docstring) or None.
        """
        known = counts[0] < COUNT_MAX
        pos = np.where(known[:, None], pos, np.nan)
        vel = np.where((counts[2] < COUNT_MAX)[:, None], vel, np.nan)
        return cls(cycle, observer, pos, vel, np.asarray(body, float), counts[0].copy(), counts[2].copy(),
                   counts[3].copy(), np.asarray(seen, bool), np.asarray(ident, bool), bool(saw), int(view_width),
                   float(face), dist_error, *(heard if heard is not None else (None,) * 4 + (False,)))

    @classmethod
    def from_match(cls, match, agent: int) -> Observation:
        """The observation of object ``agent`` (1..22) in a running ``ss2d_env.core.match.Match`` now."""
        tr, row = match.tracker, agent - 1
        heard = None
        if getattr(getattr(match, "config", None), "communication", False):
            au = match.audio
            heard = (au.heard_pos[agent].copy(), au.heard_vel[agent].copy(), au.heard_count[agent].copy(),
                     au.heard_from[agent].copy(), False)
        # copies: the match's arrays change in place on the next step
        return cls.from_arrays(match.cycle, agent, tr.pos[row].copy(), tr.vel[row].copy(), tr.body[row].copy(),
                               tr.counts[:, row].copy(), tr.seen[row].copy(), tr.ident[row].copy(),
                               saw=bool(match.saw[agent]), view_width=int(match.view_width[agent]),
                               face=float(match.field.body[agent] + match.field.neck[agent]),
                               dist_error=tr.dist_error[row].copy(), heard=heard)


@dataclass
class WorldEstimate:
    """Believed positions (23, 2) [m], velocities (23, 2) [m/cycle] and 1-sigma error (23,) [m].

    An object the observer knows nothing of (never seen) is missing: NaN position and velocity,
    error ``inf``.
    """

    pos: np.ndarray
    vel: np.ndarray
    error: np.ndarray


def checked_estimate(estimator, name: str | None = None) -> WorldEstimate:
    """``estimator.predict()``, its shapes checked: one ``ValueError`` naming the estimator and the shapes.

    Library code calls this rather than ``predict()`` so that a plug-in returning, say, a (22, 2)
    array is told what it returned and what is expected, not a numpy broadcast error.
    """
    who = name or type(estimator).__name__
    est = estimator.predict()
    pos = getattr(est, "pos", None)
    if pos is None:
        raise ValueError(f"estimator {who!r}: predict() must return a WorldEstimate (pos, vel, error), "
                         f"got {type(est).__name__}")
    for field_name in ("pos", "vel"):
        shape = np.shape(getattr(est, field_name, None))
        if shape != (23, 2):
            raise ValueError(f"estimator {who!r}: predict().{field_name} has shape {shape}, expected (23, 2) "
                             "(ball, left_1..left_11, right_1..right_11; world frame, metres)")
    return est


@runtime_checkable
class Estimator(Protocol):
    """Per-observer estimator: ``reset`` once per game, ``update`` every cycle, then ``predict``."""

    def reset(self, *, params: Any, seed: int | None = None) -> None:
        """Forget the previous game; ``params`` are the ServerParams of the new one."""

    def update(self, obs: Observation) -> None:
        """Take this cycle's observation (call once per cycle, with or without a see)."""

    def predict(self) -> WorldEstimate:
        """Believed state of the 23 objects now."""


@dataclass(frozen=True)
class EstimatorEntry:
    """A registered estimator: where its class lives and whether it needs a trained checkpoint."""

    target: str  # "module:Class"
    needs_checkpoint: bool = False  # learned estimators: make_estimator(name, checkpoint=PATH)
    wraps: str | None = None  # runs another learned estimator's checkpoint (not trained itself): its name


ENTRY_POINT_GROUP = "ss2d_vision.estimators"  # third parties: name = "package.module:Class"

REGISTRY: dict[str, EstimatorEntry] = {
    "last_seen": EstimatorEntry("estimators.last_seen:LastSeen"),
    "helios": EstimatorEntry("estimators.helios:Helios"),
    "kalman": EstimatorEntry("estimators.kalman:Kalman"),
    "cyrus2024": EstimatorEntry("estimators.cyrus2024:Cyrus2024"),
    "dnn": EstimatorEntry("estimators.learned.dnn:DNNEstimator", needs_checkpoint=True),
    "lstm": EstimatorEntry("estimators.learned.lstm:LSTMEstimator", needs_checkpoint=True),
    "joint": EstimatorEntry("estimators.learned.joint:JointEstimator", needs_checkpoint=True),
    # the dnn adapted during the game from re-sightings (estimators/learned/online.py): the dnn's checkpoint
    "dnn_online": EstimatorEntry("estimators.learned.online:OnlineDNNEstimator", needs_checkpoint=True, wraps="dnn"),
}
_entry_points_loaded = False


def register(name: str, target: str, *, needs_checkpoint: bool = False) -> None:
    """Register ``name -> "module:Class"`` (idempotent for the same target).

    Third-party packages can instead declare an entry point in the group
    ``ss2d_vision.estimators`` (``name = "package.module:Class"``; a class attribute
    ``needs_checkpoint = True`` marks a learned one); they are found on first use.
    """
    if not isinstance(name, str) or not name or ":" in name:
        raise ValueError(f"estimator name must be a non-empty string without ':', got {name!r}")
    entry = EstimatorEntry(target, bool(needs_checkpoint))
    if name in REGISTRY and REGISTRY[name] != entry:
        raise ValueError(f"estimator {name!r} is already registered as {REGISTRY[name].target!r}")
    REGISTRY[name] = entry


def _load_entry_points() -> None:
    global _entry_points_loaded
    if _entry_points_loaded:
        return
    _entry_points_loaded = True
    from importlib.metadata import entry_points

    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name not in REGISTRY:
            cls = ep.load()
            register(ep.name, ep.value, needs_checkpoint=bool(getattr(cls, "needs_checkpoint", False)))


def known_estimators() -> list[str]:
    """All registered names (built-in and entry points), sorted."""
    _load_entry_points()
    return sorted(REGISTRY)


def learned_estimators() -> tuple[str, ...]:
    """The registered estimators that need a trained checkpoint (``dnn``, ``lstm``, ``joint`` ...)."""
    _load_entry_points()
    return tuple(n for n, e in REGISTRY.items() if e.needs_checkpoint)


def trainable_estimators() -> tuple[str, ...]:
    """The learned estimators ``ss2d train`` trains (``dnn``, ``lstm``, ``joint``), not wrappers (``dnn_online``)."""
    _load_entry_points()
    return tuple(n for n, e in REGISTRY.items() if e.needs_checkpoint and e.wraps is None)


def online_estimators() -> tuple[str, ...]:
    """The registered estimators that run without a checkpoint (``last_seen``, ``helios``, ``kalman`` ...)."""
    _load_entry_points()
    return tuple(n for n, e in REGISTRY.items() if not e.needs_checkpoint)


def check_online_estimator(name: str, what: str = "estimator") -> None:
    """Raise ``ValueError`` naming ``what`` unless ``name`` runs without a checkpoint.

    ``name`` is a registered name (built-in, ``register()``-ed in this process or an entry point)
    or a ``"module:Class"`` target whose class does not set ``needs_checkpoint = True``.
    """
    if isinstance(name, str) and ":" in name:
        cls = load_target(name)
        if getattr(cls, "needs_checkpoint", False):
            raise ValueError(f"{what}: {name!r} needs a trained checkpoint; here only estimators without one "
                             f"run ({', '.join(online_estimators())} or module:Class)")
        return
    if name not in online_estimators():
        hint = ""
        if isinstance(name, str) and name in REGISTRY:
            hint = " (it needs a trained checkpoint)"
        elif isinstance(name, str):
            hint = (" (register() is per process: in subprocess envs and other processes name a plug-in "
                    "'module:Class' or declare an entry point)")
        raise ValueError(f"{what} must be one of {', '.join(online_estimators())} or module:Class (no checkpoint "
                         f"needed), got {name!r}{hint}")


def load_target(target: str) -> type:
    """The class of a ``"module:Class"`` target; one ``ValueError`` line if it cannot be imported."""
    module, _, attr = str(target).partition(":")
    if not module or not attr:
        raise ValueError(f"estimator target must look like 'module:Class', got {target!r}")
    try:
        mod = importlib.import_module(module)
    except ImportError as exc:
        raise ValueError(f"estimator {target!r}: cannot import module {module!r} ({exc}); make it importable: "
                         "pip install -e your package, or run with PYTHONPATH=<the folder that holds it>") from None
    try:
        return getattr(mod, attr)
    except AttributeError:
        raise ValueError(f"estimator {target!r}: module {module!r} has no attribute {attr!r}") from None


def make_estimator(name: str | type, **kwargs: Any) -> Estimator:
    """Build an estimator from a registered name, a ``"module:Class"`` string or a class."""
    if isinstance(name, type):
        return name(**kwargs)
    _load_entry_points()
    if name in REGISTRY:
        return load_target(REGISTRY[name].target)(**kwargs)
    if isinstance(name, str) and ":" in name:
        return load_target(name)(**kwargs)
    raise ValueError(f"unknown estimator {name!r}; known: {', '.join(sorted(REGISTRY))} or module:Class "
                     "(register() is per process: in subprocesses name a plug-in 'module:Class')")


def check_estimators(names, checkpoint_dir: str | None = None) -> dict[str, Estimator]:
    """Build every named estimator now (its checkpoint loaded and checked): {name: estimator}.

    Commands call it before their first frame, so that a missing or bad checkpoint is one error
    at once, not after minutes of work.
    """
    return {n: estimator_with_checkpoints(n, checkpoint_dir) for n in names}


def estimator_with_checkpoints(name: str, checkpoint_dir: str | None = None) -> Estimator:
    """``make_estimator(name)``, with ``checkpoint=checkpoint_dir/name`` for the learned ones.

    Raises ``ValueError`` naming the estimator if it needs a checkpoint and no folder is given.
    """
    import os

    if name in learned_estimators():
        if not checkpoint_dir:
            raise ValueError(f"estimator {name!r} needs --checkpoint-dir with {name}.safetensors "
                             "(or --checkpoint-dir pretrained: the shipped ones)")
        if str(checkpoint_dir) == "pretrained":  # the shipped checkpoints (estimators/learned/pretrained)
            return make_estimator(name, checkpoint="pretrained")
        return make_estimator(name, checkpoint=os.path.join(checkpoint_dir, name))
    return make_estimator(name)
