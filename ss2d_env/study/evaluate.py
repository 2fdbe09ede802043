"""Run estimators over recorded games and collect their errors (the benchmark's engine).

For every play_on cycle, every chosen observer and every target object that the observer has
seen at least once, the error is the Euclidean distance [m] between the estimate and the truth,
kept with the target's ``pos_count`` and its true distance [m] from the observer to the target
(both true positions, global frame). All estimators are scored on exactly the same rows.

A missing estimate (NaN) on a scored row is scored as a guess at the centre spot (0, 0) and
counted in ``ErrorRows.missing``; an infinite estimate gives an infinite error, which the
benchmark reports (``ss2d_env.study.accuracy``) instead of averaging it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from estimators.base import Estimator, Observation, checked_estimate
from ss2d_env.core.constants import COUNT_MAX
from ss2d_env.core.referee import PLAY_MODES
from ss2d_env.io.episodes import Episode, replay_observations

__all__ = ["position_errors", "missing_rows", "ErrorRows", "observations", "evaluate_episode"]

_PLAY_ON = PLAY_MODES.index("play_on")


@dataclass
class ErrorRows:
    """Columns of scored rows: target, observer, pos_count, distance [m], errors per estimator [m]."""

    target: list = field(default_factory=list)
    observer: list = field(default_factory=list)
    pos_count: list = field(default_factory=list)
    distance: list = field(default_factory=list)
    game: list = field(default_factory=list)
    errors: dict = field(default_factory=dict)
    seconds: dict = field(default_factory=dict)  # total update+predict time per estimator [s]
    missing: dict = field(default_factory=dict)  # rows scored as a centre-spot guess (NaN estimate) per estimator
    steps: int = 0  # observer-cycles run

    def arrays(self) -> dict:
        """Everything as numpy arrays."""
        out = {k: np.concatenate(getattr(self, k)) if getattr(self, k) else np.zeros(0)
               for k in ("target", "observer", "pos_count", "distance", "game")}
        out["errors"] = {k: np.concatenate(v) for k, v in self.errors.items()}
        return out


def position_errors(pred: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Euclidean errors [m] of estimated positions (n, 2) against the truth (n, 2).

    A missing estimate (NaN: the estimator knows nothing of an object the observer has seen)
    is scored as a guess at the centre spot (0, 0), so that it costs what knowing nothing costs.
    An infinite estimate gives an infinite error (reported by the benchmark, never averaged).
    """
    pred = np.asarray(pred, dtype=float)
    return np.hypot(*(np.where(np.isnan(pred), 0.0, pred) - truth).T)


def missing_rows(pred: np.ndarray) -> int:
    """How many estimated positions (n, 2) are missing (NaN), i.e. scored as a centre-spot guess."""
    return int(np.isnan(np.asarray(pred, dtype=float)).any(axis=-1).sum())


def observations(episode: Episode, observer: int, rep: dict | None = None, k: int = 0):
    """Yield (cycle, Observation) of one observer over a recorded game."""
    a = episode.arrays
    if rep is None:
        rep = replay_observations(episode, [observer])
        k = 0
    for t in range(len(a["pos"])):
        heard = None
        if "heard_pos" in rep:
            heard = (rep["heard_pos"][t, k], rep["heard_vel"][t, k], rep["heard_count"][t, k],
                     rep["heard_from"][t, k], False)
        yield t, Observation.from_arrays(
            t, observer, rep["pos"][t, k], rep["vel"][t, k], rep["body"][t, k], rep["counts"][t, :, k],
            rep["seen"][t, k], rep["ident"][t, k], saw=bool(a["saw"][t, observer]),
            view_width=int(a["view_width"][t, observer]),
            face=float(a["body"][t, observer] + a["neck"][t, observer]), dist_error=rep["dist_error"][t, k],
            heard=heard)


def evaluate_episode(episode: Episode, estimators: dict[str, Estimator], observers: list[int],
                     rows: ErrorRows | None = None, game: int = 0) -> ErrorRows:
    """Score ``estimators`` (fresh per observer via ``reset``) on one recorded game."""
    rows = rows or ErrorRows()
    a = episode.arrays
    rep = replay_observations(episode, observers)
    params = episode.params
    truth = a["pos"]
    for k, obs_index in enumerate(observers):
        for est in estimators.values():
            est.reset(params=params)
        errs = {name: [] for name in estimators}
        keep_t, keep_j = [], []
        for t, obs in observations(episode, obs_index, rep, k):
            preds = {}
            for name, est in estimators.items():
                t0 = time.perf_counter()
                est.update(obs)
                preds[name] = checked_estimate(est, name).pos
                rows.seconds[name] = rows.seconds.get(name, 0.0) + time.perf_counter() - t0
            rows.steps += 1
            if a["play_mode"][t] != _PLAY_ON:
                continue
            sel = obs.pos_count < COUNT_MAX
            sel[obs_index] = False
            j = np.nonzero(sel)[0]
            if len(j) == 0:
                continue
            keep_t.append(np.full(len(j), t))
            keep_j.append(j)
            for name in estimators:
                errs[name].append(position_errors(preds[name][j], truth[t, j]))
                rows.missing[name] = rows.missing.get(name, 0) + missing_rows(preds[name][j])
        if not keep_j:
            continue
        tt = np.concatenate(keep_t)
        jj = np.concatenate(keep_j)
        rows.target.append(jj)
        rows.observer.append(np.full(len(jj), obs_index))
        rows.game.append(np.full(len(jj), game))
        rows.pos_count.append(rep["counts"][tt, 0, k, jj])
        rows.distance.append(np.hypot(*(truth[tt, jj] - truth[tt, obs_index]).T))
        for name in estimators:
            rows.errors.setdefault(name, []).append(np.concatenate(errs[name]))
    return rows
