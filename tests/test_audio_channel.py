"""The match's audio channel (core/audio.py) on hand-made says: who hears whom, decoding, the tracker.

Known answers are worked out by hand from the rules (rcssserver 19: teammates only, never oneself,
``audio_cut_dist`` 50 m in the say's state, the attended speaker first, else a uniform pick;
librcsc's say formats and frames), not produced by the code under test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ss2d_env.core import say_messages as sm
from ss2d_env.core.audio import NO_SPEAKER, AudioChannel, ball_velocity_changed
from ss2d_env.core.constants import COUNT_MAX
from ss2d_env.core.params import ServerParams
from ss2d_env.core.tracker import Tracker

P = ServerParams()
# half a grid step per axis [m] of the formats used here: P/Q/R 0.63 m, B's player 1 m,
# b/B's ball x 105/1023 m, y 68/511 m, velocity 3/31 m/cycle
HALF_P = 0.63 / 2 + 1e-9
HALF_BP = 0.5 + 1e-9
HALF_BALL = (105.0 / 1023.0 / 2 + 1e-9, 68.0 / 511.0 / 2 + 1e-9)
HALF_VEL = 3.0 / 31.0 / 2 + 1e-9


class StubRng:
    """Returns the given values from ``random(n)``, in order, and records how many were asked for."""

    def __init__(self, values=()):
        self.values = list(values)
        self.asked = []

    def random(self, size=None):
        n = 1 if size is None else int(size)
        self.asked.append(n)
        if n > len(self.values):
            raise AssertionError(f"{n} draws asked, only {len(self.values)} prepared")
        out, self.values = self.values[:n], self.values[n:]
        return np.array(out, dtype=np.float64)


def _channel(says, positions, attention=None, rng=None):
    """A channel with ``says`` [(speaker, text)] pending, said with players at ``positions`` {index: (x, y)}.

    Players not named stand at (0, 0), all within range of each other.
    """
    ch = AudioChannel(P, rng if rng is not None else np.random.default_rng(0))
    ch.pending = list(says)
    pos = np.zeros((23, 2))
    for i, xy in positions.items():
        pos[i] = xy
    ch.pending_pos = pos
    for lis, spk in (attention or {}).items():
        ch.attention[lis] = spk
    return ch


TEXT = "PajQ"  # any valid text: deliver does not read it


# ----------------------------------------------------------------------------- deliver: who hears whom

def test_listeners_hear_only_teammates_never_themselves():
    ch = _channel([(9, TEXT)], {})  # everybody at (0, 0): all within range
    heard = ch.deliver()
    left = [i for i in range(1, 12) if i != 9]
    assert heard[left].tolist() == [9] * 10
    assert heard[9] == NO_SPEAKER  # the only speaker: itself is no candidate
    assert heard[12:].tolist() == [NO_SPEAKER] * 11  # the right team's ears are off for the left
    assert heard[0] == NO_SPEAKER  # row 0 (the ball) unused


def test_right_speaker_heard_by_right_team_only():
    ch = _channel([(20, TEXT)], {})
    heard = ch.deliver()
    assert heard[1:12].tolist() == [NO_SPEAKER] * 11
    assert heard[[i for i in range(12, 23) if i != 20]].tolist() == [20] * 10
    assert heard[20] == NO_SPEAKER


@pytest.mark.parametrize("dx, expected", [(49.9, 3), (50.1, NO_SPEAKER)])
def test_range_audio_cut_dist(dx, expected):
    # listener 2 at (0, 0), speaker 3 dx metres away along a diagonal (range is Euclidean)
    ang = math.radians(30.0)
    ch = _channel([(3, TEXT)], {2: (-20.0, -10.0), 3: (-20.0 + dx * math.cos(ang), -10.0 + dx * math.sin(ang))})
    assert ch.deliver()[2] == expected


def test_range_is_measured_in_the_say_state():
    """The positions when the says were made count (pending_pos), not those of the hearing cycle."""
    tr = Tracker(P, np.arange(1, 23))
    say_pos = {2: (0.0, 0.0), 3: (40.0, 0.0)}
    text = sm.encode_say([sm.Players(((7, (10.0, 5.0)),))])
    now = np.zeros((23, 2))
    now[3] = (-52.0, 30.0)  # now speaker 3 is 60 m from listener 2 (at (0, 0))
    ch = _channel([(3, text)], say_pos)
    ch.step(tr, 5, True, now, np.zeros((23, 2)), np.zeros(23), np.full(23, P.stamina_max), False)
    assert ch.heard_speaker[2] == 3
    # and the other way round: near now, out of range when said
    ch = _channel([(3, text)], {2: (0.0, 0.0), 3: (-52.0, 30.0)})
    ch.step(Tracker(P, np.arange(1, 23)), 5, True, np.zeros((23, 2)), np.zeros((23, 2)), np.zeros(23),
            np.full(23, P.stamina_max), False)
    assert ch.heard_speaker[2] == NO_SPEAKER


def test_attended_speaker_wins_when_it_spoke_in_range():
    says = [(3, TEXT), (5, TEXT), (7, TEXT)]
    rng = StubRng([0.0] * 20)  # a draw would give the first in-range speaker (3)
    ch = _channel(says, {}, attention={2: 7, 4: 5}, rng=rng)
    heard = ch.deliver()
    assert heard[2] == 7 and heard[4] == 5
    # nobody else attends: listeners 1, 6, 8..11 draw (speakers 3, 5, 7 draw among the two others)
    assert heard[6] == 3


def test_attended_speaker_out_of_range_or_silent_falls_back_to_the_draw():
    says = [(3, TEXT), (5, TEXT), (7, TEXT)]
    far = {i: (0.0, 0.0) for i in range(1, 23)}
    far[7] = (51.0, 0.0)  # 7 spoke, but 51 m from everybody
    ch = _channel(says, far, attention={2: 7, 4: 10}, rng=StubRng([0.99] * 10))  # 10 did not speak
    heard = ch.deliver()
    # in range for 2 and 4: speakers 3 and 5 (ranks 0, 1); u = 0.99 -> floor(0.99 * 2) = 1 -> 5
    assert heard[2] == 5 and heard[4] == 5


def test_pick_among_several_follows_the_draw_by_rank():
    """Listener l draws u: the floor(u * n)-th of the n in-range teammates in say order."""
    says = [(3, TEXT), (5, TEXT), (7, TEXT)]
    listeners = [1, 2, 4, 6, 8, 9, 10, 11]  # left players that spoke not: three candidates each
    expected = [3, 5, 7, 7, 5, 3, 7, 3]
    # speakers 3, 5, 7 have two candidates each (the two others) and draw too, in object order
    values = {1: 0.0, 2: 0.34, 3: 0.6, 4: 0.67, 5: 0.2, 6: 0.999, 7: 0.7, 8: 0.5, 9: 0.1, 10: 0.9, 11: 0.32}
    rng = StubRng([values[i] for i in range(1, 12)])
    heard = _channel(says, {}, rng=rng).deliver()
    assert heard[listeners].tolist() == expected
    assert heard[3] == 7  # candidates (5, 7): floor(0.6 * 2) = 1 -> 7
    assert heard[5] == 3  # candidates (3, 7): floor(0.2 * 2) = 0 -> 3
    assert heard[7] == 5  # candidates (3, 5): floor(0.7 * 2) = 1 -> 5
    assert sum(rng.asked) == 11  # one draw per listener that had to choose, none for the right team


def test_single_candidate_needs_no_draw():
    rng = StubRng([])  # any draw fails
    heard = _channel([(3, TEXT), (14, TEXT)], {}, rng=rng).deliver()
    assert heard[2] == 3 and heard[13] == 14


def test_pick_is_uniform():
    """Chi-square over many cycles: each of 4 in-range teammates heard ~1/4 of the time."""
    says = [(2, TEXT), (4, TEXT), (6, TEXT), (8, TEXT)]
    ch = _channel(says, {}, rng=np.random.default_rng(12345))
    n = 2000
    counts = {2: 0, 4: 0, 6: 0, 8: 0}
    for _ in range(n):
        counts[int(ch.deliver()[10])] += 1
    chi2 = sum((c - n / 4) ** 2 / (n / 4) for c in counts.values())
    assert chi2 < 16.3  # 3 degrees of freedom, p = 0.001


def test_recorded_choices_replace_the_draw():
    says = [(3, TEXT), (5, TEXT), (7, TEXT)]
    choices = np.full(23, NO_SPEAKER)
    choices[2], choices[4] = 7, 5
    choices[13] = 3  # a listener with no candidate hears nothing, whatever the record says
    heard = _channel(says, {}, attention={2: 3}, rng=StubRng([])).deliver(choices)
    assert heard[2] == 7  # the record wins over the attention too
    assert heard[4] == 5
    assert heard[13] == NO_SPEAKER


def test_no_pending_says_nobody_hears():
    heard = _channel([], {}, attention={2: 3}, rng=StubRng([])).deliver()
    assert heard.tolist() == [NO_SPEAKER] * 23


# ----------------------------------------------------------------------------- step: decoding, the tracker

def _step(ch, tracker=None, cycle=10):
    tr = tracker if tracker is not None else Tracker(P, np.arange(1, 23))
    ch.step(tr, cycle, True, ch.pending_pos.copy(), np.zeros((23, 2)), np.zeros(23), np.full(23, P.stamina_max),
            False)
    return tr


def _say_only(ch, says):
    """Replace what Talk decided with ``says`` (or nothing) for the next step."""
    ch.pending = list(says)


def test_left_players_message_decoded_to_the_global_frame():
    text = sm.encode_say([sm.Players(((7, (10.0, 5.0)), (14, (-20.0, 8.0))))])  # 14 = the opponents' 3
    ch = _channel([(9, text)], {9: (0.0, 0.0), 2: (10.0, 0.0), 13: (1.0, 1.0)})
    _step(ch)
    assert ch.heard_speaker[2] == 9
    np.testing.assert_allclose(ch.heard_pos[2, 7], (10.0, 5.0), atol=HALF_P)
    np.testing.assert_allclose(ch.heard_pos[2, 14], (-20.0, 8.0), atol=HALF_P)
    assert ch.heard_from[2, 7] == 9 and ch.heard_from[2, 14] == 9
    assert ch.heard_count[2, 7] == 0 and ch.heard_count[2, 14] == 0
    assert np.isnan(ch.heard_pos[2, 0]).all() and ch.heard_from[2, 0] == NO_SPEAKER
    assert ch.heard_count[2, 0] == COUNT_MAX
    assert np.isnan(ch.heard_pos[13]).all()  # an opponent does not hear it
    assert np.isnan(ch.heard_vel[2, 7]).all()  # P/Q/R carry no velocity


def test_right_players_message_rotated_by_180_deg():
    # right_9 (object 20) says, in its team frame, its teammate 7 at (10, 5) and its opponent 3 at (-20, 8)
    text = sm.encode_say([sm.Players(((7, (10.0, 5.0)), (14, (-20.0, 8.0))))])
    ch = _channel([(20, text)], {20: (0.0, 0.0), 13: (-10.0, 0.0), 2: (1.0, 1.0)})
    _step(ch)
    assert ch.heard_speaker[13] == 20
    np.testing.assert_allclose(ch.heard_pos[13, 18], (-10.0, -5.0), atol=HALF_P)  # right_7
    np.testing.assert_allclose(ch.heard_pos[13, 3], (20.0, -8.0), atol=HALF_P)  # left_3
    assert ch.heard_from[13, 18] == 20 and ch.heard_from[13, 3] == 20
    assert np.isnan(ch.heard_pos[2]).all()


def test_right_ball_player_message_global_ball_and_velocity():
    item = sm.BallPlayer((11.0, 4.5), (0.94, -0.47), 7, (12.2, 6.1), 30.0)
    ch = _channel([(20, sm.encode_say([item]))], {})
    _step(ch)
    assert ch.heard_speaker[13] == 20
    assert np.all(np.abs(ch.heard_pos[13, 0] - (-11.0, -4.5)) <= HALF_BALL)
    np.testing.assert_allclose(ch.heard_vel[13, 0], (-0.94, 0.47), atol=HALF_VEL)
    np.testing.assert_allclose(ch.heard_pos[13, 18], (-12.2, -6.1), atol=HALF_BP)
    assert ch.heard_count[13, 0] == 0 and ch.heard_count[13, 18] == 0
    assert ch.heard_from[13, 0] == 20


def test_item_about_the_listener_itself_is_ignored():
    text = sm.encode_say([sm.Players(((2, (10.0, 5.0)), (7, (-3.0, 4.0))))])
    ch = _channel([(9, text)], {})
    _step(ch)
    assert ch.heard_speaker[2] == 9 and ch.heard_speaker[7] == 9
    assert np.isnan(ch.heard_pos[2, 2]).all() and ch.heard_count[2, 2] == COUNT_MAX
    np.testing.assert_allclose(ch.heard_pos[2, 7], (-3.0, 4.0), atol=HALF_P)
    assert np.isnan(ch.heard_pos[7, 7]).all()
    np.testing.assert_allclose(ch.heard_pos[7, 2], (10.0, 5.0), atol=HALF_P)


def test_heard_count_grows_by_one_per_cycle_and_rows_clear():
    text = sm.encode_say([sm.Players(((7, (10.0, 5.0)),))])
    ch = _channel([(9, text)], {})
    tr = _step(ch, cycle=10)
    assert ch.heard_count[2, 7] == 0
    for k in (1, 2, 3):
        _say_only(ch, [])
        _step(ch, tr, cycle=10 + k)
        assert ch.heard_count[2, 7] == k
        assert ch.heard_speaker[2] == NO_SPEAKER
        assert np.isnan(ch.heard_pos[2, 7]).all() and ch.heard_from[2, 7] == NO_SPEAKER
    ch.heard_count[2, 7] = COUNT_MAX - 1
    for _ in range(2):
        _say_only(ch, [])
        _step(ch, tr, cycle=20)
        assert ch.heard_count[2, 7] == COUNT_MAX  # capped


def test_hearing_reaches_the_tracker():
    """Tracker.hear_many: a slot not seen for 2+ cycles takes the heard position, pos_count 1."""
    tr = Tracker(P, np.arange(1, 23))
    tr.pos[1, 8] = (30.0, 30.0)
    tr.counts[:, 1, 8] = 0  # listener 2 (row 1) saw left_8 this cycle: a heard position does not replace it
    text = sm.encode_say([sm.Players(((7, (10.0, 5.0)), (8, (-3.0, 4.0)), (12, (20.0, -7.0))))])
    ch = _channel([(9, text)], {})
    _step(ch, tr)
    np.testing.assert_array_equal(tr.pos[1, 7], ch.heard_pos[2, 7])
    np.testing.assert_allclose(tr.pos[1, 7], (10.0, 5.0), atol=HALF_P)
    assert tr.pos_count[1, 7] == 1 and tr.pos_count[1, 12] == 1
    assert tr.seen_pos_count[1, 7] == COUNT_MAX  # seen_pos_count counts sightings only
    np.testing.assert_array_equal(tr.pos[1, 8], (30.0, 30.0))
    assert tr.pos_count[1, 8] == 0
    assert tr.pos_count[12, 7] == COUNT_MAX  # right_2 (row 12) heard nothing


# ----------------------------------------------------------------------------- ball_velocity_changed

DECAY = P.ball_decay  # 0.94


@pytest.mark.parametrize("prev, cur, expected", [
    ((0.0, 0.0), (0.0, 0.0), False),  # no change
    ((1.2, -0.4), (1.2, -0.4), False),
    ((1.0, 0.0), (1.0 * DECAY, 0.0), False),  # plain decay
    # faster by more than 0.1 (any speed)
    ((0.3, 0.0), (0.41, 0.0), True),
    ((0.3, 0.0), (0.39, 0.0), False),
    # slower than half the decayed speed, prev > 0.5: 1.0 * 0.94 * 0.5 = 0.47
    ((1.0, 0.0), (0.46, 0.0), True),
    ((1.0, 0.0), (0.48, 0.0), False),
    ((1.0, 0.0), (0.0, 0.0), True),  # stopped (trapped)
    ((0.5, 0.0), (0.0, 0.0), False),  # prev not > 0.5
    # turned by more than 20 deg, prev > 0.5
    ((1.0, 0.0), (0.9 * math.cos(math.radians(21)), 0.9 * math.sin(math.radians(21))), True),
    ((1.0, 0.0), (0.9 * math.cos(math.radians(-21)), 0.9 * math.sin(math.radians(-21))), True),
    ((1.0, 0.0), (0.9 * math.cos(math.radians(19)), 0.9 * math.sin(math.radians(19))), False),
    # across +-180 deg: 175 deg -> -170 deg is a 15 deg turn
    ((math.cos(math.radians(175)), math.sin(math.radians(175))),
     (0.9 * math.cos(math.radians(-170)), 0.9 * math.sin(math.radians(-170))), False),
    ((math.cos(math.radians(175)), math.sin(math.radians(175))),
     (0.9 * math.cos(math.radians(-150)), 0.9 * math.sin(math.radians(-150))), True),
    ((0.4, 0.0), (0.0, 0.4), False),  # a 90 deg turn of a slow ball (prev not > 0.5)
])
def test_ball_velocity_changed(prev, cur, expected):
    assert bool(ball_velocity_changed(np.array(prev), np.array(cur), DECAY)) == expected


# ----------------------------------------------------------------------------- survivors of the mutation run

def test_a_message_without_objects_does_not_stop_the_others():
    # left_2 says only its stamina (no heard object), right_20 a player: right listeners still hear it
    stamina = sm.encode_say([sm.Stamina(0.5, 4000.0)])
    player = sm.encode_say([sm.Players(((3, (10.0, 5.0)),))])  # the right speaker's frame: its own unum 3
    ch = _channel([(2, stamina), (20, player)], {})
    _step(ch)
    assert ch.heard_speaker[5] == 2 and np.isnan(ch.heard_pos[5]).all()
    assert ch.heard_speaker[13] == 20
    np.testing.assert_allclose(ch.heard_pos[13, 14], (-10.0, -5.0), atol=HALF_P)  # right_3, rotated 180 deg


def test_a_self_item_tells_of_the_speaker():
    # S carries no number: the decoder takes the speaker's (left_6), heard by its teammates
    text = sm.encode_say([sm.Self(6, (-12.0, 4.0), 30.0, 6000.0)])
    ch = _channel([(6, text)], {})
    _step(ch)
    assert ch.heard_speaker[3] == 6 and ch.heard_from[3, 6] == 6
    np.testing.assert_allclose(ch.heard_pos[3, 6], (-12.0, 4.0), atol=0.4)


def test_exactly_audio_cut_dist_is_heard():
    ch = _channel([(9, TEXT)], {9: (0.0, 0.0), 2: (30.0, 40.0), 3: (30.0, 40.0001)})  # 50 m and a hair more
    heard = ch.deliver()
    assert heard[2] == 9 and heard[3] == NO_SPEAKER


def test_the_channel_uses_its_rules():
    from ss2d_env.core.hear import HearRules

    ch = AudioChannel(P, np.random.default_rng(0), HearRules(audio_cut_dist=10.0))
    ch.pending = [(9, TEXT)]
    ch.pending_pos = np.zeros((23, 2))
    ch.pending_pos[2] = (20.0, 0.0)
    assert ch.deliver()[2] == NO_SPEAKER and ch.deliver()[3] == 9


def test_step_passes_the_play_mode_to_the_talk():
    # cycle 0, ball at x = 0: in play_on the left goalie is skipped (the sender is unum 2), else unum 1
    speakers = {}
    for play_on in (True, False):
        ch = AudioChannel(P, np.random.default_rng(0))
        tr = Tracker(P, np.arange(1, 23))
        tr.set_self(np.zeros((23, 2)), np.zeros((23, 2)), np.zeros(23))
        ch.step(tr, 0, play_on, np.zeros((23, 2)), np.zeros((23, 2)), np.zeros(23), np.full(23, 8000.0), False)
        speakers[play_on] = {s for s, _ in ch.pending}
    assert 2 in speakers[True] and 1 not in speakers[True]
    assert 1 in speakers[False]


def test_the_says_positions_are_a_copy():
    ch = AudioChannel(P, np.random.default_rng(0))
    tr = Tracker(P, np.arange(1, 23))
    pos = np.zeros((23, 2))
    ch.step(tr, 0, True, pos, np.zeros((23, 2)), np.zeros(23), np.full(23, 8000.0), False)
    pos[:] = 99.0  # the field moves on in place
    assert (ch.pending_pos == 0.0).all()
