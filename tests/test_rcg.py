"""rcssserver game logs: reading the real game, writing ours, round trip, sensor replay, bad files."""

from __future__ import annotations

import gzip
import shutil

import numpy as np
import pytest

from ss2d_env.core.match import MatchConfig
from ss2d_env.io.episodes import record_game
from ss2d_env.io.rcg import PLAYER_FIELDS, RcgError, episode_frames, read_rcg, write_rcg
from ss2d_env.realgames.check_sensor import check_sensor

from .conftest import DATA, shared_file


def test_read_real_game_slice():
    header, frames = read_rcg(DATA / "game1_first200.rcg.gz")
    frames = list(frames)
    assert header.version == 6 and header.teams == ("HELIOS_L", "HELIOS_R")
    assert header.server_param["ball_decay"] == 0.94 and len(header.player_types) == 18
    assert len(frames) == 200 and frames[0].cycle == 1 and frames[0].play_mode == "kick_off_l"
    p = frames[0].players
    assert p.shape == (22, len(PLAYER_FIELDS)) and np.isfinite(p[:, :6]).all()
    # ((l 1) 0 0x9 -49.0911 -0.0661 -0.0365 -0.0264 -54.193 -13 (v h 180) ...)
    assert tuple(p[0, :6]) == (-49.0911, -0.0661, -0.0365, -0.0264, -54.193, -13.0)
    assert p[0, PLAYER_FIELDS.index("view_width")] == 180 and p[0, PLAYER_FIELDS.index("state")] == 0x9


def test_full_real_game_matches_truth_npz():
    path = shared_file("helios_games", "game1", "raw", "game.rcg.gz")
    truth = np.load(shared_file("helios_games", "game1", "truth.npz"), allow_pickle=True)
    _, frames = read_rcg(path)
    frames = list(frames)
    assert len(frames) == len(truth["cycle"])
    fields = list(truth["player_fields"])
    players = np.array([f.players for f in frames])
    for name in ("x", "y", "vx", "vy", "body", "neck", "view_width", "focus_dist", "focus_dir"):
        np.testing.assert_array_equal(players[..., PLAYER_FIELDS.index(name)],
                                      truth["players"][..., fields.index(name)])
    np.testing.assert_array_equal(np.array([f.ball for f in frames]), truth["ball"])
    assert [f.play_mode for f in frames] == list(truth["playmode"])
    assert [f.stopped for f in frames] == list(truth["stopped"])


def test_write_read_round_trip(tmp_path):
    ep = record_game(MatchConfig(max_cycles=80), seed=3)
    path = tmp_path / "match.rcg"
    assert write_rcg(path, episode_frames(ep), teams=("A", "B"), server_param=ep.meta["params"]) == 80
    header, frames = read_rcg(path)
    frames = list(frames)
    assert header.teams == ("A", "B") and len(frames) == 80
    a = ep.arrays
    pos = np.array([f.players[:, :2] for f in frames])
    np.testing.assert_allclose(pos, a["pos"][1:, 1:], atol=5e-5)
    np.testing.assert_allclose(np.array([f.ball[:2] for f in frames]), a["pos"][1:, 0], atol=5e-5)
    widths = np.array([f.players[:, PLAYER_FIELDS.index("view_width")] for f in frames])
    np.testing.assert_array_equal(widths, np.array([60.0, 120.0, 180.0])[a["view_width"][1:, 1:]])
    body = np.deg2rad(np.array([f.players[:, 4] for f in frames]))
    assert np.abs(np.angle(np.exp(1j * (body - a["body"][1:, 1:])))).max() < 1e-4


def test_sensor_replay_of_the_real_game_slice(tmp_path):
    (tmp_path / "raw").mkdir()
    shutil.copy(DATA / "game1_first200.rcg.gz", tmp_path / "raw" / "game.rcg.gz")
    shutil.copy(DATA / "game1_see_l_9_first200.csv.gz", tmp_path / "see_l_9.csv.gz")
    r = check_sensor(tmp_path)
    assert r["messages"] > 100 and r["object_lists"] == 1.0 and r["dist"] == 1.0
    assert r["dir"] > 0.998 and r["chg"] > 0.995 and r["bodyhead"] > 0.995


def test_sensor_replay_of_the_full_real_game():
    r = check_sensor(shared_file("helios_games", "game1"))
    assert r["messages"] > 20000
    assert r["object_lists"] > 0.999 and r["dist"] > 0.9999
    for cls in ("dir", "chg", "bodyhead"):
        assert r[cls] > 0.999, cls


def test_bad_logs(tmp_path):
    empty = tmp_path / "empty.rcg"
    empty.write_text("")
    with pytest.raises(RcgError, match="empty"):
        read_rcg(empty)
    wrong = tmp_path / "wrong.rcg"
    wrong.write_text("ULG3\n")
    with pytest.raises(RcgError, match="ULG4/ULG5/ULG6"):
        read_rcg(wrong)
    lines = gzip.open(DATA / "game1_first200.rcg.gz", "rt").read().splitlines(keepends=True)
    k = next(i for i, ln in enumerate(lines) if ln.startswith("(show 5 "))
    lines[k] = lines[k].replace("((b) ", "((b) x")  # a ball with a missing number
    bad = tmp_path / "bad.rcg"
    bad.write_text("".join(lines))
    with pytest.raises(RcgError, match=f"line {k + 1}"):
        list(read_rcg(bad)[1])
    stats = {}
    frames = list(read_rcg(bad, tolerant=True, stats=stats)[1])
    assert stats["bad_lines"] == 1 and len(frames) == 199
    trunc = tmp_path / "trunc.rcg.gz"
    trunc.write_bytes((DATA / "game1_first200.rcg.gz").read_bytes()[:40000])
    with pytest.raises(RcgError, match="corrupt or truncated"):
        list(read_rcg(trunc)[1])


def test_compare_beliefs_cli(tmp_path):
    import json
    import subprocess
    import sys

    game = tmp_path / "game"
    (game / "raw").mkdir(parents=True)
    shutil.copy(DATA / "game1_first200.rcg.gz", game / "raw" / "game.rcg.gz")
    shutil.copy(DATA / "game1_see_l_9_first200.csv.gz", game / "see_l_9.csv.gz")
    shutil.copy(DATA / "game1_belief_l_9_first200.csv.gz", game / "belief_l_9.csv.gz")
    out = tmp_path / "out"
    subprocess.run([sys.executable, "-m", "ss2d_env.cli", "rcg", "compare-beliefs", str(game), "--observers", "l_9",
                    "--estimators", "last_seen,helios,kalman", "--out", str(out)], check=True, capture_output=True,
                   timeout=300)
    s = json.loads((out / "summary.json").read_text())
    cell = s["players"]["pos_count"]["0"]
    assert set(cell) == {"real_belief", "last_seen", "helios", "kalman"}
    assert cell["real_belief"]["n"] == cell["helios"]["n"] > 100
    assert 0.0 < cell["real_belief"]["mean"] < 5.0
    table = s["players"]["pos_count"]
    mean = {b: {k: table[b][k]["mean"] for k in table[b]} for b in ("0", "1", "2", "3", "6-10")}
    # seen this cycle (the real belief's pos_count 0): nothing to dead-reckon, helios = last seen
    assert abs(mean["0"]["helios"] - mean["0"]["last_seen"]) < 0.05
    # unseen for 1-3 cycles: librcsc's dead reckoning beats standing still
    for b in ("1", "2", "3"):
        assert mean[b]["helios"] < mean[b]["last_seen"], b
    # the older the information, the larger the error
    ls = [mean[b]["last_seen"] for b in ("0", "1", "2", "3", "6-10")]
    assert ls == sorted(ls)


def test_generate_from_rcg_and_replay(tmp_path):
    from ss2d_env.io.episodes import read_episode, replay_observations
    from ss2d_env.study.generate import generate_from_rcg

    (tmp_path / "logs").mkdir()
    shutil.copy(DATA / "game1_first200.rcg.gz", tmp_path / "logs" / "g.rcg.gz")
    res = generate_from_rcg(tmp_path / "logs", tmp_path / "eps", parts=2)
    assert res["episodes"] == 2
    ep = read_episode(tmp_path / "eps" / "game_00000.npz")
    assert ep.cycles == 99 and ep.meta["team_names"] == ["HELIOS_L", "HELIOS_R"]
    rep = replay_observations(ep, [9])
    assert (rep["counts"][-1, 0, 0] < 1000).sum() > 10  # left_9 has seen most objects


def test_rcg_replay_cli_and_params(tmp_path):
    import json
    import subprocess
    import sys

    header, _ = read_rcg(DATA / "game1_first200.rcg.gz")
    p = header.params()
    assert p.ball_decay == 0.94 and p.half_time == 300 and p.unum_far_length == 20.0
    out = tmp_path / "out"
    subprocess.run([sys.executable, "-m", "ss2d_env.cli", "rcg", "replay", str(DATA / "game1_first200.rcg.gz"),
                    "--observers", "l_9,r_9", "--out", str(out), "--min-n", "5"], check=True, capture_output=True,
                   timeout=300)
    s = json.loads((out / "summary.json").read_text())
    assert s["config"]["observers"] == [9, 20] and s["players"]["pos_count"]["0"]["helios"]["n"] > 100
    bad = subprocess.run([sys.executable, "-m", "ss2d_env.cli", "rcg", "replay", str(DATA / "see_main_slice.jsonl.gz"),
                          "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "ULG4/ULG5/ULG6" in bad.stderr


def test_ulg5_style_lines_without_focus_point(tmp_path):
    import re

    lines = gzip.open(DATA / "game1_first200.rcg.gz", "rt").read().splitlines(keepends=True)
    out = ["ULG5\n"] + [re.sub(r" \(fp [^()]*\)| \(c [^()]*\)| \(f [lr] \d+\)", "", ln) for ln in lines[1:60]]
    path = tmp_path / "v5.rcg"
    path.write_text("".join(out))
    header, frames = read_rcg(path)
    frames = list(frames)
    assert header.version == 5 and len(frames) > 10
    assert np.isfinite(frames[0].players[:, :6]).all()
    assert (frames[0].players[:, PLAYER_FIELDS.index("focus_dist")] == 0).all()
