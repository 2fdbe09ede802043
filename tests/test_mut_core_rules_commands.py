"""Known-answer tests for core/commands.py and core/fastmath.py (mutation-driven, worked by hand).

Formulas: rcssserver player.cpp as SENSOR_NOTES 2.7 states them (kick noise ``pos_rate`` /
``speed_rate``, turn noise, dash direction rates). Every expected number is computed in the
comments from the formula, never read off the code under test.
"""

from __future__ import annotations

import numpy as np
import pytest

from ss2d_env.core.commands import N_PLAYERS, Commands, catch_reach, dash_accel, kick_accel, kick_power_for, turn_amount
from ss2d_env.core.fastmath import clip, wrap_angle
from ss2d_env.core.params import ServerParams

P = ServerParams()


class _FixedRng:
    """uniform(lo, hi, size) returns ``lo + f * (hi - lo)``: a known draw."""

    def __init__(self, f):
        self.f = f

    def uniform(self, lo=0.0, hi=1.0, size=None):
        v = lo + self.f * (hi - lo)
        return v if size is None else np.full(size, v)


def test_commands_default_arrays_have_one_entry_per_player():
    c = Commands()
    assert N_PLAYERS == 22
    for name in ("kind", "power", "direction", "neck", "view"):
        assert getattr(c, name).shape == (22,)
    assert c.kind.dtype == np.int8 and not c.kind.any()
    assert not c.power.any() and not c.direction.any() and not c.neck.any()
    assert (c.view == -1).all()


def test_catch_reach_is_the_far_corner_of_the_catch_box():
    # catchable_area_l 1.2 m long, 1.0 m wide: corner at (1.2, 0.5) -> 1.3 m (5-12-13 triangle)
    assert catch_reach(P) == pytest.approx(1.3)
    assert catch_reach(ServerParams(catchable_area_l=0.3, catchable_area_w=0.8)) == pytest.approx(0.5)


def test_dash_just_past_the_side_uses_the_back_branch():
    # |dir| = 90.5 (dash_angle_step 0: no rounding): back - (back - side) * (1 - 0.5/90) = 0.4 + 1/600
    a = dash_accel(ServerParams(dash_angle_step=0.0), np.zeros(1), np.array([100.0]), np.array([90.5]))
    mag = 0.6 * (0.4 + 1.0 / 600.0)
    ang = np.deg2rad(90.5)
    np.testing.assert_allclose(a[0], (mag * np.cos(ang), mag * np.sin(ang)), atol=1e-13)


def test_dash_direction_is_rounded_to_the_step_half_to_even():
    # rcssserver leg.cpp: dash_angle_step * rint(dir / step); C rint rounds 90.5 to 90 (half to even)
    a = dash_accel(P, np.zeros(1), np.array([100.0]), np.array([90.5]))
    np.testing.assert_allclose(a[0], (0.0, 0.6 * 0.4), atol=1e-13)
    a = dash_accel(P, np.zeros(1), np.array([100.0]), np.array([91.5]))  # -> 92
    mag = 0.6 * (0.4 + 0.3 * 2.0 / 90.0)
    np.testing.assert_allclose(a[0], (mag * np.cos(np.deg2rad(92.0)), mag * np.sin(np.deg2rad(92.0))), atol=1e-13)


def test_dash_with_a_small_positive_power_goes_forward():
    # power 0.5 forward: 0.5 * 0.006 = 0.003 along the body, never the backward branch
    a = dash_accel(P, np.zeros(1), np.array([0.5]), np.zeros(1))
    np.testing.assert_allclose(a[0], (0.003, 0.0), atol=1e-15)


def test_dash_acceleration_is_capped_at_player_accel_max():
    # 100 * 0.02 = 2.0 > player_accel_max 0.8 -> 0.8
    p = ServerParams(dash_power_rate=0.02, player_accel_max=0.8)
    a = dash_accel(p, np.zeros(1), np.array([100.0]), np.zeros(1))
    np.testing.assert_allclose(a[0], (0.8, 0.0), atol=1e-12)


def test_turn_noise_is_drawn_per_player():
    # two equal moments get two independent (1 + U(-0.1, 0.1)) factors from the generator
    draws = np.random.default_rng(5).uniform(-0.1, 0.1, 2)
    t = turn_amount(P, np.array([30.0, 30.0]), np.zeros(2), np.random.default_rng(5))
    np.testing.assert_allclose(t, np.deg2rad(30.0 * (1.0 + draws)), rtol=1e-12)
    assert t[0] != t[1]


def _kick_case():
    # player at (1, 2) facing +y (body 90 deg); ball 0.735 m away at global 150 deg, i.e. 60 deg
    # left of the body: gap = 0.735 - 0.385 = 0.35 (gap / margin = 0.5), dir_diff = pi/3
    body = np.pi / 2
    ball = (1.0 + 0.735 * np.cos(np.deg2rad(150.0)), 2.0 + 0.735 * np.sin(np.deg2rad(150.0)))
    return (1.0, 2.0), body, ball


def test_kick_noise_radius_from_pos_rate_and_speed_rate():
    player, body, ball = _kick_case()
    # eff = 40 * 0.027 * (1 - 0.25/3 - 0.25 * 0.5) = 40 * 0.027 * 19/24 = 0.855, along the body (+y)
    # pos_rate = 0.5 + 0.25 * (1/3 + 0.5) = 17/24; |v_ball| = 1.41: speed_rate = 0.5 + 0.5 * 1.41/2.82 = 0.75
    # noise radius max = 0.1 * 0.4 * (17/24 + 18/24) = 0.0583333; draw f = 0.75 -> r = 0.04375
    # noise angle = -pi + 0.75 * 2 pi = pi/2 (global +y)
    acc = kick_accel(P, player, body, ball, (0.0, -1.41), 40.0, 0.0, _FixedRng(0.75))
    np.testing.assert_allclose(acc, (0.0, 0.855 + 0.04375), atol=1e-12)


def test_kick_direction_is_relative_to_the_body():
    player, body, ball = _kick_case()
    # same kick toward -90 deg from the body (global 0 deg = +x), no noise (f = 0: radius 0)
    acc = kick_accel(P, player, body, ball, (0.0, 0.0), 40.0, -90.0, _FixedRng(0.0))
    np.testing.assert_allclose(acc, (0.855, 0.0), atol=1e-12)


def test_zero_kick_power_gives_no_acceleration():
    acc = kick_accel(P, (0.0, 0.0), 0.0, (0.5, 0.0), (0.0, 0.0), 0.0, 0.0, _FixedRng(1.0))
    np.testing.assert_allclose(acc, (0.0, 0.0), atol=1e-15)


def test_kick_power_for_an_off_axis_ball_and_a_moving_ball():
    player, body, ball = _kick_case()
    # rate = 0.027 * 19/24 = 0.021375; ball moving (0.2, -0.1), wanted (-0.3, -0.1): need (-0.5, 0)
    # power = 0.5 / 0.021375; need points to global 180 deg = +90 deg from the body (90 deg)
    power, direction = kick_power_for(P, player, body, ball, (0.2, -0.1), (-0.3, -0.1))
    assert power == pytest.approx(0.5 / 0.021375, rel=1e-12)
    assert direction == pytest.approx(90.0, abs=1e-9)
    # and the kick it asks for gives exactly that acceleration (no noise)
    acc = kick_accel(P, player, body, ball, (0.2, -0.1), power, direction, _FixedRng(0.0))
    np.testing.assert_allclose(acc, (-0.5, 0.0), atol=1e-12)


def test_wrap_angle_known_values():
    a = np.array([0.0, np.pi / 2, np.pi, -np.pi, 1.5 * np.pi, -1.5 * np.pi, 7.0, -7.0])
    want = np.array([0.0, np.pi / 2, -np.pi, -np.pi, -np.pi / 2, np.pi / 2, 7.0 - 2 * np.pi, -7.0 + 2 * np.pi])
    np.testing.assert_allclose(wrap_angle(a), want, atol=1e-12)


def test_clip_known_values_and_nan():
    out = clip(np.array([-5.0, 0.5, 5.0, np.nan]), 0.0, 1.0)
    np.testing.assert_array_equal(out[:3], [0.0, 0.5, 1.0])
    assert np.isnan(out[3])
