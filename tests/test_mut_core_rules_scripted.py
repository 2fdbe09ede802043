"""Known-answer tests for core/teams/scripted.py (mutation-driven): the documented rules by hand.

Own frame of a team: it attacks +x. View width from the ball distance (narrow within 15 m,
wide beyond 30 m), neck swinging to the other side after each see with amplitude
``clip(90 - half_cone / 2, 30, 75)``, halved when the ball is within 10 m.
"""

from __future__ import annotations

import numpy as np
import pytest

from ss2d_env.core.commands import CATCH, KICK, TURN
from ss2d_env.core.params import ServerParams
from ss2d_env.core.teams.scripted import STYLES, ScriptedTeam, TeamPair, TeamView

P = ServerParams()


def _pair(left="possession", right="pressing"):
    return TeamPair((ScriptedTeam(left, P), ScriptedTeam(right, P)))


def test_unknown_style_names_the_known_ones():
    known = r"\['counter', 'possession', 'pressing'\]"
    tail = r" or style:PATH \(a fitted style\)$"
    with pytest.raises(ValueError, match=r"^unknown team style 'tiki'; known: " + known + tail):
        ScriptedTeam("tiki", P)
    assert ScriptedTeam(STYLES["counter"], P).style.name == "counter"


def test_kickoff_positions_stay_in_the_own_half():
    pos = ScriptedTeam("possession", P).kickoff_positions()
    assert pos.shape == (11, 2)
    assert pos[0, 0] == pytest.approx(-45.0)  # goalie home -50 * 0.9
    assert pos[9, 0] == -1.0 and pos[8, 0] == -1.0  # forwards at +6 / +2 pulled back to -1 m
    assert pos[6, 0] == pytest.approx(-22.0 * 0.9)
    np.testing.assert_array_equal(pos[:, 1], np.asarray(STYLES["possession"].formation)[:, 1])


@pytest.mark.parametrize("dist, width", [(5.0, 0), (15.0, 0), (15.5, 1), (30.0, 1), (30.5, 2)])
def test_view_width_from_the_ball_distance(dist, width):
    req, _ = _pair().view_and_neck(np.full(22, dist), np.zeros(22), np.ones(22, dtype=int), np.zeros(22, bool))
    assert (req == width).all()


def test_neck_swings_to_the_other_side_after_each_see():
    pair = _pair()
    width = np.array([0, 1, 2] + [1] * 19)  # half cones 30 / 60 / 90 deg -> amplitudes 75 / 60 / 45
    far = np.full(22, 20.0)
    _, nm = pair.view_and_neck(far, np.zeros(22), width, np.zeros(22, bool))
    np.testing.assert_allclose(nm[:3], (75.0, 60.0, 45.0))  # no see yet: the first side (+)
    _, nm = pair.view_and_neck(far, np.full(22, 10.0), width, np.ones(22, bool))
    np.testing.assert_allclose(nm[:3], (-85.0, -70.0, -55.0))  # swung: target -amp, moment from +10 deg
    near = np.full(22, 5.0)
    _, nm = pair.view_and_neck(near, np.zeros(22), width, np.zeros(22, bool))
    np.testing.assert_allclose(nm[:3], (-37.5, -30.0, -22.5))  # ball within 10 m: half amplitude


def test_goalie_target_follows_the_ball_and_a_shot():
    pair = _pair()
    opp = np.zeros((2, 11, 2))
    ball = np.array([[0.0, 8.0], [-45.0, 30.0]])
    t = pair.targets(ball, opp)
    # x = -50.5 + clip((bx + 40) * 0.05, 0, 3): -48.5 and -50.5; y = clip(by / 4, -6, 6): 2 and 6
    np.testing.assert_allclose(t[:, 0], [(-48.5, 2.0), (-50.5, 6.0)])
    # a shot (vx < -0.5 from x < -20): to where the ball crosses the goalie's line, if within 9 m
    ball = np.array([[-30.0, 5.0], [-30.0, 5.0]])
    vel = np.array([[-2.0, 0.2], [-2.0, -0.3]])
    t = pair.targets(ball, opp, vel)
    # goalie x = -50.5 + 0.5 = -50, 20 m from the ball; cross y = 5 + vy * 20 / 2: 7.0 and 2.0, |y| < 9
    np.testing.assert_allclose(t[:, 0], [(-50.0, 7.0), (-50.0, 2.0)])
    vel = np.array([[-2.0, 0.5], [-0.4, 0.2]])  # crosses at y = 10: too wide; vx -0.4: no shot
    t = pair.targets(ball, opp, vel)
    np.testing.assert_allclose(t[:, 0], [(-50.0, 1.25), (-50.0, 1.25)])


def test_shot_aims_at_a_post_side_at_full_speed():
    team = ScriptedTeam("possession", P)
    mates = np.zeros((11, 2))
    mates[9] = (40.0, 0.0)  # 12.5 m from the goal centre: shoot (range 26 m)
    v = TeamView(np.array([40.5, 0.0]), np.zeros(2), mates, np.zeros((11, 2)), np.zeros(11),
                 np.full((11, 2), -40.0))
    power, direction = team.kick_command(9, v, np.random.default_rng(0))
    # aim (52.5, +-5.5) from the ball (40.5, 0): 24.62 deg off the body; 3 m/cycle needs > 100 power
    assert power == 100.0
    assert abs(direction) == pytest.approx(np.degrees(np.arctan2(5.5, 12.0)))


def test_goalie_catches_a_ball_in_its_box():
    pair = _pair()
    mates = np.tile(np.asarray(STYLES["possession"].formation), (2, 1, 1))
    mates[0, 0] = (-48.0, 0.0)
    ball = np.array([[-47.0, 0.5], [0.0, 0.0]])  # 1.118 m from the left goalie: within 1.3 m
    opp = np.full((2, 11, 2), 30.0)
    kind, power, direction = pair.decide(ball, np.zeros((2, 2)), mates, np.zeros((2, 11, 2)), np.zeros((2, 11)),
                                         opp, np.random.default_rng(0))
    assert kind[0, 0] == CATCH and power[0, 0] == 0.0
    assert direction[0, 0] == pytest.approx(np.degrees(np.arctan2(0.5, 1.0)))


def test_no_kick_while_the_set_play_waits_and_only_the_taker_kicks():
    pair = _pair()
    mates = np.tile(np.asarray(STYLES["possession"].formation), (2, 1, 1))
    mates[:, 9] = (-0.5, 0.0)  # both sides' number 10 next to the ball (own frames)
    mates[:, 10] = (0.5, 0.6)
    ball = np.zeros((2, 2))
    args = (ball, np.zeros((2, 2)), mates, np.zeros((2, 11, 2)), np.zeros((2, 11)), np.full((2, 11, 2), 30.0),
            np.random.default_rng(0))
    kind, _, _ = pair.decide(*args, restart_side=0, taker=9, taker_may_kick=False)
    assert not (kind == KICK).any()
    kind, _, _ = pair.decide(*args, restart_side=0, taker=9, taker_may_kick=True)
    assert kind[0, 9] == KICK and (kind == KICK).sum() == 1


def test_far_target_off_the_body_turns_first():
    pair = _pair()
    mates = np.tile(np.asarray(STYLES["possession"].formation), (2, 1, 1))
    body = np.full((2, 11), np.pi)  # everybody faces -x, away from the ball shifted targets
    ball = np.array([[30.0, 0.0], [30.0, 0.0]])
    kind, power, _ = pair.decide(ball, np.zeros((2, 2)), mates, np.zeros((2, 11, 2)), body,
                                 np.full((2, 11, 2), 40.0), np.random.default_rng(0))
    # the chaser (nearest non-goalie to the ball) is > 20 deg off and > 0.8 m away: a turn of the error
    i = int(np.argmin(np.hypot(*(mates[0, 1:] - ball[0]).T))) + 1
    assert kind[0, i] == TURN
    err = np.degrees(np.arctan2(-mates[0, i, 1], 30.0 - mates[0, i, 0])) - 180.0
    err = (err + 180.0) % 360.0 - 180.0
    assert power[0, i] == pytest.approx(err)


def test_idle_player_at_its_spot_turns_to_the_ball():
    """helios-base's Body_TurnToBall: at its spot (<= 0.8 m) a non-chaser turns to face the ball if > 30 deg off."""
    pair = _pair()
    ball = np.array([[10.0, 0.0], [10.0, 0.0]])
    opp = np.full((2, 11, 2), 40.0)
    mates = pair.targets(ball, opp, np.zeros((2, 2)))  # everybody exactly at its spot
    rel = ball[:, None, :] - mates
    to_ball = np.arctan2(rel[..., 1], rel[..., 0])
    body = to_ball + np.deg2rad(40.0)  # 40 deg off the ball: turn by -40 (standing: speed 0)
    body[:, 5] = to_ball[:, 5] + np.deg2rad(20.0)  # 20 deg off: within the 30 deg tolerance, no turn
    kind, power, _ = pair.decide(ball, np.zeros((2, 2)), mates, np.zeros((2, 11, 2)), body, opp,
                                 np.random.default_rng(0))
    i = int(np.argsort(np.hypot(*(mates[0, 1:] - ball[0]).T))[0]) + 1  # the chaser runs instead
    idle = [k for k in range(1, 11) if k not in (i, 5)]
    assert (kind[0, idle] == TURN).all()
    np.testing.assert_allclose(power[0, idle], -40.0, atol=1e-9)
    assert kind[0, 5] != TURN and power[0, 5] == 0.0
