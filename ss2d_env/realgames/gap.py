"""The domain gap (``ss2d study gap``): the learned estimators' rows on simulated vs real games.

The rows are what ``ss2d train`` trains on (:func:`estimators.learned.train.game_tensors`): for
every cycle and observer, the observer's tracker slots rebuilt by
:func:`~ss2d_env.io.episodes.replay_observations` and turned into inputs by
:func:`~estimators.learned.features.features_from_replay`, and the true positions (targets) of
:func:`~estimators.learned.features.targets_from_truth`, all in the observer's own frame (it
attacks +x; the right team's world is mirrored). An object row counts where the training loss
counts it: the object has been seen (or heard) at least once, the observer's own slot excluded.

Both sides are folders of episodes (``ss2d generate`` for simulated games, ``ss2d generate
--from-rcg`` for real ones) or real game folders in the layout of
``shared/data/helios_games/gameN`` (``raw/game.rcg[.gz]``, usually beside ``truth.npz``), which
are converted in memory exactly as ``--from-rcg`` does (:func:`ss2d_env.io.rcg.rcg_episodes`; the
k-th log of a side gets seed k, as ``--from-rcg`` over the same logs in that order). A folder
holding game folders (``helios_games`` itself) stands for all of them, sorted.

Features, per object group (ball, teammates, opponents) and per unum (1..11 of each team):

* ``x``, ``y`` [m]: the true position (own frame), overall, per ball zone (6 x 4 zones over the
  pitch, of the true ball position in the observer's frame: ``x0..x5`` from the own goal line to
  the opponent's, ``y0..y3`` from y = -34 to +34; balls outside the pitch count in the edge
  zone) and per play-mode group (``play_on``, ``own_set_play``, ``opp_set_play`` and
  ``kick_off_other``: kick-offs, before kick-off, drop ball, time over, and the real modes the
  project does not play, offsides and so on);
* ``pos_count`` [cycles] (clipped at 30 as the inputs), ``known`` (share of all object rows seen
  at least once), ``heard`` (share of rows whose position was last updated by hearing:
  ``pos_count < seen_pos_count``; not available for games replayed without hearing),
  ``vel_known`` (share with a velocity), ``speed`` [m/cycle] (of the tracker's velocity, where
  known), ``body_known`` and ``body_count`` [cycles] (players), ``slot_error`` [m] (the tracker
  slot's distance to the true position);
* ``play_mode`` shares of the (cycle, observer) rows per play-mode group.

Distances are in the feature's units: Wasserstein-1 (the earth mover's distance between the two
samples: the area between their CDFs, as ``scipy.stats.wasserstein_distance``, computed here in
numpy) for continuous and count features, the absolute difference for shares (which is the W1
of two 0/1 samples). A side without rows for a feature has ``null`` mean and distance.
"""

from __future__ import annotations

import io
import json
import math
import os
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from estimators.learned.features import SCALE, features_from_replay, own_order, targets_from_truth
from ss2d_env.core.constants import COUNT_MAX, player_index, player_name
from ss2d_env.core.referee import PLAY_MODES
from ss2d_env.io.atomic import atomic_write_bytes, atomic_write_text
from ss2d_env.io.episodes import Episode, episode_paths, read_episode, replay_observations
from ss2d_env.io.paths import check_output_dir

__all__ = ["DEFAULT_OBSERVERS", "GROUPS", "MODE_GROUPS", "ZONES", "MIN_ROWS", "Rows", "wasserstein1", "ball_zone",
           "zone_name", "mode_group_table", "rows_from_episode", "compare_rows", "gap_report", "format_report",
           "plot_report", "run_gap"]

DEFAULT_OBSERVERS = ("l_5", "l_9", "l_10", "r_5", "r_9")  # the field observers of the real data files
GROUPS = {"ball": (0,), "teammates": tuple(range(1, 12)), "opponents": tuple(range(12, 23))}  # own order
MODE_GROUPS = ("play_on", "own_set_play", "opp_set_play", "kick_off_other")
ZONES = (6, 4)  # ball zones along x (own goal -> opponent goal) and y (-34 -> +34)
COUNT_CLIP = 30  # counts are clipped here, as in the inputs (features.py: librcsc forgets at 30)
MIN_ROWS = 500  # the summary's largest gaps only count features with this many rows on each side
_HALF = (52.5, 34.0)  # [m] half pitch
_SET_PLAYS = ("kick_in_", "corner_kick_", "goal_kick_", "free_kick_")
_RCG_NAMES = ("raw/game.rcg.gz", "raw/game.rcg", "game.rcg.gz", "game.rcg")


# ----------------------------------------------------------------------------------------------
# the rows
# ----------------------------------------------------------------------------------------------

@dataclass
class Rows:
    """The training rows of one side: (cycle, observer) rows x own-order objects.

    Objects in the own order: 0 ball, 1..11 teammates, 12..22 opponents. ``mask`` (R, 23) marks
    the object rows the training loss scores (seen at least once, the observer's own slot
    excluded); ``own`` (R, 23) the own slot; ``hearing`` (R,) the rows of games replayed with
    hearing (``heard`` means nothing elsewhere).
    """

    truth: np.ndarray  # (R, 23, 2) true position, own frame [m]
    mask: np.ndarray  # (R, 23) bool
    own: np.ndarray  # (R, 23) bool
    pos_count: np.ndarray  # (R, 23) clipped at COUNT_CLIP [cycles]
    heard: np.ndarray  # (R, 23) bool: position last updated by hearing
    vel_known: np.ndarray  # (R, 23) bool
    speed: np.ndarray  # (R, 23) of the tracker's velocity [m/cycle]; 0 where unknown
    body_known: np.ndarray  # (R, 23) bool
    body_count: np.ndarray  # (R, 23) clipped at COUNT_CLIP [cycles]
    slot_error: np.ndarray  # (R, 23) |slot - truth| [m]
    zone: np.ndarray  # (R,) ball zone index (ball_zone)
    mode: np.ndarray  # (R,) play-mode group index (MODE_GROUPS)
    hearing: np.ndarray  # (R,) bool
    games: int = 1
    cycles: int = 0  # cycles (T+1 per game) summed over games
    sources: list = field(default_factory=list)

    @classmethod
    def concat(cls, parts: list[Rows]) -> Rows:
        """The rows of several games (or observers) as one side."""
        if not parts:
            raise ValueError("no rows to join")
        names = [f for f in cls.__dataclass_fields__ if f not in ("games", "cycles", "sources")]
        arrays = {n: np.concatenate([getattr(p, n) for p in parts]) for n in names}
        return cls(**arrays, games=sum(p.games for p in parts), cycles=sum(p.cycles for p in parts),
                   sources=[s for p in parts for s in p.sources])

    @property
    def n_rows(self) -> int:
        """The number of (cycle, observer) rows."""
        return len(self.zone)


def wasserstein1(u, v) -> float:
    """The Wasserstein-1 distance between two 1-D samples (``scipy.stats.wasserstein_distance``).

    The area between the two empirical CDFs, in the samples' units. Both must be non-empty.
    """
    u = np.sort(np.asarray(u, dtype=np.float64).ravel())
    v = np.sort(np.asarray(v, dtype=np.float64).ravel())
    if not len(u) or not len(v):
        raise ValueError("wasserstein1 needs two non-empty samples")
    both = np.concatenate([u, v])
    both.sort(kind="mergesort")
    deltas = np.diff(both)
    cu = np.searchsorted(u, both[:-1], side="right") / len(u)
    cv = np.searchsorted(v, both[:-1], side="right") / len(v)
    return float(np.sum(np.abs(cu - cv) * deltas))


def ball_zone(x, y) -> np.ndarray:
    """The zone index ``ix * 4 + iy`` (6 x 4 zones) of own-frame positions; outside the pitch: the edge zone."""
    nx, ny = ZONES
    ix = np.clip(np.floor((np.asarray(x, dtype=np.float64) + _HALF[0]) / (2 * _HALF[0] / nx)), 0, nx - 1)
    iy = np.clip(np.floor((np.asarray(y, dtype=np.float64) + _HALF[1]) / (2 * _HALF[1] / ny)), 0, ny - 1)
    return (ix * ny + iy).astype(np.int8)


def zone_name(index: int) -> str:
    """``x2y1``: zone 2 of 0..5 along x (own goal first), 1 of 0..3 along y (y = -34 first)."""
    return f"x{int(index) // ZONES[1]}y{int(index) % ZONES[1]}"


def mode_group_table(side: str) -> np.ndarray:
    """(len(PLAY_MODES),) play-mode group index of every play mode, for an observer of side ``l`` / ``r``.

    A foul charge (``foul_charge_l``: the left team fouled) is the other side's set play.
    """
    table = np.empty(len(PLAY_MODES), np.int8)
    for i, name in enumerate(PLAY_MODES):
        if name == "play_on":
            table[i] = 0
        elif name.startswith(_SET_PLAYS):
            table[i] = 1 if name[-1] == side else 2
        elif name.startswith("foul_charge_"):
            table[i] = 2 if name[-1] == side else 1
        else:
            table[i] = 3
    return table


def rows_from_episode(episode: Episode, observers, source: str = "") -> Rows:
    """The training rows of one game for ``observers`` (object indices 1..22): tracker slots and truth."""
    observers = [int(o) for o in observers]
    rep = replay_observations(episode, observers)
    hearing = "heard_from" in rep
    modes = episode.arrays["play_mode"].astype(np.int64)
    n = len(modes)
    parts = []
    for k, o in enumerate(observers):
        order = own_order(o)
        f = features_from_replay(rep["pos"][:, k], rep["vel"][:, k], rep["body"][:, k], rep["counts"][:, :, k], o)
        truth = targets_from_truth(episode.arrays["pos"], o).astype(np.float64) * SCALE
        c = rep["counts"][:, :, k][:, :, order]  # (n, 4, 23) own order
        known = c[:, 0] < COUNT_MAX
        own = np.zeros((n, 23), bool)
        own[:, int(np.flatnonzero(order == o)[0])] = True
        slot = f[..., 0:2].astype(np.float64) * SCALE
        parts.append(Rows(
            truth=truth.astype(np.float32), mask=known & ~own, own=own,
            pos_count=np.minimum(c[:, 0], COUNT_CLIP).astype(np.int16),
            heard=known & (c[:, 0] < c[:, 1]) if hearing else np.zeros((n, 23), bool),
            vel_known=c[:, 2] < COUNT_MAX, speed=(np.hypot(f[..., 3], f[..., 4]) * 3.0).astype(np.float32),
            body_known=c[:, 3] < COUNT_MAX, body_count=np.minimum(c[:, 3], COUNT_CLIP).astype(np.int16),
            slot_error=np.hypot(*(slot - truth).transpose(2, 0, 1)).astype(np.float32),
            zone=ball_zone(truth[:, 0, 0], truth[:, 0, 1]),
            mode=mode_group_table(player_name(o)[0])[modes], hearing=np.full(n, hearing),
            games=0, cycles=0))
    rows = Rows.concat(parts)
    rows.games, rows.cycles, rows.sources = 1, n, [source] if source else []
    return rows


# ----------------------------------------------------------------------------------------------
# reading the inputs
# ----------------------------------------------------------------------------------------------

def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _rcg_of(folder: Path) -> Path | None:
    return next((folder / n for n in _RCG_NAMES if (folder / n).is_file()), None)


def _sources(folder) -> list[tuple[str, Path]]:
    """("episode", npz) or ("rcg", game log) items of one input folder; ValueError naming it if none."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(f"{folder}: not a folder (a folder of episodes or a real game folder expected)")
    eps = episode_paths(folder)
    if eps:
        return [("episode", p) for p in eps]
    rcg = _rcg_of(folder)
    if rcg is not None:
        return [("rcg", rcg)]
    if (folder / "truth.npz").exists():
        raise ValueError(f"{folder}: a real game folder without its game log (raw/game.rcg.gz), which the "
                         "conversion needs")
    games = [("rcg", r) for d in sorted(p for p in folder.iterdir() if p.is_dir()) if (r := _rcg_of(d))]
    if games:
        return games
    raise ValueError(f"{folder}: no episodes (game_*.npz with a .json sidecar) and no real game "
                     "(truth.npz with raw/game.rcg.gz)")


def _episodes_of(kind: str, path: Path, seed: int) -> list[tuple[str, Episode]]:
    if kind == "episode":
        try:
            return [(str(path), read_episode(path))]
        except (ValueError, OSError) as exc:
            msg = _one_line(exc)
            raise ValueError(msg if str(path) in msg else f"{path}: {msg}") from None
    from ss2d_env.io.rcg import rcg_episodes

    from .check_hear import model_heard_logs

    try:
        eps = rcg_episodes(path, seed=seed, hearing=model_heard_logs)
    except (ValueError, OSError, EOFError, zlib.error, UnicodeDecodeError) as exc:
        msg = _one_line(exc)
        raise ValueError(msg if str(path) in msg else f"{path}: corrupt game log ({msg})") from None
    return [(str(path) if len(eps) == 1 else f"{path}#{i}", ep) for i, ep in enumerate(eps)]


def _observers(observers) -> list[int]:
    if observers is None:
        observers = DEFAULT_OBSERVERS
    if isinstance(observers, (str, int)):
        observers = [observers]
    out = []
    for o in observers:
        if isinstance(o, bool):
            raise ValueError(f"observers must be player names (l_9) or object indices 1..22, got {o!r}")
        out.append(player_index(str(o)))
    if not out or len(set(out)) != len(out):
        raise ValueError(f"observers must be distinct players, got {list(observers)}")
    return out


def _load_side(dirs, observers: list[int], max_games: int | None, what: str) -> Rows:
    if isinstance(dirs, (str, os.PathLike)):
        dirs = [dirs]
    dirs = list(dirs)
    if not dirs:
        raise ValueError(f"no {what} folders given")
    items = [it for d in dirs for it in _sources(d)]  # every folder checked before any replay
    if max_games is not None:
        items = items[:max_games]
    parts, n_rcg = [], 0
    for kind, path in items:
        for label, ep in _episodes_of(kind, path, n_rcg):
            parts.append(rows_from_episode(ep, observers, label))
        n_rcg += kind == "rcg"
    return Rows.concat(parts)


# ----------------------------------------------------------------------------------------------
# the comparison
# ----------------------------------------------------------------------------------------------

def _mean(a: np.ndarray) -> float | None:
    return float(np.mean(a, dtype=np.float64)) if len(a) else None


def _feature(name, group, unum, units, a, b, *, zone=None, mode=None, share=False, note=None) -> dict:
    ma, mb = _mean(a), _mean(b)
    if ma is None or mb is None:
        w = None
    else:
        w = abs(ma - mb) if share else wasserstein1(a, b)
    out = {"name": name, "group": group, "unum": unum, "zone": zone, "mode": mode, "units": units, "w1": w,
           "mean_sim": ma, "mean_real": mb, "n_sim": int(len(a)), "n_real": int(len(b))}
    if note:
        out["note"] = note
    return out


_NOT_HEARD = "not available: the {side} games were replayed without hearing (no heard_speaker in the episodes)"


def _selections():
    """(group, unum, own-order columns) for the groups and the per-unum rows."""
    for g, cols in GROUPS.items():
        yield g, None, list(cols)
    for g in ("teammates", "opponents"):
        for u, c in enumerate(GROUPS[g], start=1):
            yield g, u, [c]


def _hist(values: np.ndarray) -> list[float]:
    h = np.bincount(np.asarray(values, dtype=np.int64), minlength=COUNT_CLIP + 1)[: COUNT_CLIP + 1]
    return (h / max(h.sum(), 1)).tolist()


def _meta(r: Rows) -> dict:
    return {"games": int(r.games), "rows": int(r.n_rows), "object_rows": int(r.mask.sum()), "cycles": int(r.cycles),
            "hearing_rows": int(r.hearing.sum()), "hearing": bool(r.hearing.any()), "sources": list(r.sources)}


def compare_rows(sim: Rows, real: Rows, *, observers=None) -> dict:
    """The report of two sides' rows (see :func:`gap_report` for its layout)."""
    feats = []
    sides = (sim, real)
    notes = {}
    for key, r in (("sim", sim), ("real", real)):
        if not r.hearing.any():
            notes[key] = _NOT_HEARD.format(side=key)
    heard_note = "; ".join(notes.values()) or None
    for g, unum, cols in _selections():
        m = [s.mask[:, cols] for s in sides]
        sel = [s.truth[:, cols] for s in sides]
        for ax, name in enumerate(("x", "y")):
            vals = [v[..., ax] for v in sel]
            feats.append(_feature(name, g, unum, "m", vals[0][m[0]], vals[1][m[1]]))
            for z in range(ZONES[0] * ZONES[1]):
                zm = [mi & (s.zone == z)[:, None] for mi, s in zip(m, sides)]
                feats.append(_feature(name, g, unum, "m", vals[0][zm[0]], vals[1][zm[1]], zone=zone_name(z)))
            for k, mode in enumerate(MODE_GROUPS):
                mm = [mi & (s.mode == k)[:, None] for mi, s in zip(m, sides)]
                feats.append(_feature(name, g, unum, "m", vals[0][mm[0]], vals[1][mm[1]], mode=mode))

        def pick(attr, extra=None, _cols=cols, _m=m):
            out = []
            for s, mi in zip(sides, _m):
                keep = mi if extra is None else mi & getattr(s, extra)[:, _cols]
                out.append(getattr(s, attr)[:, _cols][keep])
            return out

        feats.append(_feature("pos_count", g, unum, "cycles", *pick("pos_count")))
        everyone = [~s.own[:, cols] for s in sides]
        feats.append(_feature("known", g, unum, "share", *[(s.mask[:, cols])[e] for s, e in zip(sides, everyone)],
                              share=True))
        heard = []
        for s, mi in zip(sides, m):
            keep = mi & s.hearing[:, None]
            heard.append(s.heard[:, cols][keep] if s.hearing.any() else np.zeros(0, bool))
        feats.append(_feature("heard", g, unum, "share", *heard, share=True, note=heard_note))
        feats.append(_feature("vel_known", g, unum, "share", *pick("vel_known"), share=True))
        feats.append(_feature("speed", g, unum, "m/cycle", *pick("speed", "vel_known")))
        if g != "ball":
            feats.append(_feature("body_known", g, unum, "share", *pick("body_known"), share=True))
            feats.append(_feature("body_count", g, unum, "cycles", *pick("body_count", "body_known")))
        feats.append(_feature("slot_error", g, unum, "m", *pick("slot_error")))
    for k, mode in enumerate(MODE_GROUPS):
        feats.append(_feature("play_mode", "all", None, "share", *[(s.mode == k) for s in sides], mode=mode,
                              share=True))
    dist = {}
    for name, attr, extra in (("pos_count", "pos_count", None), ("body_count", "body_count", "body_known")):
        dist[name] = {}
        for g, cols in GROUPS.items():
            if g == "ball" and name == "body_count":
                continue
            dist[name][g] = {}
            for key, s in (("sim", sim), ("real", real)):
                keep = s.mask[:, list(cols)]
                if extra is not None:
                    keep = keep & getattr(s, extra)[:, list(cols)]
                dist[name][g][key] = _hist(getattr(s, attr)[:, list(cols)][keep])
    obs = None if observers is None else [player_name(o) for o in _observers(observers)]
    return {"sim": _meta(sim), "real": _meta(real), "observers": obs, "features": feats, "distributions": dist,
            "summary": _summary(feats)}


def _summary(feats: list[dict]) -> dict:
    ok = [f for f in feats if f["w1"] is not None and min(f["n_sim"], f["n_real"]) >= MIN_ROWS]
    worst = {}
    for units in sorted({f["units"] for f in ok}):
        seen, top = set(), []
        for f in sorted((f for f in ok if f["units"] == units), key=lambda f: -f["w1"]):
            # body_known repeats vel_known (a player's body and velocity come with the same sightings)
            same = (f["group"], f["unum"], f["zone"], f["mode"], f["w1"], f["mean_sim"], f["mean_real"])
            if same not in seen and len(top) < 10:
                seen.add(same)
                top.append(f)
        worst[units] = top
    pos = {}
    for f in feats:
        if f["name"] in ("x", "y") and f["zone"] is None and f["mode"] is None:
            key = "all" if f["unum"] is None else str(f["unum"])
            pos.setdefault(f["group"], {}).setdefault(key, {})[f["name"]] = f["w1"]
    return {"min_rows": MIN_ROWS, "worst": worst, "position_w1": pos}


def gap_report(sim_dirs: list[str], real_dirs: list[str], *, observers=None, max_games=None) -> dict:
    """The domain-gap report of simulated vs real games (module docstring: what is measured).

    Args:
        sim_dirs, real_dirs: folders (or one folder) of episodes, or real game folders (converted
            as ``ss2d generate --from-rcg`` does), or folders of real game folders.
        observers: player names (``l_9``) or object indices 1..22; default ``DEFAULT_OBSERVERS``.
        max_games: at most this many games (episodes or logs) per side, in folder order.

    Returns:
        ``{"sim": meta, "real": meta, "observers", "features": [{"name", "group", "unum", "zone",
        "mode", "units", "w1", "mean_sim", "mean_real", "n_sim", "n_real"}, ...], "distributions":
        {"pos_count" | "body_count": {group: {"sim" | "real": shares of 0..30}}}, "summary":
        {"min_rows", "worst": {units: the 10 largest w1 with >= min_rows rows on each side},
        "position_w1": {group: {unum | "all": {"x", "y"}}}}}``; meta is ``games``, ``rows``
        ((cycle, observer) rows), ``object_rows`` (scored object rows), ``cycles``, ``hearing``,
        ``hearing_rows``, ``sources``. Strict JSON (no NaN).

    Raises:
        ValueError: one line naming the path: a folder with no episodes and no real game, a
            corrupt episode or game log; or a bad ``observers`` / ``max_games``.
    """
    obs = _observers(observers)
    if max_games is not None and (isinstance(max_games, bool) or not isinstance(max_games, (int, np.integer))
                                  or max_games < 1):
        raise ValueError(f"max_games must be a positive integer or None, got {max_games!r}")
    for dirs in (sim_dirs, real_dirs):  # every folder of both sides checked before the (slow) replays
        for d in [dirs] if isinstance(dirs, (str, os.PathLike)) else list(dirs):
            _sources(d)
    sim = _load_side(sim_dirs, obs, max_games, "simulated")
    real = _load_side(real_dirs, obs, max_games, "real")
    return compare_rows(sim, real, observers=obs)


# ----------------------------------------------------------------------------------------------
# outputs
# ----------------------------------------------------------------------------------------------

def _f(v, digits=2) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:.{digits}f}"


def _index(report: dict) -> dict:
    return {(f["name"], f["group"], f["unum"], f["zone"], f["mode"]): f for f in report["features"]}


_GROUP_ROWS = (("x", "true x, own frame"), ("y", "true y, own frame"), ("pos_count", "pos_count"),
               ("known", "seen at least once"), ("heard", "last update heard"), ("vel_known", "velocity known"),
               ("speed", "slot speed"), ("body_known", "body known"), ("body_count", "body_count"),
               ("slot_error", "slot error"))
_COUNT_BINS = (("0", 0, 0), ("1", 1, 1), ("2", 2, 2), ("3", 3, 3), ("4-5", 4, 5), ("6-10", 6, 10),
               ("11-20", 11, 20), ("21-29", 21, 29), ("30 (clipped)", 30, 30))


def format_report(report: dict) -> str:
    """A Markdown summary of a :func:`gap_report`.

    Tables: the sides, the per-group features, play modes, per-unum positions and pos_counts,
    the pos_count distributions, the largest gaps.
    """
    idx = _index(report)
    s, r = report["sim"], report["real"]
    out = ["# Domain gap: simulated vs real games", "",
           "| side | games | cycles | (cycle, observer) rows | scored object rows | hearing |",
           "| --- | ---: | ---: | ---: | ---: | --- |"]
    for key, m in (("sim", s), ("real", r)):
        out.append(f"| {key} | {m['games']} | {m['cycles']} | {m['rows']} | {m['object_rows']} | "
                   f"{'yes' if m['hearing'] else 'no'} |")
    obs = ", ".join(report.get("observers") or []) or "-"
    out += ["", f"Observers: {obs}. Own frame (the observer attacks +x). W1: Wasserstein-1 distance in the "
            "feature's units; shares: absolute difference.", ""]
    for key, m in (("sim", s), ("real", r)):
        if not m["hearing"]:
            out.append(f"- heard share: {_NOT_HEARD.format(side=key)}.")
    out += ["", "## Per group (sim / real / W1)", "",
            "| feature | units | ball sim | ball real | ball W1 | teammates sim | teammates real | teammates W1 "
            "| opponents sim | opponents real | opponents W1 |",
            "| --- | --- |" + " ---: |" * 9]
    for name, label in _GROUP_ROWS:
        cells, units = [], ""
        for g in GROUPS:
            f = idx.get((name, g, None, None, None))
            if f is None:
                cells += ["", "", ""]
                continue
            units = f["units"]
            d = 3 if units in ("share", "m/cycle") else 2
            cells += [_f(f["mean_sim"], d), _f(f["mean_real"], d), _f(f["w1"], d)]
        out.append(f"| {label} | {units} | " + " | ".join(cells) + " |")
    out += ["", "## Play modes (share of (cycle, observer) rows)", "", "| mode group | sim | real | difference |",
            "| --- | ---: | ---: | ---: |"]
    for mode in MODE_GROUPS:
        f = idx[("play_mode", "all", None, None, mode)]
        out.append(f"| {mode} | {_f(f['mean_sim'], 3)} | {_f(f['mean_real'], 3)} | {_f(f['w1'], 3)} |")
    for g in ("teammates", "opponents"):
        out += ["", f"## Per-unum positions and pos_count: {g}", "",
                "| unum | mean x sim | mean x real | W1 x [m] | mean y sim | mean y real | W1 y [m] "
                "| pos_count sim | pos_count real | W1 pos_count |", "| ---: |" + " ---: |" * 9]
        for u in range(1, 12):
            fx, fy = idx[("x", g, u, None, None)], idx[("y", g, u, None, None)]
            fp = idx[("pos_count", g, u, None, None)]
            out.append(f"| {u} | {_f(fx['mean_sim'], 1)} | {_f(fx['mean_real'], 1)} | {_f(fx['w1'])} | "
                       f"{_f(fy['mean_sim'], 1)} | {_f(fy['mean_real'], 1)} | {_f(fy['w1'])} | "
                       f"{_f(fp['mean_sim'])} | {_f(fp['mean_real'])} | {_f(fp['w1'])} |")
    dist = report.get("distributions", {}).get("pos_count", {})
    if dist:
        out += ["", "## pos_count distribution (share of scored object rows)", "",
                "| pos_count | " + " | ".join(f"{g} sim | {g} real" for g in dist) + " |",
                "| --- |" + " ---: |" * (2 * len(dist))]
        for label, lo, hi in _COUNT_BINS:
            cells = []
            for g in dist:
                for key in ("sim", "real"):
                    cells.append(_f(float(sum(dist[g][key][lo:hi + 1])), 3))
            out.append(f"| {label} | " + " | ".join(cells) + " |")
    summ = report["summary"]
    out += ["", f"## Largest gaps (features with at least {summ['min_rows']} rows on each side)"]
    for units, feats in summ["worst"].items():
        out += ["", f"### {units}", "", "| feature | group | unum | zone / mode | mean sim | mean real | W1 | n sim "
                "| n real |", "| --- | --- | ---: | --- | ---: | ---: | ---: | ---: | ---: |"]
        d = 3 if units in ("share", "m/cycle") else 2
        for f in feats:
            where = f["zone"] or f["mode"] or "all"
            out.append(f"| {f['name']} | {f['group']} | {f['unum'] if f['unum'] is not None else '-'} | {where} | "
                       f"{_f(f['mean_sim'], d)} | {_f(f['mean_real'], d)} | {_f(f['w1'], d)} | {f['n_sim']} | "
                       f"{f['n_real']} |")
    return "\n".join(out) + "\n"


def _pitch(ax) -> None:
    from matplotlib.patches import Arc, Rectangle

    hx, hy = _HALF
    kw = {"fill": False, "color": "0.55", "lw": 1.0}
    ax.add_patch(Rectangle((-hx, -hy), 2 * hx, 2 * hy, **kw))
    ax.plot([0, 0], [-hy, hy], color="0.55", lw=1.0)
    ax.add_patch(Arc((0, 0), 18.3, 18.3, color="0.55", lw=1.0))
    for sx in (-1, 1):
        ax.add_patch(Rectangle((sx * hx - (16.5 if sx > 0 else 0), -20.16), 16.5, 40.32, **kw))
        ax.add_patch(Rectangle((sx * hx - (5.5 if sx > 0 else 0), -9.16), 5.5, 18.32, **kw))
    for i in range(1, ZONES[0]):
        ax.axvline(-hx + i * 2 * hx / ZONES[0], color="0.85", lw=0.6, ls=":", zorder=0)
    for i in range(1, ZONES[1]):
        ax.axhline(-hy + i * 2 * hy / ZONES[1], color="0.85", lw=0.6, ls=":", zorder=0)
    ax.set_xlim(-hx - 3, hx + 3)
    ax.set_ylim(hy + 3, -hy - 3)  # +y down, as the monitor
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def plot_report(report: dict, path) -> None:
    """Write the report's figure to ``path`` (PNG, matplotlib Agg, atomically).

    Per-unum mean true positions, sim -> real arrows on a pitch in the own frame, and the
    pos_count histograms of both sides per group.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    idx = _index(report)
    dist = report.get("distributions", {}).get("pos_count", {})
    fig = plt.figure(figsize=(12, 9.5), layout="constrained")
    grid = fig.add_gridspec(2, 3, height_ratios=(2.0, 1.0))
    ax = fig.add_subplot(grid[0, :])
    _pitch(ax)
    colors = {"teammates": "tab:blue", "opponents": "tab:red", "ball": "0.2"}
    for g in GROUPS:
        units = [None] if g == "ball" else list(range(1, 12))
        for u in units:
            fx, fy = idx.get(("x", g, u, None, None)), idx.get(("y", g, u, None, None))
            if fx is None or None in (fx["mean_sim"], fx["mean_real"], fy["mean_sim"], fy["mean_real"]):
                continue
            s, r = (fx["mean_sim"], fy["mean_sim"]), (fx["mean_real"], fy["mean_real"])
            ax.annotate("", xy=r, xytext=s, arrowprops={"arrowstyle": "->", "color": colors[g], "lw": 1.2})
            ax.plot(*s, "o", mfc="none", mec=colors[g], ms=9)
            ax.plot(*r, "o", color=colors[g], ms=9)
            ax.text(r[0], r[1], "b" if u is None else str(u), color="white", ha="center", va="center",
                    fontsize=6.5, fontweight="bold")
    m = report
    ax.set_title(f"mean true position per unum, own frame (attacking -> +x): sim (open, {m['sim']['games']} games) "
                 f"-> real (filled, {m['real']['games']} games)\nblue: teammates, red: opponents, b: ball")
    for k, g in enumerate(dist):
        h = fig.add_subplot(grid[1, k])
        bins = np.arange(COUNT_CLIP + 1)
        h.bar(bins - 0.2, dist[g]["sim"], width=0.4, label="sim", color="tab:orange")
        h.bar(bins + 0.2, dist[g]["real"], width=0.4, label="real", color="tab:purple")
        f = idx.get(("pos_count", g, None, None, None))
        w = "" if f is None or f["w1"] is None else f" (W1 {f['w1']:.2f} cycles)"
        h.set_title(f"pos_count, {g}{w}", fontsize=10)
        h.set_xlabel("pos_count [cycles] (30: 30 or more)")
        h.set_yscale("log")
        if k == 0:
            h.set_ylabel("share of scored rows")
            h.legend()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())


def run_gap(sim, real, *, out=None, as_json=False, observers=None, max_games=None) -> int:
    """``ss2d study gap SIM_DATA REAL_GAME_DIR... [--json] [--out DIR]``: print the report, write it into ``out``.

    ``sim`` / ``real``: a folder or a list of folders (:func:`gap_report`). Prints the Markdown
    summary, or the report as one JSON object with ``as_json``; with ``out``, writes ``gap.json``,
    ``gap.md`` and ``gap.png`` there (atomically). Returns 0; bad input raises ``ValueError``.
    """
    sims = [sim] if isinstance(sim, (str, os.PathLike)) else list(sim)
    reals = [real] if isinstance(real, (str, os.PathLike)) else list(real)
    out_dir = None if out is None else check_output_dir(out, [*sims, *reals])
    report = gap_report(sims, reals, observers=observers, max_games=max_games)
    text = format_report(report)
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out_dir / "gap.json", json.dumps(report, indent=1, allow_nan=False) + "\n")
        atomic_write_text(out_dir / "gap.md", text)
        plot_report(report, out_dir / "gap.png")
    print(json.dumps(report, allow_nan=False) if as_json else text, end="\n" if as_json else "")
    return 0
