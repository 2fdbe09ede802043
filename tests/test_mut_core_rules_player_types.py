"""Known-answer tests for core/player_types.py (mutation-driven).

The generation rule (module doc, rcssserver heteroplayer.cpp): a trade-off whose delta range has
min == max takes min without a draw, so with every range degenerate a type is fixed and can be
worked out by hand. The default type 0 is the server_param values.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ss2d_env.core.params import ServerParams
from ss2d_env.core.player_types import (
    PLAYER_TYPE_NAMES,
    PlayerParams,
    PlayerType,
    default_player_type,
    generate_player_types,
    player_type_from_mapping,
)


def test_default_type_is_the_server_param_values():
    t = default_player_type()
    want = dict(id=0, player_speed_max=1.05, stamina_inc_max=45.0, player_decay=0.4, inertia_moment=5.0,
                dash_power_rate=0.006, player_size=0.3, kickable_margin=0.7, kick_rand=0.1, extra_stamina=50.0,
                effort_max=1.0, effort_min=0.6, kick_power_rate=0.027, foul_detect_probability=0.5,
                catchable_area_l_stretch=1.0, unum_far_length=20.0, unum_too_far_length=40.0,
                dist_noise_rate=0.0125, focus_dist_noise_rate=0.0125, land_dist_noise_rate=0.00125,
                land_focus_dist_noise_rate=0.00125)
    assert {k: getattr(t, k) for k in want} == want
    assert t.team_far_length == pytest.approx(np.hypot(105.0, 68.0))
    assert default_player_type(type_id=4).id == 4


def test_default_type_follows_server_params_and_mappings():
    t = default_player_type(ServerParams(player_decay=0.5, dist_noise_rate=0.02, unum_far_length=15.0))
    assert t.player_decay == 0.5 and t.dist_noise_rate == 0.02 and t.unum_far_length == 15.0
    assert t.land_dist_noise_rate == 0.00125
    t = default_player_type({"kick_rand": 0.2, "unum_far_length": 10})
    assert t.kick_rand == 0.2 and t.unum_far_length == 10.0 and type(t.unum_far_length) is float
    assert t.dist_noise_rate == 0.0125 and t.land_focus_dist_noise_rate == 0.00125  # from the server table
    t = default_player_type({"dist_noise_rate": 0.03})
    assert t.dist_noise_rate == 0.03


def test_derived_values_of_the_default_type():
    t = default_player_type()
    assert t.real_speed_max() == pytest.approx(100 * 0.006 * 1.0 / 0.6)  # 1.0 m/cycle
    assert t.real_speed_max(50.0) == pytest.approx(0.5)
    assert t.kickable_area() == pytest.approx(1.085)
    assert t.kickable_area(0.1) == pytest.approx(1.1)
    s = dataclasses.replace(t, catchable_area_l_stretch=1.25)
    assert s.catchable_area_l() == pytest.approx(1.5) and s.catchable_area_l(2.0) == pytest.approx(2.5)
    assert t.stamina_cost_at_max_speed() == pytest.approx(1.05 * 0.6 / 0.006 - 45.0)  # 60
    d = t.as_dict()
    assert list(d)[0] == "id" and tuple(d) == PLAYER_TYPE_NAMES and len(PLAYER_TYPE_NAMES) == 30


# every trade-off fixed (min == max): one possible type, worked out below
FIXED = dict(player_speed_max_delta_min=0.05, player_speed_max_delta_max=0.05, stamina_inc_max_delta_factor=-100.0,
             player_decay_delta_min=0.1, player_decay_delta_max=0.1, inertia_moment_delta_factor=25.0,
             dash_power_rate_delta_min=0.001, dash_power_rate_delta_max=0.001, player_size_delta_factor=-100.0,
             new_dash_power_rate_delta_min=-0.001, new_dash_power_rate_delta_max=-0.001,
             new_stamina_inc_max_delta_factor=-6000.0, kickable_margin_delta_min=0.05, kickable_margin_delta_max=0.05,
             kick_rand_delta_factor=1.0, extra_stamina_delta_min=20.0, extra_stamina_delta_max=20.0,
             effort_max_delta_factor=-0.004, effort_min_delta_factor=-0.004, kick_power_rate_delta_min=0.001,
             kick_power_rate_delta_max=0.001, foul_detect_probability_delta_factor=10.0,
             catchable_area_l_stretch_min=1.2, catchable_area_l_stretch_max=1.2, player_types=4)
# speed 1.05 + 0.05; decay 0.4 + 0.1, inertia 5 + 0.1 * 25; size 0.3 + 0.001 * -100;
# dash rate 0.006 - 0.001 (the new_dash draw replaces the first), stamina_inc 45 + 0.001 * 6000;
# margin 0.7 + 0.05, kick_rand 0.1 + 0.05; extra 50 + 20, effort_max 1 - 0.08, effort_min 0.6 - 0.08;
# kick_power_rate 0.027 + 0.001, foul 0.5 + 0.001 * 10; stretch 1.2.
# real speed = 100 * 0.005 * 0.92 / (1 - 0.5) = 0.92, inside (0.75, 1.1): accepted
FIXED_TYPE = dict(player_speed_max=1.1, stamina_inc_max=51.0, player_decay=0.5, inertia_moment=7.5,
                  dash_power_rate=0.005, player_size=0.2, kickable_margin=0.75, kick_rand=0.15, extra_stamina=70.0,
                  effort_max=0.92, effort_min=0.52, kick_power_rate=0.028, foul_detect_probability=0.51,
                  catchable_area_l_stretch=1.2)


def _check(t: PlayerType, want: dict, type_id: int) -> None:
    assert t.id == type_id
    for name, value in want.items():
        assert getattr(t, name) == pytest.approx(value, rel=1e-12, abs=1e-15), name


def test_fixed_ranges_give_the_hand_worked_type():
    types = generate_player_types(None, PlayerParams(**FIXED), seed=0)
    assert len(types) == 4
    assert types[0] == default_player_type()
    for i in (1, 2, 3):
        _check(types[i], FIXED_TYPE, i)
    assert types[1].unum_far_length == 20.0 and types[1].dist_noise_rate == 0.0125


def test_fixed_ranges_take_the_observation_lengths_of_the_server():
    types = generate_player_types(ServerParams(unum_far_length=12.0), FIXED, seed=1)
    assert types[2].unum_far_length == 12.0 and types[0].unum_far_length == 12.0


@pytest.mark.parametrize("change", [
    dict(player_speed_max_delta_min=-2.0, player_speed_max_delta_max=-2.0),  # speed -0.95
    dict(stamina_inc_max_delta_factor=-1000.0),  # stamina_inc 45 - 50 (first leg)
    dict(player_decay_delta_min=-0.5, player_decay_delta_max=-0.5),  # decay -0.1
    dict(inertia_moment_delta_factor=-100.0),  # inertia 5 - 10
    dict(dash_power_rate_delta_min=-0.01, dash_power_rate_delta_max=-0.01),  # dash rate -0.004
    dict(player_size_delta_factor=-400.0),  # size 0.3 - 0.4
    dict(new_dash_power_rate_delta_min=-0.01, new_dash_power_rate_delta_max=-0.01),  # dash rate -0.004
    dict(new_dash_power_rate_delta_min=0.001, new_dash_power_rate_delta_max=0.001,
         new_stamina_inc_max_delta_factor=-60000.0),  # stamina_inc 45 - 60 (second leg)
    dict(kickable_margin_delta_min=-0.8, kickable_margin_delta_max=-0.8),  # margin -0.1
    dict(kickable_margin_delta_min=-0.05, kickable_margin_delta_max=-0.05, kick_rand_delta_factor=3.0),  # -0.05
    dict(extra_stamina_delta_min=-60.0, extra_stamina_delta_max=-60.0),  # extra -10
    # extra -10 alone (effort_max 1.24, effort_min 0.84, real 100 * 0.004 * 1.24 / 0.5 = 0.992 in range)
    dict(extra_stamina_delta_min=-60.0, extra_stamina_delta_max=-60.0, new_dash_power_rate_delta_min=-0.002,
         new_dash_power_rate_delta_max=-0.002),
    dict(effort_max_delta_factor=-0.1),  # effort_max 1 - 2
    dict(effort_min_delta_factor=-0.05),  # effort_min 0.6 - 1
    dict(new_dash_power_rate_delta_min=0.0008, new_dash_power_rate_delta_max=0.0008),  # real 1.2512 > 1.1
    dict(new_dash_power_rate_delta_min=-0.002, new_dash_power_rate_delta_max=-0.002),  # real 0.736 < 0.75
])
def test_a_type_that_breaks_a_rule_falls_back_to_the_default(change):
    types = generate_player_types(None, PlayerParams(**(FIXED | change)), seed=0)
    assert types[1] == dataclasses.replace(default_player_type(), id=1)
    assert types[3] == dataclasses.replace(default_player_type(), id=3)


def test_zero_inertia_kick_rand_and_extra_stamina_are_allowed():
    # inertia 5 + 0.1 * -50 = 0; kick_rand 0.1 - 0.05 * 2 = 0; extra 50 - 50 = 0 (effort_max 1.2,
    # effort_min 0.8); dash rate 0.006 - 0.0015 = 0.0045, stamina_inc 45 + 9: real 100 * 0.0045 * 1.2 / 0.5 = 1.08
    change = dict(inertia_moment_delta_factor=-50.0, kickable_margin_delta_min=-0.05,
                  kickable_margin_delta_max=-0.05, kick_rand_delta_factor=2.0, extra_stamina_delta_min=-50.0,
                  extra_stamina_delta_max=-50.0, new_dash_power_rate_delta_min=-0.0015,
                  new_dash_power_rate_delta_max=-0.0015)
    t = generate_player_types(None, PlayerParams(**(FIXED | change)), seed=0)[1]
    _check(t, FIXED_TYPE | dict(inertia_moment=0.0, kickable_margin=0.65, kick_rand=0.0, extra_stamina=0.0,
                                effort_max=1.2, effort_min=0.8, dash_power_rate=0.0045, stamina_inc_max=54.0), 1)


def test_drawn_types_keep_the_trade_offs():
    # default player_param: draws for decay, new dash rate, kickable margin, extra stamina, stretch
    types = generate_player_types(seed=3)
    assert len(types) == 18 and [t.id for t in types] == list(range(18))
    for t in types[1:]:
        d = t.player_decay - 0.4
        assert -0.1 <= d <= 0.1 and t.inertia_moment == pytest.approx(5.0 + 25.0 * d)
        d = t.dash_power_rate - 0.006
        assert -0.0012 <= d <= 0.0008 and t.stamina_inc_max == pytest.approx(45.0 - 6000.0 * d)
        d = t.kickable_margin - 0.7
        assert -0.1 <= d <= 0.1 and t.kick_rand == pytest.approx(0.1 + d)
        d = t.extra_stamina - 50.0
        assert 0.0 <= d <= 50.0
        assert t.effort_max == pytest.approx(1.0 - 0.004 * d) and t.effort_min == pytest.approx(0.6 - 0.004 * d)
        assert 1.0 <= t.catchable_area_l_stretch <= 1.3
        assert (t.player_speed_max, t.player_size, t.kick_power_rate, t.foul_detect_probability) == (
            1.05, 0.3, 0.027, 0.5)
        assert 0.75 - 1e-10 < t.real_speed_max() < 1.05 + 1e-10
    # the draws are spread (not all the same value)
    assert len({t.player_decay for t in types[1:]}) == 17


def test_first_drawn_type_by_hand_with_the_same_generator():
    # type 1 from seed 11: uniform draws in the rule's order; a failed real-speed check redraws
    rng = np.random.default_rng(11)
    while True:
        dd, dn, dk, de, st = (rng.uniform(-0.1, 0.1), rng.uniform(-0.0012, 0.0008), rng.uniform(-0.1, 0.1),
                              rng.uniform(0.0, 50.0), rng.uniform(1.0, 1.3))
        real = 100 * (0.006 + dn) * (1.0 - 0.004 * de) / (1.0 - (0.4 + dd))
        if 0.75 - 1e-10 < real < 1.05 + 1e-10:
            break
    t = generate_player_types(seed=11)[1]
    _check(t, dict(player_decay=0.4 + dd, dash_power_rate=0.006 + dn, kickable_margin=0.7 + dk,
                   extra_stamina=50.0 + de, catchable_area_l_stretch=st), 1)


def test_reversed_range_is_drawn_between_its_ends():
    pp = PlayerParams(player_decay_delta_min=0.1, player_decay_delta_max=-0.1)
    for t in generate_player_types(None, pp, seed=2)[1:]:
        assert 0.3 <= t.player_decay <= 0.5


def test_seed_sources():
    a = generate_player_types(seed=5)
    assert a == generate_player_types(seed=5)
    assert a != generate_player_types(seed=6)
    assert generate_player_types(None, PlayerParams(random_seed=5)) == a
    assert generate_player_types(None, {"random_seed": 5}) == a
    assert generate_player_types(seed=np.random.default_rng(5)) == a
    assert generate_player_types() == generate_player_types(seed=0)  # random_seed -1: seed 0
    assert generate_player_types(None, {"player_types": 1}) == [default_player_type()]


def test_player_params_validation_and_mapping():
    with pytest.raises(ValueError, match=r"^PlayerParams\.pt_max must be a finite number, got True$"):
        PlayerParams(pt_max=True)
    with pytest.raises(ValueError, match=r"^PlayerParams\.kick_rand_delta_factor must be a finite number, got nan$"):
        PlayerParams(kick_rand_delta_factor=float("nan"))
    for bad in (0, 1001, 2.5):
        with pytest.raises(ValueError, match=r"^PlayerParams\.player_types must be an integer in 1\.\.1000, got"):
            PlayerParams(player_types=bad)
    assert PlayerParams(player_types=1000).player_types == 1000 and PlayerParams(player_types=1).player_types == 1
    with pytest.raises(ValueError, match=r"^PlayerParams: unknown names \['foo'\]$"):
        PlayerParams.from_mapping({"foo": 1, "pt_max": 2})
    pp = PlayerParams.from_mapping({"pt_max": 2.0, "kick_rand_delta_factor": 2, "player_types": "7"})
    assert type(pp.pt_max) is int and pp.pt_max == 2 and type(pp.kick_rand_delta_factor) is float
    assert pp.player_types == 7
    d = pp.as_dict()
    assert list(d)[:2] == ["allow_mult_default_type", "catchable_area_l_stretch_max"] and d["pt_max"] == 2


def test_player_type_from_mapping():
    t = player_type_from_mapping({"id": "3", "player_decay": "0.45", "kick_rand": 0})
    assert t.id == 3 and type(t.id) is int
    assert t.player_decay == 0.45 and type(t.kick_rand) is float and t.kick_rand == 0.0
    assert t.player_speed_max == 1.05  # from type 0
    assert player_type_from_mapping({"id": 1}, ServerParams(player_decay=0.3)).player_decay == 0.3
    with pytest.raises(ValueError, match=r"^player_type: unknown names \['foo'\]$"):
        player_type_from_mapping({"id": 1, "foo": 2})


@pytest.mark.parametrize("change", [
    dict(kickable_margin_delta_min=-0.7, kickable_margin_delta_max=-0.7, kick_rand_delta_factor=0.0),  # margin 0
    dict(effort_min_delta_factor=-0.03),  # effort_min 0.6 - 20 * 0.03 = 0
    dict(stamina_inc_max_delta_factor=-900.0),  # first-leg stamina_inc 45 - 45 = 0
    dict(dash_power_rate_delta_min=-0.006, dash_power_rate_delta_max=-0.006, player_size_delta_factor=0.0),  # 0
    dict(dash_power_rate_delta_min=0.003, dash_power_rate_delta_max=0.003),  # size 0.3 - 0.3 = 0
    dict(new_stamina_inc_max_delta_factor=45000.0),  # second-leg stamina_inc 45 - 45 = 0
    dict(player_decay_delta_min=-0.4, player_decay_delta_max=-0.4, inertia_moment_delta_factor=0.0,
         new_dash_power_rate_delta_min=0.003, new_dash_power_rate_delta_max=0.003),  # decay 0 (real 0.828)
])
def test_a_zero_where_the_rule_wants_positive_falls_back(change):
    t = generate_player_types(None, PlayerParams(**(FIXED | change)), seed=0)[1]
    assert t == dataclasses.replace(default_player_type(), id=1)


@pytest.mark.parametrize("change, want", [
    (dict(stamina_inc_max_delta_factor=-890.0), {}),  # first-leg stamina_inc 0.5 > 0 (replaced by 51 later)
    (dict(new_stamina_inc_max_delta_factor=44500.0), dict(stamina_inc_max=0.5)),  # 45 - 44.5
    (dict(player_speed_max_delta_min=-0.1, player_speed_max_delta_max=-0.1), dict(player_speed_max=0.95)),
    # real speed 0.92 equal to speed max (1.05 - 0.13): inside by rcssserver's EPS
    (dict(player_speed_max_delta_min=-0.13, player_speed_max_delta_max=-0.13), dict(player_speed_max=0.92)),
])
def test_small_positive_values_are_accepted(change, want):
    t = generate_player_types(None, PlayerParams(**(FIXED | change)), seed=0)[1]
    _check(t, FIXED_TYPE | want, 1)


def test_real_speed_equal_to_player_speed_max_min_is_accepted():
    # player_speed_max_min 0.92 = the fixed type's real speed: inside (min - EPS, max + EPS)
    t = generate_player_types({"player_speed_max_min": 0.92}, PlayerParams(**FIXED), seed=0)[1]
    _check(t, FIXED_TYPE, 1)


def test_fallback_type_is_the_default_of_the_given_server():
    server = {"player_decay": 0.45, "unum_far_length": 12.0}
    change = dict(kickable_margin_delta_min=-0.8, kickable_margin_delta_max=-0.8)
    t = generate_player_types(server, PlayerParams(**(FIXED | change)), seed=0)[2]
    assert t == dataclasses.replace(default_player_type(server), id=2)
    assert t.player_decay == 0.45 and t.unum_far_length == 12.0


@pytest.mark.parametrize("ranges", [
    dict(player_speed_max_delta_min=-1.2, player_speed_max_delta_max=0.3),  # speed_max <= 0 or below real
    dict(player_decay_delta_min=-0.5, player_decay_delta_max=0.1),  # decay <= 0, inertia < 0
    dict(dash_power_rate_delta_min=-0.008, dash_power_rate_delta_max=0.002),  # first-leg dash rate <= 0
    dict(new_dash_power_rate_delta_min=-0.007, new_dash_power_rate_delta_max=0.0008),  # dash rate <= 0, slow
    dict(kickable_margin_delta_min=-0.9, kickable_margin_delta_max=0.1),  # margin <= 0, kick_rand < 0
    dict(extra_stamina_delta_min=-70.0, extra_stamina_delta_max=10.0),  # extra stamina 50 + d < 0
])
def test_a_failed_draw_is_redrawn_not_given_up(ranges):
    # ranges straddling a rule's edge: some trials fail, and the rule redraws the type until one
    # passes (1000 trials), so every type is a drawn one (stretch drawn from (1.0, 1.3], never the
    # default's exact 1.0) and keeps the rules
    pp = PlayerParams(catchable_area_l_stretch_min=1.0, catchable_area_l_stretch_max=1.3, **ranges)
    for t in generate_player_types(None, pp, seed=4)[1:]:
        assert t.catchable_area_l_stretch != 1.0
        assert t.player_speed_max > 0 and t.player_decay > 0 and t.inertia_moment >= 0
        assert t.dash_power_rate > 0 and t.kickable_margin > 0 and t.kick_rand >= 0 and t.extra_stamina >= 0
        assert 0.75 - 1e-10 < t.real_speed_max() < t.player_speed_max + 1e-10


def test_non_degenerate_speed_dash_and_kick_power_ranges_are_drawn():
    pp = PlayerParams(player_speed_max_delta_min=0.0, player_speed_max_delta_max=0.2,
                      stamina_inc_max_delta_factor=-10.0, dash_power_rate_delta_min=-0.001,
                      dash_power_rate_delta_max=0.001, player_size_delta_factor=-100.0,
                      kick_power_rate_delta_min=-0.002, kick_power_rate_delta_max=0.002,
                      foul_detect_probability_delta_factor=50.0)
    types = generate_player_types(None, pp, seed=9)[1:]
    assert len({t.player_speed_max for t in types}) == 17
    assert len({t.player_size for t in types}) == 17
    for t in types:
        assert 1.05 <= t.player_speed_max <= 1.25 and 0.2 <= t.player_size <= 0.4
        assert t.kick_power_rate - 0.027 == pytest.approx((t.foul_detect_probability - 0.5) / 50.0, abs=1e-12)
        assert 0.025 <= t.kick_power_rate <= 0.029
