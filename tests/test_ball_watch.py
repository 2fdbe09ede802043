"""Sees that show the ball (realgames/ball_watch.py): a synthetic see file by hand, a short simulated game."""

from __future__ import annotations

import csv
import gzip
from pathlib import Path

import numpy as np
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


class ScriptedMatch:
    """A stand-in for ``core.match.Match`` (monkeypatched in): four scripted steps, known answers by hand.

    Object i (1..22) has tracker row i - 1. After step t (0..3), every row holds the counts:
    players' columns ``PLAYERS[t]``, the ball's ``BALL[t]`` (its vel_count ``BALL_VEL[t]``), the
    row's own column ``SELF`` (never to be counted); the play mode is ``MODES[t]``; the 20 field
    players see at every step, the goalies (1, 12) never, and player 2 not at step 3.
    """

    PLAYERS = (0, 1, 2, 1)  # one heard update (step 3); rows 1-2: two seen, one heard
    BALL = (0, 0, 1, 0)
    BALL_VEL = (0, 0, 0, 1)
    SELF = 1
    MODES = ("play_on", "free_kick_l", "play_on", "play_on")
    made: list = []  # (max_cycles, seed) of each match made

    def __init__(self, config, seed=None):
        ScriptedMatch.made.append((config.max_cycles, seed))
        self.steps = min(config.max_cycles, len(self.PLAYERS))
        self.t = -1
        self.tracker = type("T", (), {})()
        self.tracker.rows = lambda obs: np.asarray(obs) - 1
        self.tracker.pos_count = np.full((22, 23), -1)
        self.tracker.counts = [None, None, np.full((22, 23), -1)]
        self.referee = type("R", (), {"play_mode": "before_kick_off"})()
        self.saw = np.zeros(23, dtype=bool)

    @property
    def done(self) -> bool:
        """All scripted steps played (or max_cycles)."""
        return self.t + 1 >= self.steps

    def step(self) -> None:
        """The next scripted cycle."""
        self.t += 1
        t = self.t
        self.tracker.pos_count[:] = self.PLAYERS[t]
        self.tracker.pos_count[:, 0] = self.BALL[t]
        self.tracker.pos_count[np.arange(22), np.arange(1, 23)] = self.SELF
        self.tracker.counts[2][:, 0] = self.BALL_VEL[t]
        self.referee.play_mode = self.MODES[t]
        self.saw[:] = True
        self.saw[[0, 1, 12]] = False
        if t == 3:
            self.saw[2] = False


@pytest.fixture
def scripted(monkeypatch):
    """``core.match.Match`` replaced by :class:`ScriptedMatch` (its log of matches emptied)."""
    import ss2d_env.core.match as match_module

    monkeypatch.setattr(match_module, "Match", ScriptedMatch)
    monkeypatch.setattr(ScriptedMatch, "made", [])
    return ScriptedMatch


def test_simulated_shares_by_hand_on_a_scripted_match(scripted):
    # play_on steps 0, 2, 3 (step 1 is a free kick: left out)
    #   step 0: 20 sees, ball pos_count 0 -> 20 show it, vel_count 0 -> 20 with velocity
    #   step 2: 20 sees, ball at 1 -> none shown
    #   step 3: 19 sees (player 2 does not see), ball at 0 -> 19 shown (player 2's 0 is not a see),
    #           vel_count 1 -> none with velocity
    # the goalies (1, 12) never see and are not field players anyway
    st = simulated_ball_watch(games=2, cycles=4, seed=7)
    assert st["sees"] == 2 * 59
    assert st["ball"] == pytest.approx(39 / 59) and st["ball_velocity"] == pytest.approx(20 / 59)
    assert scripted.made == [(4, 7), (4, 8)]  # seeds seed, seed + 1; max_cycles = cycles


def test_one_cycle_is_enough_and_defaults(scripted):
    st = simulated_ball_watch(cycles=1, seed=3)  # step 0 only: 20 sees, all show the ball and its velocity
    assert st == {"sees": 20, "ball": 1.0, "ball_velocity": 1.0}
    assert scripted.made == [(1, 3)]
    simulated_ball_watch()
    assert scripted.made[1:] == [(3000, 100)]  # one game of 3000 cycles, seed 100 (the signature's defaults)


def test_no_sees_in_play_on_is_refused(scripted, monkeypatch):
    monkeypatch.setattr(ScriptedMatch, "MODES", ("kick_off_l",) * 4)
    with pytest.raises(ValueError, match="^no sees in play_on"):
        simulated_ball_watch(cycles=4)


def test_real_mean_sums_sees_and_averages_shares(tmp_path):
    # l_5: 2 sees, ball in both, velocity in one; l_9: 4 sees, ball in one, no velocity
    _see(tmp_path / "see_l_5.csv.gz", [(1, 0, "ball", "0.1"), (2, 0, "ball", "")])
    _see(tmp_path / "see_l_9.csv.gz", [(1, 0, "ball", ""), (2, 0, "player", ""), (3, 0, "player", ""),
                                       (4, 0, "player", "")])
    res = real_ball_watch(tmp_path)
    assert res["observers"]["l_5"] == {"sees": 2, "ball": 1.0, "ball_velocity": 0.5}
    assert res["mean"] == {"sees": 6, "ball": pytest.approx(0.625), "ball_velocity": pytest.approx(0.25)}


def test_stopped_rows_are_skipped_not_the_end(tmp_path):
    # a stopped see between two in play: the later one still counts
    path = _see(tmp_path / "see_r_5.csv.gz", [(1, 0, "ball", ""), (2, 1, "ball", "0.1"), (3, 0, "ball", "0.2")])
    assert see_file_ball_watch(path) == {"sees": 2, "ball": 1.0, "ball_velocity": 0.5}


def test_missing_see_files_are_named(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"see_\{l_5,l_9,l_10,r_5,r_9\}\.csv\.gz"):
        real_ball_watch(tmp_path)


def test_a_cut_short_or_foreign_see_file_is_one_clear_error(tmp_path):
    whole = gzip.compress(b"frame,cycle,stopped,obj,dist,dist_chg\n"
                          + b"".join(b"%d,%d,0,ball,10.0,0.1\n" % (f, f) for f in range(3000)))
    cut = tmp_path / "see_l_9.csv.gz"
    cut.write_bytes(whole[: len(whole) // 2])
    with pytest.raises(ValueError, match=r"see_l_9.csv.gz: unreadable see file"):
        see_file_ball_watch(cut)
    cut.write_bytes(b"\x1f\x8bnot really")
    with pytest.raises(ValueError, match="unreadable see file"):
        see_file_ball_watch(cut)
    with pytest.raises(FileNotFoundError):
        see_file_ball_watch(tmp_path / "see_r_9.csv.gz")
