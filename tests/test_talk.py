"""What the scripted teams say and whom they attend to (core/teams/talk.py), by hand.

The known answers follow helios-base's ``SampleCommunication`` (updateCurrentSender,
sayBallAndPlayers, attentiontoSomeone) as the module docstring states it, worked out by hand
on hand-built world models (``Tracker`` slots set directly).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ss2d_env.core import say_messages as sm
from ss2d_env.core.constants import COUNT_MAX
from ss2d_env.core.params import ServerParams
from ss2d_env.core.teams.talk import Talk, talk_priorities

from .talk_world import seen as _seen
from .talk_world import state as _state
from .talk_world import tracker as _tracker

P = ServerParams()
NEG = -np.inf
HALF_P = 0.63 / 2 + 1e-9  # [m] P/Q/R grid
HALF_BP = 0.5 + 1e-9  # [m] B's player grid
HALF_BALL = (105.0 / 1023.0 / 2 + 1e-9, 68.0 / 511.0 / 2 + 1e-9)  # [m] b/B's ball x, y
HALF_VEL = 3.0 / 31.0 / 2 + 1e-9  # [m/cycle]


# ----------------------------------------------------------------------------- current sender

@pytest.mark.parametrize("side, cycle, play_on, ball_x, expected", [
    (0, 0, True, 0.0, 2),  # play_on, ball beyond -10: unums 2..11, 0 % 10 -> unum 2
    (0, 13, True, 0.0, 5),  # 13 % 10 = 3 -> unum 5
    (0, 9, True, 30.0, 11),
    (0, 10, True, 30.0, 2),
    (0, 13, False, 0.0, 3),  # not play_on: unums 1..11, 13 % 11 = 2 -> unum 3
    (0, 11, False, 0.0, 1),  # the goalie's turn
    (0, 13, True, -10.5, 3),  # ball behind x = -10 of the team: all unums
    (0, 13, True, -10.0, 5),  # exactly -10 is not behind (helios: x < -10)
    (1, 13, True, 0.0, 12 + 4),  # right team: object 11 + unum 5
    (1, 11, False, 0.0, 12),
])
def test_current_sender(side, cycle, play_on, ball_x, expected):
    assert Talk.current_sender(side, cycle, play_on, ball_x) == expected








def _speakers(says):
    return [s for s, _ in says]


@pytest.mark.parametrize("ball_x, left, right", [
    (12.0, 2, 22),  # left: ball beyond -10, goalie skipped: 10 % 10 -> unum 2; right: its x = -12, all: unum 11
    (-12.0, 11, 13),  # mirrored: left takes all (unum 11), right skips its goalie (unum 2)
])
def test_decide_sender_rotation_in_each_team_frame(ball_x, left, right):
    pos, vel, body, stamina = _state()
    pos[0] = (ball_x, 0.0)
    says, _ = Talk(P).decide(10, True, _tracker(pos, vel, body), pos, vel, body, False, stamina)
    assert _speakers(says) == [left, right]  # only the senders (the ball was not kicked)


# ----------------------------------------------------------------------------- priorities

def test_talk_priorities_by_hand():
    cycle = 100
    last = np.full(23, -COUNT_MAX)
    known = np.zeros(23, bool)
    count = np.zeros(23, int)
    pos = np.zeros((23, 2))
    ball = np.array([0.0, 0.0])
    pos[0] = (7.0, 7.0)  # the ball's own score is not distance-weighted
    known[5], last[5], pos[5] = True, 90, (30.0, 0.0)  # base 10, d 30
    known[6], count[6], pos[6] = True, 2, (0.0, 40.0)  # base 1100, y halved: d 20, 0.3^2
    known[7], pos[7] = False, (1.0, 0.0)  # number not seen: out
    known[8], count[8], pos[8] = True, 10, (0.0, 0.0)  # 1100 * 0.3^10 = 0.0065 <= 0.1: out
    known[9], last[9] = True, cycle  # said this cycle: base 0: out
    known[14], pos[14] = True, (-3.0, 4.0)  # an opponent: d 5 (x -3, y 4 * 0.5 = 2: d = sqrt(13))
    last[0] = 60
    s = talk_priorities(cycle, last, known, count, pos, ball, True, False)
    assert s[5] == pytest.approx(10.0 * math.exp(-0.5))
    assert s[6] == pytest.approx(1100.0 * 0.09 * math.exp(-400.0 / 1800.0))
    assert s[14] == pytest.approx(1100.0 * math.exp(-13.0 / 1800.0))
    assert s[7] == NEG and s[8] == NEG and s[9] == NEG
    assert s[0] == pytest.approx(20.0)  # ball ok, not changed: half its base (100 - 60) / 2
    assert s[[1, 2, 3, 4, 10, 11, 12, 13] + list(range(15, 23))].tolist() == [NEG] * 16  # unknown
    assert talk_priorities(cycle, last, known, count, pos, ball, True, True)[0] == 1000.0  # changed
    assert talk_priorities(cycle, last, known, count, pos, ball, False, True)[0] == NEG  # not sayable
    last[0] = 100
    assert talk_priorities(cycle, last, known, count, pos, ball, True, False)[0] == NEG  # base 0
    last[0] = 99
    assert talk_priorities(cycle, last, known, count, pos, ball, True, False)[0] == pytest.approx(0.5)


# ----------------------------------------------------------------------------- messages

def _ball_player_world():
    """Speakers left_9 and right_9 see the ball and their teammate 7, each in its team's frame.

    In that frame: the ball at (10, 5) moving (1, -0.5), teammate 7 at (12, 6) moving (0.2, 0.1),
    body 30 deg; the speaker stands at (-30, 0).

    Their own priority: 1008 * exp(-40.08^2 / 1800) = 413, below the ball's (8 + 1000) / 2 = 504.
    """
    pos, vel, body, stamina = _state()
    for me, sgn in ((9, 1.0), (20, -1.0)):
        pos[me], vel[me] = (-30.0 * sgn, 0.0), (0.3 * sgn, 0.1 * sgn)
    tr = _tracker(pos, vel, body)
    for me, mate, sgn, turn in ((9, 7, 1.0, 0.0), (20, 18, -1.0, 180.0)):
        _seen(tr, me, 0, (10.0 * sgn, 5.0 * sgn), (1.0 * sgn, -0.5 * sgn))
        _seen(tr, me, mate, (12.0 * sgn, 6.0 * sgn), (0.2 * sgn, 0.1 * sgn), 30.0 + turn)
    return tr, pos, vel, body, stamina


def test_decide_ball_and_player_message_both_frames():
    """Teammate 7 (1008 * 0.998) ranks first, the ball (504) right after -> B with 7, in each team's frame."""
    talk = Talk(P)
    tr, pos, vel, body, stamina = _ball_player_world()
    says, _ = talk.decide(8, False, tr, pos, vel, body, False, stamina)  # senders: left 9, right 20
    assert _speakers(says) == [9, 20]
    for _, text in says:
        items = sm.decode_say(text, sender=9)
        assert text[0] == "B" and len(items) == 1  # 10 characters: no room for the stamina
        b = items[0]
        assert np.all(np.abs(np.subtract(b.ball_pos, (11.0, 4.5))) <= HALF_BALL)  # pos + vel, team frame
        assert np.all(np.abs(np.subtract(b.ball_vel, (1.0 * P.ball_decay, -0.5 * P.ball_decay))) <= HALF_VEL)
        assert b.unum == 7
        np.testing.assert_allclose(b.player_pos, (12.2, 6.1), atol=HALF_BP)
        assert b.body == pytest.approx(30.0, abs=1.0 + 1e-9)
    told = np.full(23, -COUNT_MAX)
    told[[0, 7]] = 8
    np.testing.assert_array_equal(talk.last_said[0], told)
    told = np.full(23, -COUNT_MAX)
    told[[0, 18]] = 8
    np.testing.assert_array_equal(talk.last_said[1], told)


def test_decide_three_players_message():
    """Three players above the ball (504): teammates 7 (d 2 m), 10 (5 m), opponent right_3 (10 m) -> R."""
    pos, vel, body, stamina = _state()
    pos[9], vel[9] = (-30.0, 0.0), (0.3, 0.1)
    tr = _tracker(pos, vel, body)
    _seen(tr, 9, 0, (10.0, 5.0), (1.0, -0.5))
    _seen(tr, 9, 7, (12.0, 5.0), (0.2, 0.1))
    _seen(tr, 9, 10, (15.0, 5.0), (-0.3, 0.0))
    _seen(tr, 9, 14, (20.0, 5.0), (0.0, 0.4))  # right_3: the speaker's number 14
    _seen(tr, 9, 4, (-20.0, 25.0))  # far from the ball: 1008 * exp(-(30^2 + 10^2) / 1800) = 579 > 504, 4th
    talk = Talk(P)
    says, _ = talk.decide(8, False, tr, pos, vel, body, False, stamina)
    text = dict(says)[9]
    assert text[0] == "R"
    (item,) = sm.decode_say(text, sender=9)
    assert [u for u, _ in item.players] == [7, 10, 14]  # by priority
    for (_, xy), want in zip(item.players, [(12.2, 5.1), (14.7, 5.0), (20.0, 5.4)], strict=True):
        np.testing.assert_allclose(xy, want, atol=HALF_P)
    told = np.full(23, -COUNT_MAX)
    told[[7, 10, 14]] = 8
    np.testing.assert_array_equal(talk.last_said[0], told)  # the ball and player 4 not told


def test_decide_one_player_message_with_stamina():
    """Nothing known but itself: ``P`` with its own next position (true pos + vel), then its stamina."""
    pos, vel, body, stamina = _state()
    pos[9], vel[9] = (-29.9, 0.3), (0.3, 0.1)
    stamina[9] = 0.5 * P.stamina_max
    says, _ = Talk(P).decide(8, False, _tracker(pos, vel, body), pos, vel, body, False, stamina)
    items = sm.decode_say(dict(says)[9], sender=9)
    assert [type(i).__name__ for i in items] == ["Players", "Stamina"]
    assert items[0].players[0][0] == 9
    np.testing.assert_allclose(items[0].players[0][1], (-29.6, 0.4), atol=HALF_P)
    assert items[1].stamina == pytest.approx(0.5 * P.stamina_max, abs=0.02 * P.stamina_max)


def test_decide_ball_after_two_players_is_ball_only():
    """Order 7 (1005.8), the speaker itself (999), ball (504), nothing more: helios's can_send_ball branch."""
    pos, vel, body, stamina = _state()
    pos[9], vel[9] = (14.0, 5.0), (0.3, 0.1)
    tr = _tracker(pos, vel, body)
    _seen(tr, 9, 0, (10.0, 5.0), (1.0, -0.5))
    _seen(tr, 9, 7, (12.0, 5.0), (0.2, 0.1))
    says, _ = Talk(P).decide(8, False, tr, pos, vel, body, False, stamina)
    (item,) = sm.decode_say(dict(says)[9], sender=9)
    assert item.unum == 9
    np.testing.assert_allclose(item.player_pos, (14.3, 5.1), atol=HALF_BP)


# ----------------------------------------------------------------------------- attention

def _attention_world(mates, count=0, listener=3, listener_xy=(-30.0, 0.0), ball_xy=(0.0, 0.0)):
    """Listener's world model: the ball at ``ball_xy``, teammates {object: (x, y)} seen ``count`` cycles ago."""
    pos, vel, body, stamina = _state()
    pos[listener] = listener_xy
    tr = _tracker(pos, vel, body)
    _seen(tr, listener, 0, ball_xy)
    for j, xy in mates.items():
        _seen(tr, listener, j, xy)
        tr.counts[:, listener - 1, j] = count
    return tr, pos, vel, body, stamina


def _attention(tr, pos, vel, body, stamina, cycle=8):
    return Talk(P).decide(cycle, False, tr, pos, vel, body, False, stamina)[1]  # current sender left 9


def test_attention_teammate_nearest_the_ball():
    att = _attention(*_attention_world({5: (5.0, 0.0), 6: (10.0, 0.0)}))  # 5 m / 35 m, 10 m / 40 m
    assert att[3] == 5


def test_attention_skips_teammates_not_seen_for_5_cycles():
    tr, *rest = _attention_world({5: (5.0, 0.0), 6: (10.0, 0.0)})
    tr.counts[:, 2, 5] = 5
    assert _attention(tr, *rest)[3] == 6
    tr.counts[:, 2, 5] = 4
    assert _attention(tr, *rest)[3] == 5


def test_attention_falls_back_to_the_current_sender_then_off():
    att = _attention(*_attention_world({5: (21.0, 0.0), 6: (0.0, 20.5)}))  # both beyond 20 m of the ball
    assert att[3] == 9  # left's current sender at cycle 8 (not play_on): unum 9
    att = _attention(*_attention_world({5: (21.0, 0.0)}, listener=9))
    assert att[9] == -1  # the current sender itself: attention off
    # the right team: its current sender 20 for a listener that knows nothing near the ball
    assert att[13] == 20
    assert att[0] == -1


def test_attention_teammate_beyond_45_m_of_the_listener():
    att = _attention(*_attention_world({5: (5.0, 0.0)}, listener_xy=(-41.0, 0.0)))  # 46 m away
    assert att[3] == 9


def test_attention_nearest_teammate_too_far_from_listener_means_current_sender():
    # ball (10, 0); teammate 5 nearest the ball (5 m) but 50 m from the listener; teammate 6 10 m / 35 m
    att = _attention(*_attention_world({5: (15.0, 0.0), 6: (0.0, 0.0)}, listener_xy=(-35.0, 0.0),
                                       ball_xy=(10.0, 0.0)))
    assert att[3] == 9


# ----------------------------------------------------------------------------- who else speaks: ball sayers

def _ball_scene(speaker=5, mate_d=None, opp=None, ball_v=(0.5, 0.0), mate_kick=False):
    """left_<speaker> 3 m from the ball at (0, 0), which it sees with its velocity; cycle 10's senders are
    left_2 / right_22 (ball at x 0). ``mate_d``: a teammate (left_7) that far from the ball (seen);
    ``opp``: an opponent (right_15) at that position (seen); ``mate_kick``: left_7 can kick it."""
    pos, vel, body, stamina = _state()
    pos[0] = (0.0, 0.0)
    pos[speaker] = (-3.0, 0.0)
    tr = _tracker(pos, vel, body)
    _seen(tr, speaker, 0, (0.0, 0.0), v=ball_v)
    if mate_kick:
        _seen(tr, speaker, 7, (0.5, 0.0))
    elif mate_d is not None:
        _seen(tr, speaker, 7, (mate_d, 0.0))
    if opp is not None:
        _seen(tr, speaker, 15, opp)
    return tr, pos, vel, body, stamina


def test_the_nearest_to_the_ball_speaks_after_a_kick_only():
    tr, pos, vel, body, st = _ball_scene()
    kicked, _ = Talk(P).decide(10, True, tr, pos, vel, body, True, st)
    quiet, _ = Talk(P).decide(10, True, tr, pos, vel, body, False, st)
    assert 5 in _speakers(kicked) and 5 not in _speakers(quiet)
    text = dict(kicked)[5]
    assert text[0] == "B"  # the ball first (priority 1000 after a kick), with a player


def test_the_nearest_speaks_when_a_fast_ball_is_under_pressure():
    # no kick, but the ball runs faster than 1 m/cycle and an opponent is within 2 m of it
    tr, pos, vel, body, st = _ball_scene(ball_v=(1.5, 0.0), opp=(1.5, 0.0))
    assert 5 in _speakers(Talk(P).decide(10, True, tr, pos, vel, body, False, st)[0])
    tr, pos, vel, body, st = _ball_scene(ball_v=(0.9, 0.0), opp=(1.5, 0.0))  # slow ball: quiet
    assert 5 not in _speakers(Talk(P).decide(10, True, tr, pos, vel, body, False, st)[0])
    tr, pos, vel, body, st = _ball_scene(ball_v=(1.5, 0.0), opp=(2.5, 0.0))  # nobody within 2 m: quiet
    assert 5 not in _speakers(Talk(P).decide(10, True, tr, pos, vel, body, False, st)[0])


def test_a_supporter_speaks_when_the_ball_is_contested():
    # left_7 is 2 m from the ball (1..6 m), left_5 3 m: left_5 is within 3 m of the nearest, so it also
    # counts as "nearest"; put left_5 farther (10 m) to test the supporter rule alone
    pos, vel, body, st = _state()
    pos[0], pos[5] = (0.0, 0.0), (-10.0, 0.0)
    tr = _tracker(pos, vel, body)
    _seen(tr, 5, 0, (0.0, 0.0), v=(0.3, 0.0))
    _seen(tr, 5, 7, (2.0, 0.0))
    _seen(tr, 5, 15, (2.5, 0.0))  # an opponent no farther than our nearest + 1 m: contested
    assert 5 in _speakers(Talk(P).decide(10, True, tr, pos, vel, body, False, st)[0])
    _seen(tr, 5, 15, (3.5, 0.0))  # 3.5 > 2.0 + 1: not contested
    assert 5 not in _speakers(Talk(P).decide(10, True, tr, pos, vel, body, False, st)[0])
    _seen(tr, 5, 7, (0.8, 0.0))  # the teammate 0.8 m from the ball (< 1 m) and the opponent at 1.5 m:
    _seen(tr, 5, 15, (1.5, 0.0))  # contested, but 0.8 m is within the kickable area -> the ball is not sayable
    assert 5 not in _speakers(Talk(P).decide(10, True, tr, pos, vel, body, False, st)[0])


def test_no_ball_sayer_when_a_teammate_can_kick():
    tr, pos, vel, body, st = _ball_scene(mate_kick=True)
    assert 5 not in _speakers(Talk(P).decide(10, True, tr, pos, vel, body, True, st)[0])


def test_no_ball_sayer_without_the_balls_velocity():
    tr, pos, vel, body, st = _ball_scene()
    tr.counts[2, 4, 0] = 2  # left_5's ball velocity 2 cycles old
    assert 5 not in _speakers(Talk(P).decide(10, True, tr, pos, vel, body, True, st)[0])
    tr.counts[2, 4, 0] = 1  # 1 cycle old: still sayable (seenVelCount <= 1)
    assert 5 in _speakers(Talk(P).decide(10, True, tr, pos, vel, body, True, st)[0])


def test_the_nearest_speaks_when_its_own_belief_of_the_ball_velocity_changes():
    # no kick reported by the match, but left_5's believed ball velocity jumps from 0.3 to 0.8 m/cycle
    # (faster by more than 0.1) between two cycles: helios-base compares wm.ball() with wm.prevBall()
    talk = Talk(P)
    tr, pos, vel, body, st = _ball_scene(ball_v=(0.3, 0.0))
    assert 5 not in _speakers(talk.decide(10, True, tr, pos, vel, body, False, st)[0])
    _seen(tr, 5, 0, (0.0, 0.0), v=(0.8, 0.0))
    assert 5 in _speakers(talk.decide(11, True, tr, pos, vel, body, False, st)[0])
    _seen(tr, 5, 0, (0.0, 0.0), v=(0.8 * 0.94, 0.0))  # then it only decays: quiet again
    assert 5 not in _speakers(talk.decide(12, True, tr, pos, vel, body, False, st)[0])
