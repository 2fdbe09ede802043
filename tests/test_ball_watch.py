"""Sees that show the ball (realgames/ball_watch.py): a synthetic see file by hand, a short simulated game."""

from __future__ import annotations

import csv
import gzip
from pathlib import Path

import pytest

from ss2d_env.realgames.ball_watch import real_ball_watch, see_file_ball_watch, simulated_ball_watch

GAME0 = Path(__file__).resolve().parents[2] / "shared" / "data" / "helios_games" / "game0"


def _see(path: Path, rows) -> Path:
    with gzip.open(path, "wt", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["frame", "cycle", "stopped", "obj", "dist", "dist_chg"])
        for cycle, stopped, obj, chg in rows:
            w.writerow([cycle, cycle, stopped, obj, 10.0, chg])
    return path


def test_shares_of_a_see_file_by_hand(tmp_path):
    # cycles 1..4 in play: ball with velocity in 1, without in 2, none in 3 (a player only),
    # with velocity in 4; cycle 5 is a stopped frame (left out)
    path = _see(tmp_path / "see_l_9.csv.gz", [
        (1, 0, "player", ""), (1, 0, "ball", "0.1"), (2, 0, "ball", ""), (3, 0, "player", "0"),
        (4, 0, "ball", "-0.2"), (5, 1, "ball", "0.3")])
    st = see_file_ball_watch(path)
    assert st == {"sees": 4, "ball": 0.75, "ball_velocity": 0.5}
    res = real_ball_watch(tmp_path)
    assert list(res["observers"]) == ["l_9"] and res["mean"]["ball"] == 0.75


def test_bad_see_files_name_the_problem(tmp_path):
    with pytest.raises(ValueError, match="no see rows"):
        see_file_ball_watch(_see(tmp_path / "see_l_5.csv.gz", [(1, 2, "ball", "")]))
    with pytest.raises(ValueError, match=r"see_l_9.csv.gz:3"):
        see_file_ball_watch(_see(tmp_path / "see_l_9.csv.gz", [(1, 0, "ball", ""), ("x", 0, "ball", "")]))
    with pytest.raises(FileNotFoundError, match="see_"):
        real_ball_watch(tmp_path / "none")


@pytest.mark.skipif(not GAME0.exists(), reason="the real games are in ../shared/data (not in a fresh clone)")
def test_real_helios_players_watch_the_ball():
    st = real_ball_watch(GAME0)["mean"]
    assert 0.75 < st["ball"] < 0.9 and 0.4 < st["ball_velocity"] < 0.6


def test_simulated_players_watch_the_ball():
    st = simulated_ball_watch(games=1, cycles=300, seed=2)
    assert st["sees"] > 1000
    assert 0.6 < st["ball"] <= 1.0 and 0.3 < st["ball_velocity"] < st["ball"]
    with pytest.raises(ValueError, match="games and cycles"):
        simulated_ball_watch(games=1, cycles=0)
