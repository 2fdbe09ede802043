"""The say/hear rules of core/hear.py: known answers worked by hand, and properties."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ss2d_env.core.hear import (
    Delivery,
    HearRules,
    deliver,
    draw,
    full_slots,
    hear_candidates,
    hear_direction,
    in_hearing_range,
    say_accepted,
    update_capacity,
)

# ---------------------------------------------------------------- parameters


def test_rules_defaults_are_rcssserver_19():
    r = HearRules()
    assert (r.audio_cut_dist, r.hear_max, r.hear_inc, r.hear_decay, r.say_msg_size) == (50.0, 1, 1, 1, 10)


def test_rules_from_a_game_log_mapping():
    r = HearRules.from_mapping({"audio_cut_dist": 40.0, "hear_max": 2.0, "hear_decay": 1.0, "say_msg_size": 10.0,
                                "visible_distance": 3.0})
    assert (r.audio_cut_dist, r.hear_max, r.hear_inc, r.hear_decay) == (40.0, 2, 1, 1)
    assert isinstance(r.hear_max, int)


@pytest.mark.parametrize("kw, field", [({"hear_max": -1}, "hear_max"), ({"audio_cut_dist": float("nan")},
                                       "audio_cut_dist"), ({"say_msg_size": 2.5}, "say_msg_size")])
def test_rules_bad_values_name_the_field(kw, field):
    with pytest.raises(ValueError, match=field):
        HearRules(**kw)


def test_rules_from_mapping_rejects_a_fractional_integer():
    with pytest.raises(ValueError, match="hear_inc"):
        HearRules.from_mapping({"hear_inc": 1.5})


def test_say_longer_than_say_msg_size_is_dropped():
    assert say_accepted("0123456789")
    assert not say_accepted("0123456789A")
    assert say_accepted("")
    assert not say_accepted("abc", HearRules(say_msg_size=2))

# ---------------------------------------------------------------- who caches a say


def test_distance_just_inside_and_outside_50m():
    speakers = [[10.0 + 49.999, 5.0], [10.0 + 50.0, 5.0], [10.0 + 50.001, 5.0], [10.0 + 30.0, 5.0 - 40.0]]
    assert in_hearing_range(speakers, [10.0, 5.0]).tolist() == [True, True, False, True]  # 30-40-50 is in
    assert in_hearing_range(speakers, [10.0, 5.0], HearRules(audio_cut_dist=49.9995)).tolist() == [
        True, False, False, False]


def test_candidates_exclude_self_and_apply_the_ears():
    # speakers: listener itself (id 3), a teammate (id 5), an opponent (id 14), a far teammate (id 7)
    xy = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [60.0, 0.0]]
    team, ids = [0, 0, 1, 0], [3, 5, 14, 7]
    got = hear_candidates(xy, team, ids, [0.0, 0.0], 0, 3, ear=(True, True))
    assert got.tolist() == [False, True, True, False]
    # (ear (off opp)): the opponent's say is never cached; the teammate's still is
    assert hear_candidates(xy, team, ids, [0.0, 0.0], 0, 3, ear=(True, False)).tolist() == [False, True, False, False]
    # (ear (off our)): only the opponent
    assert hear_candidates(xy, team, ids, [0.0, 0.0], 0, 3, ear=(False, True)).tolist() == [False, False, True, False]
    # the same id on the other team is not the listener
    assert hear_candidates([[0.0, 0.0]], [1], [3], [0.0, 0.0], 0, 3).tolist() == [True]

# ---------------------------------------------------------------- direction


def test_direction_is_relative_to_the_body_and_truncated():
    me = [10.0, -5.0]
    # body 90 deg (facing +y, "down"): a speaker straight down is 0, one to +x is -90, one to -x is 90
    got = hear_direction(me, 90.0, [[10.0, 5.0], [20.0, -5.0], [0.0, -5.0], [10.0, -15.0]])
    assert got.tolist() == [0, -90, 90, 180] or got.tolist() == [0, -90, 90, -180]
    # 30.7 deg and -30.7 deg off the body: truncated toward zero (30, -30), not rounded (31) nor floored (-31)
    t = math.radians(30.7)
    got = hear_direction([0.0, 0.0], 0.0, [[math.cos(t), math.sin(t)], [math.cos(t), -math.sin(t)]])
    assert got.tolist() == [30, -30]
    # the wrap: body 170, speaker at -169.5 deg -> +20.5 -> 20
    t = math.radians(-169.5)
    assert hear_direction([0.0, 0.0], 170.0, [[math.cos(t), math.sin(t)]]).tolist() == [20]
    # a speaker on the listener's spot: its angle is 0 (rcssserver's th() of a null vector), so -body
    assert hear_direction([1.0, 1.0], 45.0, [[1.0, 1.0]]).tolist() == [-45]

# ---------------------------------------------------------------- capacity


def test_capacity_one_message_per_step_with_v19_defaults():
    r = HearRules()
    cap = update_capacity(0, r)
    assert cap == 1
    assert full_slots(cap, r) == (1, 0)  # one full message, then nothing left
    assert full_slots(0, r) == (0, 0)
    assert update_capacity(1, r) == 1  # capped at hear_max


def test_capacity_general_parameters():
    r = HearRules(hear_max=5, hear_inc=2, hear_decay=2)
    assert [update_capacity(c, r) for c in (0, 2, 4, 5)] == [2, 4, 5, 5]
    assert full_slots(5, r) == (2, 1)
    assert full_slots(1, r) == (0, 1)
    assert full_slots(3, HearRules(hear_decay=0))[1] == 3  # decay 0: everything passes, nothing spent

# ---------------------------------------------------------------- the focused / unfocused choice


def test_attention_target_spoke_within_range_is_delivered():
    d = deliver([3, 5, 7], focus=5, slots=1)
    assert d == Delivery((1,), (), 0) and d.determined
    assert draw(d, np.random.default_rng(0)) == (1,)


def test_attention_target_silent_means_a_random_pick():
    d = deliver([3, 7], focus=5, slots=1)
    assert d == Delivery((), (0, 1), 1) and not d.determined
    assert d.candidates() == (0, 1)
    picks = {draw(d, np.random.default_rng(s)) for s in range(40)}
    assert picks == {(0,), (1,)}  # both happen


def test_one_candidate_or_attention_off():
    assert deliver([7], focus=5, slots=1) == Delivery((0,), (), 0)
    assert deliver([7], focus=None, slots=1) == Delivery((0,), (), 0)
    assert deliver([3, 7], focus=None, slots=1) == Delivery((), (0, 1), 1)
    assert deliver([], focus=5, slots=1) == Delivery((), (), 0)


def test_no_capacity_delivers_nothing():
    d = deliver([3, 5], focus=5, slots=0)
    assert d == Delivery((), (), 0) and draw(d, np.random.default_rng(0)) == ()


def test_two_slots_attention_first_then_one_drawn():
    d = deliver([3, 5, 7, 9], focus=5, slots=2)
    assert d == Delivery((1,), (0, 2, 3), 1)
    assert deliver([3, 5, 7], focus=5, slots=3) == Delivery((1, 0, 2), (), 0)


def test_attended_player_saying_twice_with_one_slot_draws_between_its_messages():
    assert deliver([5, 3, 5], focus=5, slots=1) == Delivery((), (0, 2), 1)

# ---------------------------------------------------------------- properties


@settings(max_examples=200, deadline=None)
@given(st.lists(st.integers(0, 6), max_size=8), st.one_of(st.none(), st.integers(0, 6)), st.integers(0, 4),
       st.integers(0, 2 ** 31))
def test_delivery_properties(speakers, focus, slots, seed):
    d = deliver(speakers, focus, slots)
    got = draw(d, np.random.default_rng(seed))
    assert len(set(got)) == len(got) == min(slots, len(speakers))  # as many as the capacity allows, no repeat
    assert set(got) <= set(range(len(speakers)))
    n_focus = sum(s == focus for s in speakers)
    # the attended speaker's messages come first: all of them if they fit, else only them
    assert sum(speakers[i] == focus for i in got) == min(n_focus, len(got))
    drawn_at_random = slots > 0 and (n_focus > slots or (n_focus < slots and len(speakers) > slots))
    assert d.determined == (not drawn_at_random)


@settings(max_examples=300, deadline=None)
@given(st.floats(-60, 60), st.floats(-40, 40), st.floats(-60, 60), st.floats(-40, 40), st.floats(-179.9, 180))
def test_direction_within_one_degree_of_the_true_body_relative_angle(lx, ly, sx, sy, body):
    if math.hypot(sx - lx, sy - ly) < 1e-3:
        return
    true = math.degrees(math.atan2(sy - ly, sx - lx)) - body
    true = (true + 180.0) % 360.0 - 180.0
    got = int(hear_direction([lx, ly], body, [[sx, sy]])[0])
    assert -180 <= got <= 180
    diff = abs(got - true)
    assert min(diff, 360 - diff) < 1.0 + 1e-9
    assert abs(got) <= abs(true) + 1e-9 or abs(abs(true) - 180.0) < 1e-6  # toward zero


@settings(max_examples=200, deadline=None)
@given(st.floats(-60, 60), st.floats(-40, 40), st.floats(-60, 60), st.floats(-40, 40), st.floats(0, 120))
def test_range_is_symmetric_and_is_the_euclidean_cut(ax, ay, bx, by, cut):
    r = HearRules(audio_cut_dist=cut)
    ab = bool(in_hearing_range([[ax, ay]], [bx, by], r)[0])
    assert ab == bool(in_hearing_range([[bx, by]], [ax, ay], r)[0])
    d = math.hypot(ax - bx, ay - by)
    if abs(d - cut) > 1e-9:
        assert ab == (d < cut)
