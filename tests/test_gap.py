"""The domain-gap report (ss2d_env.realgames.gap): known answers, sim vs sim, real folders, bad input."""

from __future__ import annotations

import gzip
import json
import shutil

import numpy as np
import pytest

from ss2d_env.core.referee import PLAY_MODES
from ss2d_env.realgames import gap
from ss2d_env.realgames.gap import (
    MODE_GROUPS,
    Rows,
    ball_zone,
    compare_rows,
    format_report,
    gap_report,
    mode_group_table,
    run_gap,
    wasserstein1,
    zone_name,
)

from .conftest import DATA


@pytest.fixture(scope="module")
def sim_dir(tmp_path_factory):
    """One tiny simulated game (200 cycles, with communication)."""
    from ss2d_env.study.generate import generate

    out = tmp_path_factory.mktemp("gap_sim")
    generate(1, out, cycles=200, workers=1, progress=False, seed=0)
    return out


@pytest.fixture(scope="module")
def real_game(tmp_path_factory):
    """A real game folder (the layout of shared/data/helios_games/gameN) holding the 200-frame log slice."""
    game = tmp_path_factory.mktemp("gap_games") / "game1"
    (game / "raw").mkdir(parents=True)
    shutil.copy(DATA / "game1_first200.rcg.gz", game / "raw" / "game.rcg.gz")
    return game


def _rows(truth_x, *, zone_ball=None, mask=None, vel_known=None, mode=None, hearing=False) -> Rows:
    """Rows with teammate 2 (own-order column 2) at x = truth_x and the ball at ``zone_ball`` positions."""
    r = len(truth_x)
    truth = np.zeros((r, 23, 2), np.float32)
    truth[:, 2, 0] = truth_x
    if zone_ball is not None:
        truth[:, 0] = zone_ball
    m = np.zeros((r, 23), bool)
    m[:, 2] = True if mask is None else mask
    own = np.zeros((r, 23), bool)
    own[:, 5] = True
    vk = np.zeros((r, 23), bool)
    vk[:, 2] = True if vel_known is None else vel_known
    return Rows(truth=truth, mask=m, own=own, pos_count=np.zeros((r, 23), np.int16), heard=np.zeros((r, 23), bool),
                vel_known=vk, speed=np.zeros((r, 23), np.float32), body_known=vk.copy(),
                body_count=np.zeros((r, 23), np.int16), slot_error=np.zeros((r, 23), np.float32),
                zone=ball_zone(truth[:, 0, 0], truth[:, 0, 1]),
                mode=np.zeros(r, np.int8) if mode is None else np.asarray(mode, np.int8),
                hearing=np.full(r, hearing), games=1, cycles=r)


def _find(report, name, group="teammates", unum=2, zone=None, mode=None):
    hits = [f for f in report["features"] if (f["name"], f["group"], f["unum"], f["zone"], f["mode"])
            == (name, group, unum, zone, mode)]
    assert len(hits) == 1
    return hits[0]


# ---------------------------------------------------------------------------------------------- known answers

def test_wasserstein1_known_answers():
    assert wasserstein1([0, 1, 2], [1, 2, 3]) == pytest.approx(1.0)  # a shift by 1
    assert wasserstein1([0], [5]) == pytest.approx(5.0)
    assert wasserstein1([0, 0, 1], [0, 1, 1]) == pytest.approx(1 / 3)  # 1/3 of the mass moves by 1
    # quantiles 0|10|20|30 vs 5|5|15|15: 5 + 5 + 5 + 15, a quarter each
    assert wasserstein1([0, 10, 20, 30], [5, 15]) == pytest.approx(7.5)
    assert wasserstein1([3, 1, 2], [2, 3, 1]) == 0.0
    with pytest.raises(ValueError):
        wasserstein1([], [1.0])


def test_wasserstein1_matches_scipy_when_installed():
    stats = pytest.importorskip("scipy.stats")
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=300), rng.exponential(size=170)
    assert wasserstein1(a, b) == pytest.approx(stats.wasserstein_distance(a, b), rel=1e-12)


def test_ball_zones_and_mode_groups():
    assert zone_name(ball_zone(-52.5, -34.0)) == "x0y0"
    assert zone_name(ball_zone(52.5, 34.0)) == "x5y3"  # the far corner is in the last zone
    assert zone_name(ball_zone(0.1, 0.1)) == "x3y2"
    assert zone_name(ball_zone(-17.6, -17.1)) == "x1y0"  # zone x1: [-35, -17.5), y0: [-34, -17)
    assert zone_name(ball_zone(-60.0, 40.0)) == "x0y3"  # outside the pitch: the edge zone
    left, right = mode_group_table("l"), mode_group_table("r")
    group = {name: MODE_GROUPS[left[i]] for i, name in enumerate(PLAY_MODES)}
    assert group["play_on"] == "play_on"
    assert group["kick_in_l"] == group["corner_kick_l"] == group["free_kick_l"] == "own_set_play"
    assert group["goal_kick_r"] == "opp_set_play"
    assert group["foul_charge_l"] == "opp_set_play"  # the left team fouled: the right team's free kick
    assert group["kick_off_l"] == group["other"] == group["drop_ball"] == "kick_off_other"
    assert MODE_GROUPS[right[PLAY_MODES.index("kick_in_r")]] == "own_set_play"


def test_known_answers_on_synthetic_rows():
    corner, far = (-50.0, -30.0), (50.0, 30.0)  # zones x0y0 and x5y3
    sim = _rows([0.0, 10.0, 20.0, 30.0], zone_ball=[corner, corner, far, far], vel_known=[True, True, False, False],
                mode=[0, 0, 1, 3])
    real = _rows([5.0, 15.0, 99.0], zone_ball=[far, far, far], mask=[True, True, False], mode=[0, 2, 2])
    rep = compare_rows(sim, real)
    x = _find(rep, "x")
    assert x["units"] == "m" and x["w1"] == pytest.approx(7.5)
    assert (x["mean_sim"], x["mean_real"], x["n_sim"], x["n_real"]) == (15.0, 10.0, 4, 2)  # 99 is masked out
    z = _find(rep, "x", zone="x5y3")
    assert (z["mean_sim"], z["n_sim"], z["mean_real"]) == (25.0, 2, 10.0)
    assert z["w1"] == pytest.approx(15.0)  # 20|30 vs 5|15: 15 each
    assert _find(rep, "x", zone="x0y0")["mean_real"] is None and _find(rep, "x", zone="x0y0")["w1"] is None
    assert _find(rep, "x", mode="play_on")["mean_sim"] == 5.0
    v = _find(rep, "vel_known")
    assert (v["units"], v["mean_sim"], v["mean_real"], v["w1"]) == ("share", 0.5, 1.0, 0.5)
    on = _find(rep, "play_mode", group="all", unum=None, mode="play_on")
    assert (on["mean_sim"], on["mean_real"], on["w1"]) == (0.5, pytest.approx(1 / 3), pytest.approx(1 / 6))
    own = _find(rep, "play_mode", group="all", unum=None, mode="own_set_play")
    assert (own["mean_sim"], own["mean_real"], own["w1"]) == (0.25, 0.0, 0.25)
    heard = _find(rep, "heard")
    assert heard["w1"] is None and heard["mean_sim"] is None and "not available" in heard["note"]
    assert rep["real"]["hearing"] is False
    assert _find(rep, "known")["mean_real"] == pytest.approx(2 / 3)  # one row of three was never seen
    json.dumps(rep, allow_nan=False)
    assert rep["summary"]["min_rows"] == gap.MIN_ROWS and rep["summary"]["worst"] == {}  # too few rows


# ---------------------------------------------------------------------------------------------- on episodes

def test_sim_vs_sim_of_the_same_folder_is_zero(sim_dir):
    rep = gap_report([str(sim_dir)], [str(sim_dir)])
    assert rep["sim"]["games"] == rep["real"]["games"] == 1
    assert rep["sim"]["rows"] == 201 * 5 and rep["observers"] == ["l_5", "l_9", "l_10", "r_5", "r_9"]
    assert rep["sim"]["hearing"] is True
    ws = [f["w1"] for f in rep["features"] if f["w1"] is not None]
    assert len(ws) > 500 and max(ws) == 0.0
    for f in rep["features"]:
        assert f["mean_sim"] == f["mean_real"] and f["n_sim"] == f["n_real"]
    names = {f["name"] for f in rep["features"]}
    assert names >= {"x", "y", "pos_count", "known", "heard", "vel_known", "speed", "body_known", "body_count",
                     "slot_error", "play_mode"}
    assert _find(rep, "heard", "teammates", None)["mean_sim"] > 0.0  # the simulated games were heard
    assert set(rep["summary"]["position_w1"]) == {"ball", "teammates", "opponents"}
    text = json.dumps(rep, allow_nan=False)
    assert json.loads(text)["features"][0]["name"] == "x"
    md = format_report(rep)
    assert "## Per-unum positions and pos_count: opponents" in md and "## Largest gaps" in md


def test_rows_are_the_training_rows(sim_dir):
    pytest.importorskip("torch")
    from estimators.learned.features import SCALE
    from estimators.learned.train import game_tensors
    from ss2d_env.io.episodes import episode_paths, read_episode

    path = episode_paths(sim_dir)[0]
    obs = [5, 16]
    rows = gap.rows_from_episode(read_episode(path), obs)
    x, y, m = game_tensors(path, obs)
    n = x.shape[0]
    assert np.array_equal(rows.mask.reshape(2, n, 23), m.transpose(1, 0, 2))
    np.testing.assert_allclose(rows.truth.reshape(2, n, 23, 2), (y * SCALE).transpose(1, 0, 2, 3), atol=1e-4)
    np.testing.assert_array_equal(rows.pos_count.reshape(2, n, 23), np.rint(x[..., 2] * 30).transpose(1, 0, 2))


def test_real_game_folder_is_converted_like_from_rcg(sim_dir, real_game, tmp_path):
    from ss2d_env.realgames.check_hear import model_heard_logs
    from ss2d_env.study.generate import generate_from_rcg

    eps = tmp_path / "eps"
    generate_from_rcg(real_game, eps, hearing=model_heard_logs)
    direct = gap_report([sim_dir], [real_game])
    via = gap_report([sim_dir], [eps])
    parent = gap_report([sim_dir], [real_game.parent])  # a folder of game folders
    assert direct["real"]["games"] == 1 and direct["real"]["rows"] == 200 * 5
    assert direct["real"]["hearing"] is False  # --from-rcg episodes carry no hearing
    for other in (via, parent):
        assert [f["mean_real"] for f in other["features"]] == [f["mean_real"] for f in direct["features"]]
        assert [f["w1"] for f in other["features"]] == [f["w1"] for f in direct["features"]]
    assert any(f["w1"] for f in direct["features"])


def test_max_games_and_observers(sim_dir, real_game):
    rep = gap_report(sim_dir, real_game, observers=["l_9", 20], max_games=1)
    assert rep["observers"] == ["l_9", "r_9"] and rep["sim"]["rows"] == 201 * 2
    with pytest.raises(ValueError, match="max_games"):
        gap_report(sim_dir, real_game, max_games=0)
    with pytest.raises(ValueError, match="l_12"):
        gap_report(sim_dir, real_game, observers=["l_12"])
    with pytest.raises(ValueError, match="distinct"):
        gap_report(sim_dir, real_game, observers=["l_9", 9])


# ---------------------------------------------------------------------------------------------- bad input

def _one_line_naming(exc_info, path) -> None:
    msg = str(exc_info.value)
    assert str(path) in msg and "\n" not in msg


def test_bad_inputs_name_the_path(sim_dir, real_game, tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    for bad in (empty, tmp_path / "missing"):
        with pytest.raises(ValueError) as e:
            gap_report([sim_dir], [bad])
        _one_line_naming(e, bad)
    no_log = tmp_path / "no_log"
    no_log.mkdir()
    shutil.copy(DATA / "game0_truth_first200.npz", no_log / "truth.npz")
    with pytest.raises(ValueError, match="game log") as e:
        gap_report([sim_dir], [no_log])
    _one_line_naming(e, no_log)
    # a corrupt episode: its npz cut short
    corrupt = tmp_path / "corrupt"
    corrupt.mkdir()
    for p in sim_dir.glob("game_00000.*"):
        shutil.copy(p, corrupt / p.name)
    npz = corrupt / "game_00000.npz"
    npz.write_bytes(npz.read_bytes()[:1000])
    with pytest.raises(ValueError) as e:
        gap_report([corrupt], [real_game])
    _one_line_naming(e, npz)
    # a corrupt game log: not gzip, and a gzip whose text is not a game log
    for name, data in (("notgz", b"this is not gzip data"), ("garbage", gzip.compress(b"ULG6\n(show 1 ((b) 1 2\n"))):
        game = tmp_path / name
        (game / "raw").mkdir(parents=True)
        (game / "raw" / "game.rcg.gz").write_bytes(data)
        with pytest.raises(ValueError) as e:
            gap_report([sim_dir], [game])
        _one_line_naming(e, game / "raw" / "game.rcg.gz")


def test_run_gap_prints_and_writes(sim_dir, real_game, tmp_path, capsys):
    out = tmp_path / "out"
    assert run_gap(str(sim_dir), [str(real_game)], out=str(out)) == 0
    md = capsys.readouterr().out
    assert md.startswith("# Domain gap") and md == (out / "gap.md").read_text()
    rep = json.loads((out / "gap.json").read_text())
    assert rep["real"]["games"] == 1 and rep["features"]
    assert (out / "gap.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(out.glob(".tmp-*"))
    assert run_gap(sim_dir, real_game, as_json=True, observers=["l_9"]) == 0
    printed = capsys.readouterr().out
    assert json.loads(printed)["observers"] == ["l_9"] and printed.count("\n") == 1
    with pytest.raises(ValueError, match="input"):
        run_gap(sim_dir, real_game, out=sim_dir)
