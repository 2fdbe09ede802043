"""helios-base's wait request ``w`` in the scripted teams' talk (core/teams/talk.py, core/match.py).

Known answers worked by hand from helios-base's set-play ``doMove`` rules (``Bhv_SetPlayKickIn``,
``Bhv_SetPlayFreeKick``, ``Bhv_SetPlayGoalKick``, ``Bhv_SetPlayIndirectFreeKick``; the play mode ->
behaviour map of ``Bhv_SetPlay``) and ``SampleCommunication::sayBallAndPlayers`` with a message
already queued (9 characters left: no ``B``, no ``R``; ``b``, ``Q``, ``P``, then ``s``).
"""

from __future__ import annotations

import numpy as np
import pytest

from ss2d_env.core import say_messages as sm
from ss2d_env.core.audio import AudioChannel
from ss2d_env.core.constants import COUNT_MAX
from ss2d_env.core.match import Match, MatchConfig
from ss2d_env.core.params import ServerParams
from ss2d_env.core.teams.talk import Talk, wait_behaviour, wait_requests
from ss2d_env.core.tracker import Tracker

from .talk_world import seen as _seen
from .talk_world import state as _state
from .talk_world import tracker as _tracker

P = ServerParams()
HALF_P = 0.63 / 2 + 1e-9  # [m] P/Q/R grid
HALF_BALL = (105.0 / 1023.0 / 2 + 1e-9, 68.0 / 511.0 / 2 + 1e-9)  # [m] b's ball x, y
HALF_VEL = 3.0 / 31.0 / 2 + 1e-9  # [m/cycle]
PATHS = ["compiled", "reference"]




# ----------------------------------------------------------------------------- which behaviour

@pytest.mark.parametrize("mode, ball, expected", [
    ("kick_in_l", (0.0, 34.0), "kick_in"),
    ("corner_kick_r", (51.5, 33.0), "kick_in"),  # Bhv_SetPlay: corners run Bhv_SetPlayKickIn
    ("goal_kick_l", (-47.0, 9.16), "goal_kick"),
    ("free_kick_r", (10.0, 0.0), "free_kick"),
    ("indirect_free_kick_l", (0.0, 0.0), "indirect_free_kick"),
    ("foul_charge_l", (0.0, 0.0), "free_kick"),  # the fouled side's set play, midfield
    ("foul_charge_r", (-35.5, 10.0), "indirect_free_kick"),  # x < -36 + 1, |y| < 20.16 + 1
    ("foul_charge_l", (-34.9, 0.0), "free_kick"),  # 1.1 m outside the own area: a free kick
    ("foul_charge_l", (-40.0, 21.2), "free_kick"),  # |y| >= 21.16
    ("foul_charge_l", (35.5, -21.0), "indirect_free_kick"),  # near the opponents' area
    ("kick_off_l", (0.0, 0.0), None),
    ("play_on", (0.0, 0.0), None),
    ("drop_ball", (0.0, 0.0), None),
])
def test_wait_behaviour_follows_bhv_set_play(mode, ball, expected):
    assert wait_behaviour(mode, ball) == expected


def _one(behaviour, pos, target, ball, vel=(0.0, 0.0), decay=0.4, stamina=8000.0, capacity=130600.0, mover=True):
    return bool(wait_requests(behaviour, [pos], [vel], [decay], [target], ball, [stamina], [capacity],
                              P.stamina_max, [mover])[0])


def test_kick_in_measures_the_inertia_final_point():
    """Ball 10 m from the target: buffer 0.2 * 10 + 6 = 8 m. The player is 8.5 m away.

    Moving towards the target at 0.5 m/cycle, decay 0.4: it stops 0.5 / 0.6 = 0.833 m further, 7.67 m
    from the target (no wait); moving away it stops 9.33 m from it (wait). The goal kick measures
    the position itself: 8.5 > 8 (wait).
    """
    kw = dict(pos=(0.0, 0.0), target=(8.5, 0.0), ball=(8.5, 10.0))
    assert not _one("kick_in", vel=(0.5, 0.0), **kw)
    assert _one("kick_in", vel=(-0.5, 0.0), **kw)
    assert _one("goal_kick", vel=(0.5, 0.0), **kw)
    assert not _one("kick_in", vel=(0.5, 0.0), decay=0.5, pos=(0.0, 0.0), target=(7.9, 0.0), ball=(7.9, 10.0))


def test_free_kick_buffer_has_a_1_m_floor_the_indirect_one_half_a_metre():
    """Ball 2 m from the target (0.2 * 2 = 0.4), 8.7 m from the player (0.07 * 8.7 = 0.61), 6.7 m to go.

    goal kick: 0.4 + 6 = 6.4 -> wait; free kick: max(0.4, max(0.61, 1)) + 6 = 7 -> no wait; indirect
    free kick: max(0.4, max(0.61, 0.5)) + 6 = 6.61 -> wait, but only for a target beyond x = 36.
    """
    near = dict(pos=(21.3, 0.0), target=(28.0, 0.0), ball=(30.0, 0.0))
    far = dict(pos=(41.3, 0.0), target=(48.0, 0.0), ball=(50.0, 0.0))
    assert _one("goal_kick", **near)
    assert not _one("free_kick", **near)
    assert not _one("indirect_free_kick", **near)  # target x 28
    assert _one("indirect_free_kick", **far)
    assert not _one("free_kick", **far)


@pytest.mark.parametrize("stamina, capacity, mover, expected", [
    (5599.9, 130600.0, True, True),  # below 0.7 * 8000
    (5600.0, 130600.0, True, False),
    (5000.0, 0.0, True, False),  # the capacity is empty: helios-base says nothing
    (5000.0, 1e-5, True, False),  # librcsc: 0 <= capacity <= 1e-5 is empty
    (5000.0, 2e-5, True, True),
    (5000.0, -1.0, True, True),  # no capacity limit (stamina_capacity < 0)
    (5000.0, 130600.0, False, False),  # the kicker or the goalie
])
def test_tired_players_ask_to_wait_at_their_spot(stamina, capacity, mover, expected):
    for behaviour in ("kick_in", "goal_kick", "free_kick"):
        assert _one(behaviour, (0.0, 0.0), (0.0, 0.0), (5.0, 0.0), stamina=stamina, capacity=capacity,
                    mover=mover) is expected


def test_tired_indirect_kick_players_ask_only_for_far_targets():
    assert not _one("indirect_free_kick", (30.0, 0.0), (30.0, 0.0), (35.0, 0.0), stamina=5000.0)
    assert _one("indirect_free_kick", (40.0, 0.0), (40.0, 0.0), (45.0, 0.0), stamina=5000.0)


def test_unknown_behaviour_is_refused():
    with pytest.raises(ValueError, match="unknown set-play behaviour 'kick_off'"):
        _one("kick_off", (0.0, 0.0), (0.0, 0.0), (0.0, 0.0))


# ----------------------------------------------------------------------------- the says







def _wait(*who):
    w = np.zeros(23, dtype=bool)
    w[list(who)] = True
    return w


def _types(items):
    return [type(i).__name__ for i in items]


@pytest.mark.usefixtures("talk_path")  # the compiled kernels and the numpy reference
def test_wait_then_two_of_three_players_then_stamina():
    """left_5 (not the sender: cycle 8 -> unum 9) sees teammates 7 (2 m from the ball), 10 (5 m), right_3 (10 m).

    Their priorities 1006 / 994 / 954 beat the ball's 504: three players, but R (10) does not fit
    after ``w``: Q with 7 and 10, then the stamina: 1 + 7 + 2 = 10 characters. Without the flag
    left_5 does not speak.
    """
    pos, vel, body, stamina = _state()
    tr = _tracker(pos, vel, body)
    _seen(tr, 5, 0, (10.0, 5.0), (1.0, -0.5))
    _seen(tr, 5, 7, (12.0, 5.0), (0.2, 0.1))
    _seen(tr, 5, 10, (15.0, 5.0), (-0.3, 0.0))
    _seen(tr, 5, 14, (20.0, 5.0), (0.0, 0.4))
    quiet, _ = Talk(P).decide(8, False, tr, pos, vel, body, False, stamina)
    assert 5 not in dict(quiet)
    talk = Talk(P)
    says, _ = talk.decide(8, False, tr, pos, vel, body, False, stamina, _wait(5))
    text = dict(says)[5]
    assert text[:2] == "wQ" and len(text) == 10
    items = sm.decode_say(text, sender=5)
    assert _types(items) == ["WaitRequest", "Players", "Stamina"]
    assert [u for u, _ in items[1].players] == [7, 10]
    for (_, xy), want in zip(items[1].players, [(12.2, 5.1), (14.7, 5.0)], strict=True):
        np.testing.assert_allclose(xy, want, atol=HALF_P)
    assert items[2].rate == pytest.approx(1.0)
    told = np.full(23, -COUNT_MAX)
    told[[7, 10, 9]] = 8  # 9: the sender left_9 knows only itself and says it (P)
    np.testing.assert_array_equal(talk.last_said[0], told)  # right_3 was not said
    assert dict(says)[9] == dict(quiet)[9]  # the sender's own say is unchanged


@pytest.mark.usefixtures("talk_path")  # the compiled kernels and the numpy reference
def test_wait_with_ball_and_player_says_the_player_only():
    """Teammate 7 (1006) then the ball (504): B does not fit after ``w`` -> P with 7, then s (7 characters).

    The ball is not said, so the team's memory of the ball is not updated.
    """
    pos, vel, body, stamina = _state()
    tr = _tracker(pos, vel, body)
    _seen(tr, 5, 0, (10.0, 5.0), (1.0, -0.5))
    _seen(tr, 5, 7, (12.0, 6.0), (0.2, 0.1), 30.0)
    stamina[5] = 0.5 * P.stamina_max
    talk = Talk(P)
    says, _ = talk.decide(8, False, tr, pos, vel, body, False, stamina, _wait(5))
    text = dict(says)[5]
    assert text[:2] == "wP" and len(text) == 7
    items = sm.decode_say(text, sender=5)
    assert _types(items) == ["WaitRequest", "Players", "Stamina"]
    assert items[1].players[0][0] == 7
    np.testing.assert_allclose(items[1].players[0][1], (12.2, 6.1), atol=HALF_P)
    assert items[2].stamina == pytest.approx(0.5 * P.stamina_max, abs=P.stamina_max / 73)
    told = np.full(23, -COUNT_MAX)
    told[[7, 9]] = 8  # 9: the sender says itself
    np.testing.assert_array_equal(talk.last_said[0], told)


@pytest.mark.parametrize("side", [0, 1])
@pytest.mark.usefixtures("talk_path")  # the compiled kernels and the numpy reference
def test_wait_with_the_ball_alone_says_b(side):
    """Order 7 (1005.8), the speaker (999), the ball (504): ball only; after ``w`` it is ``b`` (no player).

    Ball at (10, 5) moving (1, -0.5) in the team's frame: b says (11, 4.5) and (0.94, -0.47);
    ``w`` + ``b`` (6) + ``s`` = 9 characters. The team's memory: the ball only.
    """
    me, mate, sgn = (5, 7, 1.0) if side == 0 else (16, 18, -1.0)
    pos, vel, body, stamina = _state()
    pos[me], vel[me] = (14.0 * sgn, 5.0 * sgn), (0.3 * sgn, 0.1 * sgn)
    tr = _tracker(pos, vel, body)
    _seen(tr, me, 0, (10.0 * sgn, 5.0 * sgn), (1.0 * sgn, -0.5 * sgn))
    _seen(tr, me, mate, (12.0 * sgn, 5.0 * sgn), (0.2 * sgn, 0.1 * sgn))
    talk = Talk(P)
    says, _ = talk.decide(8, False, tr, pos, vel, body, False, stamina, _wait(me))
    text = dict(says)[me]
    assert text[:2] == "wb" and len(text) == 9
    items = sm.decode_say(text, sender=me - 11 * side)
    assert _types(items) == ["WaitRequest", "Ball", "Stamina"]
    assert np.all(np.abs(np.subtract(items[1].pos, (11.0, 4.5))) <= HALF_BALL)
    assert np.all(np.abs(np.subtract(items[1].vel, (1.0 * P.ball_decay, -0.5 * P.ball_decay))) <= HALF_VEL)
    told = np.full(23, -COUNT_MAX)
    told[[0, 9 + 11 * side]] = 8  # the ball, and the sender (unum 9) saying itself
    np.testing.assert_array_equal(talk.last_said[side], told)


@pytest.mark.usefixtures("talk_path")  # the compiled kernels and the numpy reference
def test_wait_with_nothing_to_say_is_w_and_stamina():
    """The speaker said itself this cycle (priority 0) and knows nothing else: ``w`` + ``s``; NaN stamina: ``w``."""
    pos, vel, body, stamina = _state()
    tr = _tracker(pos, vel, body)
    talk = Talk(P)
    talk.last_said[0, 5] = 8
    says, _ = talk.decide(8, False, tr, pos, vel, body, False, stamina, _wait(5))
    assert _types(sm.decode_say(dict(says)[5], sender=5)) == ["WaitRequest", "Stamina"]
    stamina[5] = np.nan
    says, _ = talk.decide(8, False, tr, pos, vel, body, False, stamina, _wait(5))
    assert dict(says)[5] == "w"


def test_wait_flags_of_another_shape_are_refused():
    pos, vel, body, stamina = _state()
    with pytest.raises(ValueError, match=r"wait must be \(23,\) values"):
        Talk(P).decide(8, False, _tracker(pos, vel, body), pos, vel, body, False, stamina, np.zeros(22, bool))


# ----------------------------------------------------------------------------- hearing a wait request

@pytest.mark.parametrize("items, heard", [
    ([sm.WaitRequest(), sm.Players(((7, (10.0, 5.0)), (14, (-20.0, 8.0)))), sm.Stamina(1.0, 8000.0)],
     {7: (10.0, 5.0), 14: (-20.0, 8.0)}),
    ([sm.WaitRequest(), sm.Ball((11.0, 4.5), (0.94, -0.47)), sm.Stamina(1.0, 8000.0)], {0: (11.0, 4.5)}),
    ([sm.WaitRequest(), sm.Stamina(1.0, 8000.0)], {}),
])
@pytest.mark.usefixtures("talk_path")  # the compiled kernels and the numpy reference
def test_a_wait_request_carries_no_position_the_rest_is_heard(items, heard):
    ch = AudioChannel(P, np.random.default_rng(0))
    ch.pending = [(9, sm.encode_say(items))]
    ch.pending_pos = np.zeros((23, 2))
    ch.step(Tracker(P, np.arange(1, 23)), 10, False, np.zeros((23, 2)), np.zeros((23, 2)), np.zeros(23),
            np.full(23, P.stamina_max), False)
    assert ch.heard_speaker[2] == 9
    got = {j for j in range(23) if np.isfinite(ch.heard_pos[2, j]).all()}
    assert got == set(heard)
    for j, xy in heard.items():
        assert np.all(np.abs(ch.heard_pos[2, j] - xy) <= (HALF_BALL if j == 0 else HALF_P))
    if 0 in heard:
        np.testing.assert_allclose(ch.heard_vel[2, 0], (0.94, -0.47), atol=HALF_VEL)


@pytest.mark.usefixtures("talk_path")  # the compiled kernels and the numpy reference
def test_the_channel_passes_the_wait_flags_to_the_talk():
    ch = AudioChannel(P, np.random.default_rng(0))
    tr = Tracker(P, np.arange(1, 23))
    pos = np.zeros((23, 2))
    tr.set_self(pos, np.zeros((23, 2)), np.zeros(23))
    ch.step(tr, 0, False, pos, np.zeros((23, 2)), np.zeros(23), np.full(23, 8000.0), False, wait=_wait(4, 15))
    texts = dict(ch.pending)
    assert {s for s, t in texts.items() if t.startswith("w")} == {4, 15}
    ch.step(tr, 1, False, pos, np.zeros((23, 2)), np.zeros(23), np.full(23, 8000.0), False)
    assert not any(t.startswith("w") for _, t in ch.pending)


# ----------------------------------------------------------------------------- in the match

def _at_targets(m: Match, side: int) -> np.ndarray:
    """Put the kicking side's players on their formation targets (own frame), at rest; the targets (11, 2)."""
    f = m.field
    sign = np.array([[[1.0]], [[-1.0]]])
    ball = f.pos[0][None, :] * sign[:, 0]
    mates = f.pos[1:].reshape(2, 11, 2) * sign
    target = m.pair.targets(ball, mates[::-1], np.zeros((2, 2)))[side]
    f.pos[1 + 11 * side:12 + 11 * side] = target * (1.0 - 2.0 * side)
    f.vel[:] = 0.0
    return target


@pytest.mark.parametrize("side", [0, 1])
def test_match_flags_the_kicking_teams_far_or_tired_players_only(side):
    m = Match(MatchConfig(max_cycles=50), seed=0)
    f, sgn = m.field, 1.0 - 2.0 * side
    f.pos[0] = (5.0 * sgn, 3.0 * sgn)
    f.vel[0] = 0.0
    m.referee.restart("free_kick_" + "lr"[side], side)
    target = _at_targets(m, side)
    first = 1 + 11 * side
    assert not m._wait_flags().any()  # all at their spots, rested
    # left_7 / right_7 15 m behind its spot, away from the ball: max(0.2 * |ball - target|, 1) + 6 < 15
    far = first + 6
    f.pos[far] = (target[6] + (-15.0, 0.0)) * sgn
    assert max(0.2 * np.hypot(*(np.array([5.0, 3.0]) - target[6])), 1.0) + 6.0 < 15.0
    # the taker (nearest the ball) and the goalie, both far from their spots, never ask
    taker = first + 2  # a centre back, 0.5 m from the ball
    f.pos[taker] = (4.5 * sgn, 3.0 * sgn)
    assert np.hypot(*(target[2] - (4.5, 3.0))) > 0.2 * np.hypot(*(target[2] - (5.0, 3.0))) + 7.0
    f.pos[first] = (target[0] + (20.0, 0.0)) * sgn
    m.energy.stamina[first + 3] = 0.6 * P.stamina_max  # tired at its spot
    m.energy.stamina[12 - first + 4] = 0.1 * P.stamina_max  # a tired opponent: not its set play
    flags = m._wait_flags()
    assert np.nonzero(flags)[0].tolist() == sorted([far, first + 3])
    m.referee.play_mode, m.referee.restart_side = "play_on", None
    assert m._wait_flags() is None


def test_kick_offs_have_no_wait_requests():
    m = Match(MatchConfig(max_cycles=50), seed=0)
    assert m.referee.play_mode == "kick_off_l"
    m.energy.stamina[:] = 0.1 * P.stamina_max
    assert m._wait_flags() is None


def test_in_a_game_only_the_kicking_side_asks_to_wait_in_its_set_plays():
    """Seed 3: a foul at cycle ~170 gives the right team foul_charge_r then free_kick_r (measured: 26 ``w``
    in 600 cycles, from cycle 178). Every ``w`` is said in a set play by a field player of its side,
    not the taker, and is heard as its other items."""
    m = Match(MatchConfig(max_cycles=260), seed=3)
    n = 0
    while not m.done:
        m.step()
        for s, text in m.audio.pending:
            if not text.startswith("w"):
                continue
            n += 1
            side = (s - 1) // 11
            ref = m.referee
            assert ref.set_play() and ref.restart_side == side
            assert m.wait_requests[s] and s not in (1, 12)
            assert len(text) <= sm.SAY_MSG_SIZE and text[1:2] in ("", "b", "P", "Q", "s", "e", "g", "r")
        if m.wait_requests is not None:
            said = {s for s, t in m.audio.pending if t.startswith("w")}
            assert said == set(np.nonzero(m.wait_requests)[0].tolist())
    assert n >= 5
