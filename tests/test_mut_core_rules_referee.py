"""Known-answer tests for core/referee.py (mutation-driven; spots from the module doc and rcssserver).

Pitch 105 x 68 m (half 52.5 x 34), goal 14.02 m wide (posts at |y| = 7.01), ball radius 0.085 m:
a ball is out once its centre is more than one radius beyond a line. Restart spots: corner
(+-51.5, +-33) (1 m in from both lines), goal kick (+-47, +-9.16), kick-in on the touch line.
"""

from __future__ import annotations

import numpy as np
import pytest

from ss2d_env.core.params import ServerParams
from ss2d_env.core.referee import _DROP_BALL_TIME, _RESTART_CLEAR, PLAY_MODES, SET_PLAY_WAIT, Referee

P = ServerParams()
EDGE_X = 52.5 + 0.085  # ball centre at the goal line plus one radius: still in
EDGE_Y = 34.0 + 0.085


def _state(ball=(0.0, 0.0), ball_vel=(0.5, 0.3)):
    pos = np.zeros((23, 2))
    vel = np.zeros((23, 2))
    pos[0], vel[0] = ball, ball_vel
    return pos, vel


def _playing(last_touch=0):
    r = Referee(P)
    r.play_mode, r.restart_side, r.last_touch, r.cycle = "play_on", None, last_touch, 1234
    return r


def test_initial_state():
    r = Referee(P)
    assert (r.play_mode, r.score, r.cycle, r.mode_cycles, r.restart_side, r.last_touch, r.goal_events) == (
        "before_kick_off", [0, 0], 0, 0, None, 0, [])
    assert "play_on" in PLAY_MODES and "time_over" in PLAY_MODES


def test_half_changes_after_cycle_3000():
    r = Referee(P)
    for cycle, half in ((0, 1), (3000, 1), (3001, 2), (6000, 2)):
        r.cycle = cycle
        assert r.half == half


@pytest.mark.parametrize("mode, kind", [("kick_off_l", "kick_off"), ("kick_in_r", "kick_in"),
                                        ("corner_kick_l", "corner_kick"), ("goal_kick_r", "goal_kick"),
                                        ("free_kick_l", "free_kick")])
def test_may_take_after_the_wait_of_its_kind(mode, kind):
    r = Referee(P)
    r.restart(mode, 0)
    wait = SET_PLAY_WAIT[kind]
    assert wait > 0
    r.mode_cycles = wait - 1
    assert not r.may_take()
    r.mode_cycles = wait
    assert r.may_take()


def test_may_take_without_a_wait_in_play_on():
    r = _playing()
    assert r.may_take()


@pytest.mark.parametrize("mode, set_play", [("play_on", False), ("time_over", False), ("drop_ball", False),
                                            ("before_kick_off", True), ("kick_off_l", True), ("kick_in_r", True),
                                            ("corner_kick_l", True), ("goal_kick_r", True), ("free_kick_l", True)])
def test_set_play_modes(mode, set_play):
    r = Referee(P)
    r.play_mode = mode
    assert r.set_play() is set_play


def test_unclaimed_restart_becomes_play_on_after_drop_ball_time():
    r = Referee(P)
    r.restart("kick_in_l", 0)
    pos, vel = _state(ball=(60.0, 40.0))  # ignored during a set play
    for _ in range(_DROP_BALL_TIME):
        assert r.judge(pos, vel) is None
    assert _DROP_BALL_TIME == 100
    assert r.play_mode == "kick_in_l" and r.mode_cycles == 100 and r.restart_side == 0
    assert r.judge(pos, vel) is None
    assert r.play_mode == "play_on" and r.restart_side is None


def test_ball_on_the_lines_is_in_play():
    r = _playing()
    for ball in ((EDGE_X, 20.0), (-EDGE_X, -20.0), (10.0, EDGE_Y), (10.0, -EDGE_Y)):
        pos, vel = _state(ball=ball)
        assert r.judge(pos, vel) is None
        assert r.play_mode == "play_on" and tuple(pos[0]) == ball


@pytest.mark.parametrize("bx, scorer, event, kick_off, side", [
    (EDGE_X + 0.01, 0, "goal_l", "kick_off_r", 1), (-EDGE_X - 0.01, 1, "goal_r", "kick_off_l", 0)])
def test_goal_scores_and_gives_the_kick_off_to_the_conceding_side(bx, scorer, event, kick_off, side):
    r = _playing()
    pos, vel = _state(ball=(bx, 7.0))  # inside the posts (7.01)
    assert r.judge(pos, vel) == event
    want = [0, 0]
    want[scorer] = 1
    assert r.score == want and r.goal_events == [(1234, scorer)]
    assert r.play_mode == kick_off and r.restart_side == side and r.mode_cycles == 0


@pytest.mark.parametrize("by", [7.01, -7.01, 20.0])
def test_ball_out_beside_the_posts_is_no_goal(by):
    r = _playing(last_touch=0)  # the left side (attacking +x) touched last
    pos, vel = _state(ball=(EDGE_X + 0.01, by))
    assert r.judge(pos, vel) == "goal_kick_r"
    assert r.score == [0, 0] and r.restart_side == 1
    np.testing.assert_allclose(pos[0], (47.0, np.sign(by) * 9.16))
    np.testing.assert_array_equal(vel[0], (0.0, 0.0))


@pytest.mark.parametrize("bx, by, last, mode, side, spot", [
    (EDGE_X + 0.01, 20.0, 1, "corner_kick_l", 0, (51.5, 33.0)),
    (EDGE_X + 0.01, -20.0, 1, "corner_kick_l", 0, (51.5, -33.0)),
    (-EDGE_X - 0.01, 20.0, 0, "corner_kick_r", 1, (-51.5, 33.0)),
    (-EDGE_X - 0.01, -9.0, 1, "goal_kick_l", 0, (-47.0, -9.16)),
])
def test_ball_over_a_goal_line_corner_or_goal_kick(bx, by, last, mode, side, spot):
    r = _playing(last_touch=last)
    pos, vel = _state(ball=(bx, by))
    assert r.judge(pos, vel) == mode
    assert r.play_mode == mode and r.restart_side == side and r.mode_cycles == 0
    np.testing.assert_allclose(pos[0], spot)
    np.testing.assert_array_equal(vel[0], (0.0, 0.0))


@pytest.mark.parametrize("by, last, mode, side", [(EDGE_Y + 0.01, 0, "kick_in_r", 1),
                                                  (-EDGE_Y - 0.01, 1, "kick_in_l", 0)])
def test_ball_over_a_touch_line_is_a_kick_in_on_the_line(by, last, mode, side):
    r = _playing(last_touch=last)
    pos, vel = _state(ball=(-12.5, by))
    assert r.judge(pos, vel) == mode
    assert r.restart_side == side
    np.testing.assert_allclose(pos[0], (-12.5, np.sign(by) * 34.0))
    np.testing.assert_array_equal(vel[0], (0.0, 0.0))


def test_kick_in_spot_is_clipped_to_the_pitch_length():
    # ball past a corner (x within the goal-line radius, y out): kick-in at the corner, x clipped to 52.5
    r = _playing(last_touch=1)
    pos, vel = _state(ball=(52.55, -34.5))
    assert r.judge(pos, vel) == "kick_in_l"
    np.testing.assert_allclose(pos[0], (52.5, -34.0))


@pytest.mark.parametrize("side, goalie, at, spot", [(0, 1, (-50.0, 3.0), (-49.3, 3.0)),
                                                    (1, 12, (50.0, -3.0), (49.3, -3.0))])
def test_goalie_catch_is_a_free_kick_ahead_of_the_goalie(side, goalie, at, spot):
    r = _playing()
    pos, vel = _state()
    pos[goalie] = at
    r.goalie_catch(side, pos, vel, goalie)
    assert r.play_mode == "free_kick_" + "lr"[side] and r.restart_side == side and r.mode_cycles == 0
    np.testing.assert_allclose(pos[0], spot)
    np.testing.assert_array_equal(vel[0], (0.0, 0.0))


def test_clear_opponents_moves_only_the_near_defenders_to_9_15_m():
    r = Referee(P)
    r.restart("corner_kick_l", 0)
    pos, _ = _state(ball=(51.5, 33.0))
    pos[1:] = (0.0, 0.0)
    pos[5] = (50.0, 31.0)  # an attacker of the kicking side: never moved
    pos[12] = (50.0, 30.0)  # a defender 3.354 m away
    pos[13] = (40.0, 20.0)  # a defender far away (17.4 m)
    pos[14] = (51.5, 33.0)  # a defender on the ball: pushed along +x, clipped at x = 54
    before = pos.copy()
    r.clear_opponents(pos)
    d = np.hypot(-1.5, -3.0)
    want12 = (51.5 - 1.5 / d * _RESTART_CLEAR, 33.0 - 3.0 / d * _RESTART_CLEAR)
    np.testing.assert_allclose(pos[12], want12, atol=1e-12)
    assert np.hypot(*(pos[12] - pos[0])) == pytest.approx(9.15)
    np.testing.assert_array_equal(pos[13], before[13])
    np.testing.assert_allclose(pos[14], (54.0, 33.0))
    np.testing.assert_array_equal(pos[1:12], before[1:12])


def test_clear_opponents_of_the_right_side_taker_moves_left_players():
    r = Referee(P)
    r.restart("free_kick_r", 1)
    pos, _ = _state(ball=(0.0, -30.0))
    pos[1:] = (20.0, 0.0)
    pos[3] = (0.0, -32.0)  # 2 m below the ball -> 9.15 m below: y = -39.15, clipped to -37
    pos[20] = (0.0, -31.0)  # a right player: stays
    r.clear_opponents(pos)
    np.testing.assert_allclose(pos[3], (0.0, -37.0))
    np.testing.assert_allclose(pos[20], (0.0, -31.0))


@pytest.mark.parametrize("mode, side", [("kick_off_l", 0), ("play_on", None)])
def test_clear_opponents_not_at_kick_off_nor_without_a_taker(mode, side):
    r = Referee(P)
    r.play_mode, r.restart_side = mode, side
    pos, _ = _state()
    pos[12:] = (1.0, 1.0)
    before = pos.copy()
    r.clear_opponents(pos)
    np.testing.assert_array_equal(pos, before)


def test_kicked_ends_the_set_play_only_for_the_taker():
    r = Referee(P)
    r.restart("kick_in_l", 0)
    r.kicked(1)
    assert r.play_mode == "kick_in_l" and r.restart_side == 0 and r.last_touch == 1
    r.kicked(0)
    assert r.play_mode == "play_on" and r.restart_side is None and r.last_touch == 0
    r.kicked(1)
    assert r.play_mode == "play_on" and r.last_touch == 1


def test_restart_resets_the_mode_clock():
    r = Referee(P)
    r.mode_cycles = 57
    r.restart("goal_kick_r", 1)
    assert (r.play_mode, r.restart_side, r.mode_cycles) == ("goal_kick_r", 1, 0)


def test_clear_opponents_near_the_left_corner_for_the_right_side():
    r = Referee(P)
    r.restart("corner_kick_r", 1)
    pos, _ = _state(ball=(-51.5, 33.0))
    pos[1:] = (0.0, 0.0)
    pos[1] = (-51.5, 33.0)  # on the ball: pushed along +x
    pos[2] = (-52.0, 33.0)  # 0.5 m on the -x side: -51.5 - 9.15 = -60.65, clipped to -54
    pos[3] = (-51.5, 33.5)  # 0.5 m on the +y side: 33 + 9.15 = 42.15, clipped to 37
    pos[4] = (-51.2, 32.6)  # 0.5 m away along (0.6, -0.8): to the ball + 9.15 * (0.6, -0.8)
    pos[12] = (-51.0, 32.0)  # a player of the kicking side: stays
    before = pos.copy()
    r.clear_opponents(pos)
    np.testing.assert_array_equal(pos[0], before[0])  # the ball never moves
    np.testing.assert_allclose(pos[1], (-51.5 + 9.15, 33.0), atol=1e-12)
    np.testing.assert_allclose(pos[2], (-54.0, 33.0), atol=1e-12)
    np.testing.assert_allclose(pos[3], (-51.5, 37.0), atol=1e-12)
    np.testing.assert_allclose(pos[4], (-51.5 + 9.15 * 0.6, 33.0 - 9.15 * 0.8), atol=1e-9)
    np.testing.assert_array_equal(pos[5:], before[5:])


def test_kick_in_spot_is_clipped_at_the_left_end_too():
    r = _playing(last_touch=0)
    pos, vel = _state(ball=(-52.55, 34.5))
    assert r.judge(pos, vel) == "kick_in_r"
    np.testing.assert_allclose(pos[0], (-52.5, 34.0))


def test_goals_add_up():
    r = _playing()
    for _ in range(2):
        r.restart("play_on", None)
        r.play_mode = "play_on"
        pos, vel = _state(ball=(EDGE_X + 0.01, 0.0))
        assert r.judge(pos, vel) == "goal_l"
    assert r.score == [2, 0] and len(r.goal_events) == 2
