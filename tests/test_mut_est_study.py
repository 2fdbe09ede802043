"""Known answers for the benchmark engine (study.evaluate) and the accuracy benchmark (study.accuracy).

The tracker is replaced by a hand-written replay (every object seen at cycle 0 only, so its
pos_count at cycle t is t) and the estimators believe the last seen position shifted by a known
``DX`` [m], so every error, row count, bucket, heatmap cell and file line below is worked out by
hand. Frames: global, metres. Object 0 = ball, 5 = left_5, 9 = left_9 (observer).
"""

from __future__ import annotations

import dataclasses
import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.colors import to_rgba

from estimators.base import COUNT_MAX, WorldEstimate
from ss2d_env.core.params import ServerParams
from ss2d_env.core.referee import PLAY_MODES
from ss2d_env.io.episodes import Episode, write_episode
from ss2d_env.study import accuracy, evaluate
from ss2d_env.study.accuracy import DIST_BUCKETS, POS_BUCKETS, bucket_table, format_summary, run_benchmark
from ss2d_env.study.evaluate import ErrorRows, evaluate_episode, missing_rows, observations, position_errors

PLAY_ON = PLAY_MODES.index("play_on")


# ---------------------------------------------------------------- estimators with known errors
class Shift:
    """Believes every object where it was last seen, ``DX`` [m] further along +x."""

    DX = 1.0

    def __init__(self):
        self.calls = []

    def reset(self, *, params=None, seed=None):
        self.calls.append(("reset", params))
        self.o = None

    def update(self, obs):
        self.calls.append(("update", obs.cycle, obs.observer))
        self.o = obs

    def predict(self):
        return WorldEstimate(self.o.pos + (self.DX, 0.0), np.zeros((23, 2)), np.zeros(23))


class A(Shift):
    """Error 1 m."""


class B(Shift):
    """Error 1.02 m (within 3 % of A)."""

    DX = 1.02


class C(Shift):
    """Error 2 m."""

    DX = 2.0


class D(Shift):
    """Error 3 m."""

    DX = 3.0


class Inf(Shift):
    """A broken estimator: infinite positions."""

    def predict(self):
        return WorldEstimate(np.full((23, 2), np.inf), np.zeros((23, 2)), np.zeros(23))


class Nan(Shift):
    """Knows nothing: NaN everywhere."""

    def predict(self):
        return WorldEstimate(np.full((23, 2), np.nan), np.zeros((23, 2)), np.full(23, np.inf))


NAME = {k: f"{__name__}:{k}" for k in ("A", "B", "C", "D", "Nan", "Inf")}


def _replay(episode, observers):
    """Every object seen at cycle 0 only (pos_count t at cycle t), at its cycle-0 true position."""
    a = episode.arrays
    n, k = len(a["pos"]), len(observers)
    counts = np.broadcast_to(np.arange(n)[:, None, None, None], (n, 4, k, 23)).astype(np.int32)
    pos = np.broadcast_to(a["pos"][0][None, None], (n, k, 23, 2)).copy()
    for i, o in enumerate(observers):
        counts[:, :, i, o] = 0
        pos[:, i, o] = a["pos"][:, o]
    seen = counts[:, 0] == 0
    return {"pos": pos, "vel": np.zeros((n, k, 23, 2)), "body": np.zeros((n, k, 23)), "counts": counts,
            "seen": seen, "ident": seen.copy(), "dist_error": np.zeros((n, k, 23))}


@pytest.fixture
def fake_replay(monkeypatch):
    """The hand-written replay in place of the tracker's."""
    monkeypatch.setattr(evaluate, "replay_observations", _replay)


@pytest.fixture
def clock(monkeypatch):
    """A perf_counter of evaluate that advances 1 s per call (each update+predict takes 1 s)."""
    ticks = iter(range(10 ** 6))
    monkeypatch.setattr(evaluate, "time", SimpleNamespace(perf_counter=lambda: float(next(ticks))))


N = 13  # cycles 0..12


def _arrays(n=N):
    """Observer left_9 at the origin; left_5 5 m away (0-10), left_1 50 m (>40), the ball 15 m (10-20),
    every other player 30 m (20-40); nobody moves."""
    pos = np.zeros((n, 23, 2))
    pos[:] = (30.0, 0.0)
    pos[:, 9] = (0.0, 0.0)
    pos[:, 5] = (0.0, 5.0)
    pos[:, 1] = (-50.0, 0.0)
    pos[:, 0] = (0.0, -15.0)
    return {"pos": pos, "vel": np.zeros((n, 23, 2)), "body": np.zeros((n, 23)), "neck": np.zeros((n, 23)),
            "view_width": np.full((n, 23), 1, np.int8), "focus": np.zeros((n, 23, 2)),
            "saw": np.zeros((n, 23), bool), "play_mode": np.full(n, PLAY_ON, np.int8),
            "score": np.zeros((n, 2), np.int16)}


def _episode(n=N):
    meta = {"format": "ss2d-vision episode", "version": 1, "cycles": n - 1, "sensor_seed": 0,
            "params": dataclasses.asdict(ServerParams()), "sensor_mode": "default", "landmarks": False,
            "self_localization": False}
    return Episode(_arrays(n), meta)


@pytest.fixture
def data(tmp_path):
    d = tmp_path / "data"
    d.mkdir()
    write_episode(d / "game_00000.npz", _episode())
    write_episode(d / "game_00001.npz", _episode())
    return d


# ================================================================ evaluate
def test_position_errors_half_missing_and_missing_rows():
    pred = np.array([[np.nan, 4.0], [1.0, 1.0], [np.nan, np.nan], [1.0, np.nan]])
    truth = np.array([[3.0, 0.0], [1.0, 1.0], [3.0, 4.0], [1.0, 1.0]])
    assert position_errors(pred, truth).tolist() == [5.0, 0.0, 5.0, 1.0]  # NaN coordinate -> 0
    assert missing_rows(pred) == 3
    assert missing_rows(np.zeros((4, 2))) == 0
    assert position_errors([[3, 4]], np.zeros((1, 2))).tolist() == [5.0]


def test_error_rows_arrays_empty():
    a = ErrorRows().arrays()
    assert all(len(a[k]) == 0 for k in ("target", "observer", "pos_count", "distance", "game"))
    assert a["errors"] == {} and ErrorRows().steps == 0


def _ep_ns(n=4):
    """A minimal episode for the engine: arrays and params only."""
    a = _arrays(n)
    a["saw"][:, 9] = [True, False, True, False][:n]
    a["view_width"][:, 9] = [0, 1, 2, 1][:n]
    a["body"][:, 9] = 0.5
    a["neck"][:, 9] = 0.25
    return SimpleNamespace(arrays=a, params="PARAMS")


def test_observations_take_the_kth_replay_column():
    ep = _ep_ns()
    rep = _replay(ep, [3, 9])
    rep["dist_error"][:, 1] = 0.7
    got = list(observations(ep, 9, rep, 1))
    assert [t for t, _ in got] == [0, 1, 2, 3]
    o = got[2][1]
    assert o.cycle == 2 and o.observer == 9 and o.saw is True and o.view_width == 2 and o.face == 0.75
    assert o.pos_count[5] == 2 and o.pos_count[9] == 0 and o.pos[9].tolist() == [0.0, 0.0]
    assert (o.dist_error == 0.7).all()
    assert o.ident.dtype == bool and not o.ident[5] and got[0][1].ident[5]
    # without k: the first column (observer 9 of a [9, 3] replay)
    first = list(observations(ep, 9, _replay(ep, [9, 3])))[2][1]
    assert first.pos_count[9] == 0 and first.pos_count[3] == 2
    assert got[1][1].saw is False and got[1][1].view_width == 1


def test_observations_replay_themselves_with_one_column(monkeypatch):
    ep = _ep_ns()
    calls = []

    def rep(episode, observers):
        calls.append(list(observers))
        return _replay(episode, observers)

    monkeypatch.setattr(evaluate, "replay_observations", rep)
    got = list(observations(ep, 9, None, k=5))  # k is ignored: the replay has one column
    assert calls == [[9]] and len(got) == 4 and got[3][1].pos_count[5] == 3


def test_evaluate_episode_rows_by_hand(monkeypatch):
    ep = _ep_ns()
    ep.arrays["play_mode"][2] = PLAY_MODES.index("kick_off_l")  # cycle 2 is not scored
    ep.arrays["pos"][:, 9] = (0.0, 0.0)

    def rep(episode, observers):
        r = _replay(episode, observers)
        for k, o in enumerate(observers):
            if o == 3:  # observer 3 never sees anything but itself
                r["counts"][:, 0, k] = COUNT_MAX
                r["counts"][:, 0, k, 3] = 0
            else:  # observer 9 sees only the ball and left_5 ...
                r["counts"][:, 0, k, 1:] = COUNT_MAX
                r["counts"][:, 0, k, 5] = np.arange(4)
                r["counts"][0, 0, k, 0] = COUNT_MAX  # the ball only from cycle 1 on
                r["counts"][:, 0, k, 9] = 0  # ... and itself (never a scored row)
        r["counts"][:, 1:] = 77  # other count rows are not pos_count
        r["pos"][:] = 0.0  # believed at the origin
        return r

    monkeypatch.setattr(evaluate, "replay_observations", rep)
    a, n = A(), Nan()
    rows = evaluate_episode(ep, {"a": a, "n": n}, [3, 9], game=4)
    out = rows.arrays()
    # rows at cycle 0 for left_5 (5 m from the observer), at cycles 1 and 3 also for the ball (15 m)
    assert out["target"].tolist() == [5, 0, 5, 0, 5]
    assert out["observer"].tolist() == [9] * 5 and out["game"].tolist() == [4] * 5
    assert out["pos_count"].tolist() == [0, 1, 1, 3, 3]
    assert out["distance"].tolist() == [5.0] + [15.0, 5.0] * 2
    # "a" believes (1, 0): errors hypot(1, 15) to the ball at (0, -15) and hypot(1, 5) to (0, 5)
    np.testing.assert_allclose(out["errors"]["a"], [math.hypot(1, 5)] + [math.hypot(1, 15), math.hypot(1, 5)] * 2,
                               rtol=1e-12)
    np.testing.assert_allclose(out["errors"]["n"], [5.0] + [15.0, 5.0] * 2, rtol=1e-12)  # centre-spot guesses
    assert rows.missing == {"a": 0, "n": 5}
    assert rows.steps == 8 and rows.seconds["a"] > 0 and rows.seconds["n"] > 0
    # fresh per observer: reset with the game's params, then one update per cycle (scored or not)
    assert a.calls == ([("reset", "PARAMS")] + [("update", t, 3) for t in range(4)]
                       + [("reset", "PARAMS")] + [("update", t, 9) for t in range(4)])
    # a second game appends to the same rows
    again = evaluate_episode(ep, {"a": A(), "n": Nan()}, [9], rows, game=5)
    assert again is rows and rows.missing == {"a": 0, "n": 10} and rows.steps == 12
    assert rows.arrays()["game"].tolist() == [4] * 5 + [5] * 5


def test_evaluate_episode_times_update_and_predict(fake_replay, clock):
    rows = evaluate_episode(_ep_ns(), {"a": A(), "b": B()}, [9])
    assert rows.seconds == {"a": 4.0, "b": 4.0} and rows.steps == 4
    assert set(rows.arrays()["game"].tolist()) == {0}  # the default game index


# ================================================================ accuracy: tables
def test_bucket_constants_match_the_docstring():
    assert POS_BUCKETS == (("0", 0, 0), ("1", 1, 1), ("2", 2, 2), ("3", 3, 3), ("4", 4, 4), ("5", 5, 5),
                           ("6-10", 6, 10), (">10", 11, 10 ** 9))
    assert DIST_BUCKETS == (("0-10", 0.0, 10.0), ("10-20", 10.0, 20.0), ("20-40", 20.0, 40.0), (">40", 40.0, np.inf))
    t = bucket_table(np.array([10 ** 9, 10 ** 9 + 1]), {"e": np.ones(2)}, POS_BUCKETS)
    assert t[">10"]["e"]["n"] == 1


def test_stats_overflow_is_none_not_inf():
    t = bucket_table(np.zeros(2, int), {"e": np.array([1e308, 1e308])}, POS_BUCKETS)["0"]["e"]
    # the mean and median overflow to inf (null in JSON); the 90th percentile is 1e308
    assert t == {"mean": None, "median": None, "p90": 1e308, "n": 2, "nonfinite": 0}


def test_stats_types_and_nonfinite_counts():
    errs = {"e": np.array([2.0, 4.0, 6.0, 8.0]), "f": np.array([1.0, np.nan, -np.inf, 1.0])}
    t = bucket_table(np.zeros(4, int), errs, POS_BUCKETS)["0"]
    assert t["e"] == {"mean": 5.0, "median": 5.0, "p90": pytest.approx(7.4), "n": 4, "nonfinite": 0}
    assert type(t["e"]["mean"]) is float and type(t["e"]["n"]) is int
    assert t["f"] == {"mean": None, "median": None, "p90": None, "n": 4, "nonfinite": 2}
    assert accuracy.nonfinite_counts({"e": [1.0, np.inf, np.nan], "f": np.ones(3), "g": [-np.inf]}) == {
        "e": 2, "f": 0, "g": 1}


def test_grid_min_n_and_nonfinite_by_hand():
    a = {"pos_count": np.array([0, 0, 0, 7, 7, 11, 0]),
         "distance": np.array([5.0, 5.0, 15.0, 45.0, 40.0, 0.0, 10.0])}
    e = np.array([1.0, 3.0, 5.0, 2.0, np.inf, 6.0, 7.0])
    sel = np.ones(7, bool)
    g = accuracy._grid(a, sel, e, 1)
    assert g.shape == (8, 4)
    # 10.0 m is in 10-20 (not 0-10); 40.0 m in >40, where its inf error blanks the cell
    assert g[0, 0] == 2.0 and g[0, 1] == 6.0 and np.isnan(g[6, 3]) and g[7, 0] == 6.0
    assert np.isnan(g).sum() == 32 - 3
    g = accuracy._grid(a, sel, e, 3)
    assert np.isnan(g[0, 0]) and np.isnan(g[0, 1])
    g = accuracy._grid(a, sel, e, 2)
    assert g[0, 0] == 2.0 and g[0, 1] == 6.0 and np.isnan(g[7, 0])
    sel[0] = False
    g = accuracy._grid(a, sel, e, 1)
    assert g[0, 0] == 3.0


# ================================================================ accuracy: the benchmark end to end
def _captured(monkeypatch):
    figs = {}

    def save(fig, path):
        figs[path.name] = fig
        path.write_bytes(b"png")

    monkeypatch.setattr(accuracy, "_save_fig", save)
    return figs


def _grid_expect(dx, all_players):
    """The heatmap by hand: rows = pos buckets, columns = distance buckets, ``min_n = 2``.

    left_5 (0-10) and left_1 (>40) give 1 row per pos_count: only 6-10 (5 rows) and >10 (2 rows) are
    shown; the 19 others at 30 m fill every pos bucket of 20-40.
    """
    g = [[None] * 4 for _ in range(8)]
    for i in (6, 7):
        g[i][0] = dx
        if all_players:
            g[i][3] = dx
    if all_players:
        for i in range(8):
            g[i][2] = dx
    return g


def test_benchmark_tables_files_and_maps_by_hand(data, tmp_path, fake_replay, clock, monkeypatch):
    figs = _captured(monkeypatch)
    out = tmp_path / "deep" / "bench"
    ests = [NAME["C"], NAME["A"]]
    s = run_benchmark(data, ests, out, observers=None, max_games=1, min_n=2, progress=False)
    players = {b: v for b, v in s["players"]["pos_count"].items()}
    # 21 players per cycle (all but the observer), pos_count = t
    assert [players[b][NAME["A"]]["n"] for b in players] == [21] * 6 + [105, 42]
    assert all(players[b][NAME["C"]]["mean"] == pytest.approx(2.0) for b in players)
    assert players["0"][NAME["A"]] == {"mean": 1.0, "median": 1.0, "p90": 1.0, "n": 21, "nonfinite": 0}
    dist = s["players"]["distance"]
    assert [dist[b][NAME["A"]]["n"] for b in dist] == [13, 0, 247, 13]
    assert dist["10-20"][NAME["A"]]["mean"] is None
    assert [s["ball"]["distance"][b][NAME["C"]]["n"] for b in dist] == [0, 13, 0, 0]
    assert [s["ball"]["pos_count"][b][NAME["C"]]["n"] for b in players] == [1] * 6 + [5, 2]
    assert s["speed_ms"] == {NAME["C"]: 1000.0, NAME["A"]: 1000.0}  # 1 s per update+predict
    assert s["missing_estimates"] == {NAME["C"]: 0, NAME["A"]: 0}
    assert s["nonfinite_errors"] == {NAME["C"]: 0, NAME["A"]: 0}
    for key, all_players in (("pair", False), ("all_players", True)):
        for name, dx in ((NAME["C"], 2.0), (NAME["A"], 1.0)):
            got = s["heatmaps"][key][name]
            want = _grid_expect(dx, all_players)
            assert [[v is None for v in r] for r in got] == [[v is None for v in r] for r in want], (key, name)
            assert [v for r in got for v in r if v is not None] == pytest.approx(
                [v for r in want for v in r if v is not None])
    cfg = json.loads((out / "config.json").read_text())
    assert cfg == s["config"] == json.loads((out / "summary.json").read_text())["config"]
    assert {k: v for k, v in cfg.items() if k != "wall_s"} == {
        "data": str(data), "games": ["game_00000.npz"], "estimators": ests, "checkpoint_dir": None,
        "observers": [9], "pair": [9, 5], "min_n": 2, "seed": 0, "rows": 286}
    assert cfg["wall_s"] >= 0
    csv = (out / "errors_by_bucket.csv").read_text().splitlines()
    assert csv[0] == "object,axis,bucket,estimator,mean,median,p90,n,nonfinite"
    assert f"players,pos_count,0,{NAME['A']},1.0000,1.0000,1.0000,21,0" in csv
    assert f"ball,distance,10-20,{NAME['C']},2.0000,2.0000,2.0000,13,0" in csv
    assert f"players,distance,10-20,{NAME['C']},,,,0,0" in csv
    assert len(csv) == 1 + 2 * 2 * (8 + 4)
    md = (out / "summary.md").read_text()
    assert md == format_summary(s)
    assert "| 6-10 | 105 | 2.00 | 1.00 |" in md and "| 10-20 | 0 | - | - |" in md
    assert f"| {NAME['C']} | {NAME['A']} |\n|---|---|\n| 1000.000 | 1000.000 |\n" in md
    assert "non-finite" not in md and "missing estimates" not in md
    # heatmap figure: one panel per estimator, shared colour scale 0..2, values written in the cells
    fig = figs["heatmap_all.png"]
    panels = [ax for ax in fig.axes if ax.get_title()]
    assert [ax.get_title() for ax in panels] == ests
    assert panels[0].images[0].get_clim() == (0.0, 2.0) and panels[1].images[0].get_clim() == (0.0, 2.0)
    texts = [(t.get_text(), t.get_color()) for t in panels[1].texts]
    assert len(texts) == 8 + 2 + 2 and set(texts) == {("1.0", "w")}
    assert {t.get_text() for t in panels[0].texts} == {"2.0"} and {t.get_color() for t in panels[0].texts} == {"k"}
    assert [t.get_text() for t in panels[0].get_xticklabels()] == ["0-10", "10-20", "20-40", ">40"]
    assert [t.get_text() for t in panels[0].get_yticklabels()] == [b[0] for b in POS_BUCKETS]
    assert "(black: fewer than 2 rows or a non-finite error)" in fig.get_suptitle()
    assert tuple(fig.get_size_inches()) == pytest.approx((0.6 + 2.1 * 2 + 0.8, 4.0))
    im = panels[0].images[0]
    assert im.cmap.name == "viridis" and tuple(im.cmap.get_bad()) == (0.0, 0.0, 0.0, 1.0) and im.origin == "lower"
    assert panels[1].get_shared_y_axes().joined(panels[0], panels[1])
    assert panels[0].get_aspect() == "auto" and type(fig.get_layout_engine()).__name__ == "ConstrainedLayoutEngine"
    assert panels[0].get_ylabel() == "pos_count" and panels[1].get_xlabel() == "distance [m]"
    assert {(t.get_ha(), t.get_va()) for t in panels[0].texts} == {("center", "center")}
    assert [ax.get_ylabel() for ax in fig.axes if not ax.get_title()] == ["mean error [m]"]  # the colorbar
    assert "observer 9 -> target 5" in figs["heatmap_pair.png"].get_suptitle()
    for f in ("heatmap_pair.png", "heatmap_all.png", "better_all.png", "better_pair.png", "summary.json"):
        assert (out / f).exists(), f


def test_benchmark_pairwise_three_percent_rule(data, tmp_path, fake_replay, monkeypatch):
    figs = _captured(monkeypatch)
    ests = [NAME[k] for k in ("C", "A", "B", "D")]  # errors 2, 1, 1.02, 3 [m]
    run_benchmark(data, ests, tmp_path / "o", max_games=1, min_n=2, progress=False)
    fig = figs["better_all.png"]
    # pairs in order: (C, A) A better, (C, B) B better, (C, D) C better, (A, B) within 3 %, (A, D), (B, D)
    want = {(NAME["C"], NAME["A"]): -1.0, (NAME["C"], NAME["B"]): -1.0, (NAME["C"], NAME["D"]): 1.0,
            (NAME["A"], NAME["B"]): 0.0, (NAME["A"], NAME["D"]): 1.0, (NAME["B"], NAME["D"]): 1.0}
    axes = fig.axes
    assert len(axes) == 8 and sum(ax.axison for ax in axes) == 6  # a 2 x 4 grid, 2 panels blank
    for ax, ((x, y), v) in zip(axes, want.items()):
        assert ax.get_title() == f"green: {x} better\norange: {y} better"
        img = ax.images[0].get_array()
        shown = img[~np.ma.getmaskarray(img)]
        assert shown.size == 8 + 2 + 2 and set(shown.tolist()) == {v}, (x, y)
        assert np.ma.getmaskarray(img)[0, 0] and not np.ma.getmaskarray(img)[0, 2]
    pair = figs["better_pair.png"].axes[0].images[0].get_array()
    assert (~np.ma.getmaskarray(pair)).sum() == 2  # observer 9 -> left_5: only 6-10 and >10 at 0-10 m
    assert "(grey: within 3 %, black: < 2 rows)" in fig.get_suptitle()
    assert tuple(fig.get_size_inches()) == pytest.approx((12.0, 6.0))  # 3 inches per panel, 4 x 2
    # the titles' colours: +1 (the first better) green, -1 orange, 0 grey, missing black
    im = axes[0].images[0]
    assert im.cmap(im.norm(1.0)) == to_rgba("#1b9e77") and im.cmap(im.norm(-1.0)) == to_rgba("#d95f02")
    assert im.cmap(im.norm(0.0)) == to_rgba("#bbbbbb") and tuple(im.cmap.get_bad()) == (0.0, 0.0, 0.0, 1.0)
    assert im.origin == "lower" and axes[0].get_aspect() == "auto"
    assert all(ax.images[0].get_clim() == (-1.0, 1.0) for ax in axes[:6])  # also where all cells are +1
    assert [t.get_text() for t in axes[0].get_xticklabels()] == ["0-10", "10-20", "20-40", ">40"]
    assert [t.get_text() for t in axes[0].get_yticklabels()] == [b[0] for b in POS_BUCKETS]
    assert "which estimator is better, 9 -> 5" in figs["better_pair.png"].get_suptitle()


def test_benchmark_one_estimator_draws_no_pairwise_map(data, tmp_path, fake_replay, monkeypatch):
    out = tmp_path / "o"
    out.mkdir()  # an existing folder is written into
    figs = {}
    save = accuracy._save_fig
    monkeypatch.setattr(accuracy, "_save_fig", lambda fig, path: (figs.setdefault(path.name, fig), save(fig, path)))
    run_benchmark(data, [NAME["A"]], out, pair=(9, 1), observers=[9, 5], progress=False, seed=3)
    assert not (out / "better_all.png").exists() and not (out / "better_pair.png").exists()
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["observers"] == [9, 5] and cfg["pair"] == [9, 1] and cfg["seed"] == 3 and cfg["min_n"] == 30
    assert cfg["games"] == ["game_00000.npz", "game_00001.npz"] and cfg["rows"] == 2 * 2 * 13 * 22
    png = (out / "heatmap_all.png").read_bytes()
    assert png[:4] == b"\x89PNG"
    # 110 dpi: (0.6 + 2.1 + 0.8) x 4.0 inches = 385 x 440 pixels (IHDR width and height)
    assert int.from_bytes(png[16:20], "big") == 385 and int.from_bytes(png[20:24], "big") == 440
    # all errors 1 m: the colour scale still reaches 1 m, and a 1 m cell is written in black
    panel = figs["heatmap_all.png"].axes[0]
    assert panel.images[0].get_clim() == (0.0, 1.0) and {t.get_color() for t in panel.texts} == {"k"}


def test_benchmark_pairwise_black_where_either_is_missing(data, tmp_path, fake_replay, monkeypatch):
    figs = _captured(monkeypatch)
    run_benchmark(data, [NAME["A"], NAME["Inf"]], tmp_path / "o", max_games=1, min_n=2, progress=False)
    img = figs["better_all.png"].axes[0].images[0].get_array()
    assert np.ma.getmaskarray(img).all()  # A has values, Inf none: every cell black


def test_benchmark_missing_and_nonfinite_lines(data, tmp_path, fake_replay):
    out = tmp_path / "o"
    s = run_benchmark(data, [NAME["Nan"], NAME["A"]], out, max_games=1, progress=False)
    assert s["missing_estimates"] == {NAME["Nan"]: 286, NAME["A"]: 0}
    md = (out / "summary.md").read_text()
    assert f"\nmissing estimates (NaN, scored as a centre-spot guess): {NAME['Nan']} 286 rows\n" in md
    assert "non-finite" not in md
    # left_5 at (0, 5) from a centre-spot guess: 5 m
    assert s["players"]["distance"]["0-10"][NAME["Nan"]]["mean"] == pytest.approx(5.0)


def test_format_summary_lists_only_estimators_with_bad_rows():
    cell = {"mean": 1.5, "median": 1.0, "p90": 2.0, "n": 3, "nonfinite": 0}
    bad = {"mean": None, "median": None, "p90": None, "n": 3, "nonfinite": 2}
    empty = {"mean": None, "median": None, "p90": None, "n": 0, "nonfinite": 0}
    table = {"0": {"x": cell, "y": bad}, "1": {"x": empty, "y": empty}}
    s = {"players": {"pos_count": table, "distance": table}, "ball": {"pos_count": table, "distance": table},
         "speed_ms": {"x": 0.12345, "y": 2.0}, "nonfinite_errors": {"x": 0, "y": 2},
         "missing_estimates": {"x": 4, "y": 0}}
    md = format_summary(s)
    assert md.startswith("\n**non-finite errors** (cells marked nan(k), not averaged): y 2 rows\n"
                         "\nmissing estimates (NaN, scored as a centre-spot guess): x 4 rows\n")
    assert "\n### players: mean error [m] by pos_count\n\n| pos_count | n | x | y |\n|---|---|---|---|\n" in md
    assert "| 0 | 3 | 1.50 | nan(2) |\n| 1 | 0 | - | - |\n" in md
    assert "### ball: mean error [m] by distance" in md
    assert md.endswith("\n### inference speed [ms per observer-cycle]\n\n| x | y |\n|---|---|\n| 0.123 | 2.000 |\n")
    plain = format_summary({k: v for k, v in s.items() if k not in ("nonfinite_errors", "missing_estimates")})
    assert plain.startswith("\n### players")


def test_benchmark_argument_errors(data, tmp_path, fake_replay):
    out = tmp_path / "o"
    with pytest.raises(ValueError, match="^no estimators given$"):
        run_benchmark(data, [], out, progress=False)
    for pair in ((9,), (9, 5, 1), (0, 5), (9, 23), (23, 5), (9, 0)):
        with pytest.raises(ValueError, match=r"^pair must be \(observer, target\) object indices 1\.\.22, got "):
            run_benchmark(data, [NAME["A"]], out, pair=pair, progress=False)
    run_benchmark(data, [NAME["A"]], out, pair=(22, 1), max_games=1, min_n=1, progress=False)  # edges allowed
    with pytest.raises(ValueError, match="^min_n must be >= 1, got 0$"):
        run_benchmark(data, [NAME["A"]], tmp_path / "p", min_n=0, progress=False)
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ValueError, match=r"^no complete episodes in .*empty \(run `ss2d generate` first\)$"):
        run_benchmark(empty, [NAME["A"]], tmp_path / "q", progress=False)
    assert not (tmp_path / "p").exists() and not (tmp_path / "q").exists()


def test_benchmark_without_scored_rows(tmp_path, fake_replay):
    d = tmp_path / "d"
    d.mkdir()
    ep = _episode()
    ep.arrays["play_mode"][:] = PLAY_MODES.index("before_kick_off")
    write_episode(d / "game_00000.npz", ep)
    with pytest.raises(ValueError, match=r"^no scored rows \(no play_on cycles with seen objects\)$"):
        run_benchmark(d, [NAME["A"]], tmp_path / "o", progress=False)
    assert not (tmp_path / "o").exists()


# ================================================================ properties

_finite = st.floats(-200.0, 200.0, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 2000), st.floats(0.0, 200.0), st.floats(0.0, 100.0)), min_size=1,
                max_size=40))
def test_buckets_partition_the_rows(rows):
    """Every row lands in exactly one pos_count bucket and one distance bucket; counts add up."""
    pc = np.array([r[0] for r in rows])
    dist = np.array([r[1] for r in rows])
    err = {"e": np.array([r[2] for r in rows])}
    for values, buckets in ((pc, POS_BUCKETS), (dist, DIST_BUCKETS)):
        t = bucket_table(values, err, buckets)
        assert sum(c["e"]["n"] for c in t.values()) == len(rows)
        total = sum(c["e"]["mean"] * c["e"]["n"] for c in t.values() if c["e"]["n"])
        assert total == pytest.approx(err["e"].sum(), rel=1e-9, abs=1e-9)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(_finite, _finite, _finite, _finite), min_size=1, max_size=20))
def test_position_errors_are_euclidean(rows):
    """For finite estimates the error is the Euclidean distance, symmetric in estimate and truth."""
    pred = np.array([r[:2] for r in rows])
    truth = np.array([r[2:] for r in rows])
    e = position_errors(pred, truth)
    want = [math.dist(p, q) for p, q in zip(pred.tolist(), truth.tolist())]
    np.testing.assert_allclose(e, want, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(position_errors(truth, pred), e, rtol=1e-12, atol=1e-12)
    assert missing_rows(pred) == 0
