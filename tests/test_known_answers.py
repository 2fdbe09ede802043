"""Known answers worked out by hand: estimators between sightings, the see counter, commands.

Every expected number below comes from the rule (ESTIMATION_NOTES.md, SENSOR_NOTES.md 2.1,
rcssserver's player.cpp) evaluated by hand, never from running the code under test.
Frames: global, metres, metres/cycle, radians. Object 0 = ball, 5 = left_5, 9 = left_9 (observer).
"""

from __future__ import annotations

import numpy as np
import pytest

from estimators.base import COUNT_MAX, Observation
from estimators.helios import Helios
from estimators.kalman import Kalman
from estimators.last_seen import LastSeen
from ss2d_env.core.commands import dash_accel, kick_accel, kickable, turn_amount, turn_neck_to
from ss2d_env.core.params import ServerParams
from ss2d_env.core.sensor import advance_see_counter

ME = 9
P = ServerParams()


def obs(cycle, seen=(), pos=None, vel=None, pos_count=None, vel_count=None, dist_error=None, saw=False):
    """An observation of observer 9 at the origin; ``pos``/``vel``: {object: (x, y)}."""
    p = np.full((23, 2), np.nan)
    v = np.full((23, 2), np.nan)
    p[ME] = v[ME] = 0.0
    for j, xy in (pos or {}).items():
        p[j] = xy
    for j, xy in (vel or {}).items():
        v[j] = xy
    pc = np.full(23, COUNT_MAX)
    vc = np.full(23, COUNT_MAX)
    pc[ME] = vc[ME] = 0
    for j, c in (pos_count or {}).items():
        pc[j] = c
    for j, c in (vel_count or {}).items():
        vc[j] = c
    s = np.zeros(23, bool)
    s[list(seen)] = True
    de = None if dist_error is None else np.array([dist_error.get(j, 0.0) for j in range(23)])
    return Observation(cycle, ME, p, v, np.zeros(23), pc, vc, pc.copy(), s, s.copy(), saw=saw, view_width=1,
                       face=0.0, dist_error=de)


# ---------------------------------------------------------------- last_seen
def test_last_seen_stays_where_last_seen_and_error_grows_by_reach():
    est = LastSeen()
    est.reset(params=P)
    est.update(obs(10, seen=[5], pos={5: (10.0, 5.0)}, vel={5: (0.5, -0.2)}, pos_count={5: 0}, vel_count={5: 0}))
    for k in (1, 2, 3):
        est.update(obs(10 + k, pos={5: (10.0, 5.0)}, vel={5: (0.5, -0.2)}, pos_count={5: k}, vel_count={5: k}))
        w = est.predict()
        assert w.pos[5].tolist() == [10.0, 5.0]  # does not move
        assert w.error[5] == pytest.approx(0.6 * k)
    assert np.isnan(w.pos[7]).all() and w.error[7] == np.inf  # never seen: missing


def test_last_seen_before_any_update_is_all_missing():
    est = LastSeen()
    est.reset(params=P)
    w = est.predict()
    assert np.isnan(w.pos).all() and np.isinf(w.error).all()


# ---------------------------------------------------------------- helios
def _helios_seen_once():
    est = Helios()
    est.reset(params=P)
    # cycle 10: left_5 at (10, 5) with a sent velocity (0.5, -0.2); the ball at (3, 4) moving (1, 0.5)
    est.update(obs(10, seen=[0, 5], pos={0: (3.0, 4.0), 5: (10.0, 5.0)}, vel={0: (1.0, 0.5), 5: (0.5, -0.2)},
                   pos_count={0: 0, 5: 0}, vel_count={0: 0, 5: 0}))
    return est


def _unseen(est, cycle, k, pos=None):
    pos = pos or {0: (3.0, 4.0), 5: (10.0, 5.0)}
    est.update(obs(cycle, pos=pos, pos_count={j: k for j in pos}, vel_count={j: k for j in pos}))


def test_helios_player_dead_reckons_without_decay_for_five_cycles_then_stays():
    est = _helios_seen_once()
    # unseen cycle k (vel_count k-1 < 5 before the cycle's increment): pos = (10, 5) + k * (0.5, -0.2)
    expect = {1: (10.5, 4.8), 2: (11.0, 4.6), 3: (11.5, 4.4), 4: (12.0, 4.2), 5: (12.5, 4.0),
              6: (12.5, 4.0), 7: (12.5, 4.0)}
    for k in range(1, 8):
        _unseen(est, 10 + k, k)
        w = est.predict()
        np.testing.assert_allclose(w.pos[5], expect[k], atol=1e-12, err_msg=f"k={k}")
    np.testing.assert_allclose(w.vel[5], (0.5, -0.2), atol=1e-12)  # velocity kept, never decayed


def test_helios_ball_decays_by_ball_decay_each_unseen_cycle():
    est = _helios_seen_once()
    d = 0.94
    for k, (x, y) in enumerate([(4.0, 4.5), (4.94, 4.97), (4.94 + 0.8836, 4.97 + 0.4418)], start=1):
        _unseen(est, 10 + k, k)
        w = est.predict()
        np.testing.assert_allclose(w.pos[0], (x, y), atol=1e-12, err_msg=f"k={k}")
        np.testing.assert_allclose(w.vel[0], (d ** k, 0.5 * d ** k), atol=1e-12)


def test_helios_error_grows_by_reach_and_is_large_once_forgotten():
    est = _helios_seen_once()
    _unseen(est, 13, 3)
    w = est.predict()
    assert w.error[5] == pytest.approx(3 * 1.05)  # player_speed_max per cycle
    assert w.error[0] == pytest.approx(3 * 3.0 * 0.3)  # ball_speed_max * 0.3 per cycle
    assert w.error[ME] == 0.0
    assert np.isnan(w.pos[7]).all() and w.error[7] == np.inf
    _unseen(est, 40, 30)
    assert est.predict().error[5] == 50.0


def test_helios_velocity_from_displacement_times_player_decay():
    est = Helios()
    est.reset(params=P)
    est.update(obs(10, seen=[5], pos={5: (10.0, 5.0)}, pos_count={5: 0}))  # no velocity sent
    est.update(obs(11, pos={5: (10.0, 5.0)}, pos_count={5: 1}))
    est.update(obs(12, seen=[5], pos={5: (11.0, 4.6)}, pos_count={5: 0}))  # 2 cycles later
    # (1, -0.4) / 2 = (0.5, -0.2) [m/cycle], 0.54 < cap 1.05 * 1.1; times player_decay 0.4
    np.testing.assert_allclose(est.predict().vel[5], (0.2, -0.08), atol=1e-12)
    # vel_count = 2: three more moves (vel_count 2, 3, 4), then it stays
    for k, x in ((1, 11.2), (2, 11.4), (3, 11.6), (4, 11.6)):
        est.update(obs(12 + k, pos={5: (11.0, 4.6)}, pos_count={5: k}))
        assert est.predict().pos[5][0] == pytest.approx(x), k


def test_helios_displacement_velocity_is_capped_at_the_reachable_speed():
    est = Helios()
    est.reset(params=P)
    est.update(obs(10, seen=[5], pos={5: (10.0, 0.0)}, pos_count={5: 0}))
    est.update(obs(11, seen=[5], pos={5: (15.0, 0.0)}, pos_count={5: 0}))
    # 5 m in one cycle -> capped at player_speed_max * (1 + player_rand) = 1.155, times 0.4
    np.testing.assert_allclose(est.predict().vel[5], (1.155 * 0.4, 0.0), atol=1e-12)


def test_helios_no_displacement_velocity_beyond_40_m():
    est = Helios()
    est.reset(params=P)
    est.update(obs(10, seen=[5], pos={5: (45.0, 0.0)}, pos_count={5: 0}))
    est.update(obs(11, seen=[5], pos={5: (45.5, 0.0)}, pos_count={5: 0}))
    est.update(obs(12, pos={5: (45.5, 0.0)}, pos_count={5: 1}))
    assert est.predict().pos[5].tolist() == [45.5, 0.0]  # velocity 0: stays


def test_helios_ball_velocity_from_two_cycle_displacement():
    est = Helios()
    est.reset(params=P)
    est.update(obs(10, seen=[0], pos={0: (3.0, 0.0)}, pos_count={0: 0}))
    est.update(obs(11, pos={0: (3.0, 0.0)}, pos_count={0: 1}))
    est.update(obs(12, seen=[0], pos={0: (4.0, 0.0)}, pos_count={0: 0}))
    # over 2 cycles: displacement * decay^2 / (1 + decay)
    assert est.predict().vel[0][0] == pytest.approx(0.8836 / 1.94)


# ---------------------------------------------------------------- kalman
def test_kalman_ball_prediction_decays_velocity():
    est = Kalman()
    est.reset(params=P)
    est.update(obs(1, seen=[0], pos={0: (5.0, 0.0)}, vel={0: (1.0, 0.0)}, pos_count={0: 0}, vel_count={0: 0}))
    est.update(obs(2, pos={0: (5.0, 0.0)}, pos_count={0: 1}, vel_count={0: 1}))
    w = est.predict()
    np.testing.assert_allclose(w.pos[0], (6.0, 0.0), atol=1e-12)
    np.testing.assert_allclose(w.vel[0], (0.94, 0.0), atol=1e-12)


def test_kalman_unseen_player_run_fades_then_stops():
    est = Kalman()
    est.reset(params=P)
    est.update(obs(1, seen=[5], pos={5: (10.0, 0.0)}, vel={5: (0.5, 0.0)}, pos_count={5: 0}, vel_count={5: 0}))
    # first unseen cycle moves by v, then v * 0.8, 0.64, 0.512, 0.4096, then the velocity is dropped
    steps = [1.0, 0.8, 0.64, 0.512, 0.4096, 0.0, 0.0]
    for k, _ in enumerate(steps, start=1):
        est.update(obs(1 + k, pos={5: (10.0, 0.0)}, pos_count={5: k}, vel_count={5: k}))
        assert est.predict().pos[5][0] == pytest.approx(10.0 + 0.5 * sum(steps[:k]), abs=1e-12), k


def test_kalman_one_predict_and_update_by_hand():
    est = Kalman()
    est.reset(params=P)
    # cycle 1: left_5 seen at (10, 0) from the origin, no velocity, distance half-width 0.3 m
    est.update(obs(1, seen=[5], pos={5: (10.0, 0.0)}, pos_count={5: 0}, dist_error={5: 0.3}))
    # cycle 2: seen at (10.5, 0); the ray is the x axis, so x and y decouple
    est.update(obs(2, seen=[5], pos={5: (10.5, 0.0)}, pos_count={5: 0}, dist_error={5: 0.3}))
    w = est.predict()
    r_along = 0.3 ** 2 / 3  # uniform over +-0.3: variance 0.03
    s_t = lambda d: d * np.pi / 360 / np.sqrt(3) + 0.02  # noqa: E731  (+-0.5 deg across the ray, + 2 cm)
    q = 0.35 ** 2  # player accel sigma^2 at speed 0
    # initial P after the first sighting: diag(0.03, s_t(10)^2, 1, 1); predict with F = [[1, 1], [0, 1]]
    pxx, pxv = r_along + 1.0 + q / 4, 1.0 + q / 2
    sx = pxx + r_along  # innovation variance along x
    pyy = s_t(10.0) ** 2 + 1.0 + q / 4
    sy = pyy + s_t(10.5) ** 2
    assert w.pos[5][0] == pytest.approx(10.0 + pxx / sx * 0.5, rel=1e-12)
    assert w.pos[5][1] == pytest.approx(0.0, abs=1e-12)
    assert w.vel[5][0] == pytest.approx(pxv / sx * 0.5, rel=1e-12)
    post_xx = pxx - pxx ** 2 / sx
    post_yy = pyy - pyy ** 2 / sy
    assert w.error[5] == pytest.approx(np.sqrt(post_xx + post_yy), rel=1e-9)


def test_kalman_far_sighting_reinitialises_the_track():
    est = Kalman()
    est.reset(params=P)
    est.update(obs(1, seen=[5], pos={5: (10.0, 0.0)}, pos_count={5: 0}, dist_error={5: 0.3}))
    est.update(obs(2, seen=[5], pos={5: (20.0, 0.0)}, pos_count={5: 0}, dist_error={5: 0.3}))
    w = est.predict()
    # 10 m off with sigma ~1.06 m is far outside the 4-sigma gate: position = the new sighting
    assert w.pos[5].tolist() == [20.0, 0.0]
    assert w.vel[5].tolist() == [0.0, 0.0]


# ---------------------------------------------------------------- see counter (SENSOR_NOTES 2.1)
def test_see_counter_periods_and_reset_to_zero():
    c = np.array([0, 0, 0])
    w = np.array([0, 1, 2])  # narrow, normal, wide
    due = [advance_see_counter(c, w).tolist() for _ in range(6)]
    assert [d[0] for d in due] == [True] * 6
    assert [d[1] for d in due] == [False, True, False, True, False, True]
    assert [d[2] for d in due] == [False, False, True, False, False, True]


def test_see_counter_width_change_keeps_the_phase():
    # SENSOR_NOTES 2.1: after narrow -> wide the next see comes 3 cycles later; wide -> narrow: next cycle
    c = np.array([0])
    assert advance_see_counter(c, np.array([0])).tolist() == [True]  # narrow: see, counter 0
    wide = np.array([2])
    assert [bool(advance_see_counter(c, wide)[0]) for _ in range(3)] == [False, False, True]
    c = np.array([1])  # wide, one cycle into its period
    assert advance_see_counter(c, np.array([0])).tolist() == [True]
    c = np.array([1])  # normal with counter 1 switched to wide: 2 more cycles, not 3
    assert [bool(advance_see_counter(c, wide)[0]) for _ in range(2)] == [False, True]


# ---------------------------------------------------------------- commands (rcssserver player.cpp)
def test_dash_forward_side_and_back_rates():
    body = np.zeros(4)
    a = dash_accel(P, body, np.full(4, 100.0), np.array([0.0, 90.0, -45.0, 180.0]))
    # forward: 100 * 0.006 = 0.6; side 90 deg: * 0.4; 45 deg: * (0.4 + 0.6 * 0.5) = 0.7; back 180: * 0.7
    np.testing.assert_allclose(a[0], (0.6, 0.0), atol=1e-12)
    np.testing.assert_allclose(a[1], (0.0, 0.24), atol=1e-12)
    np.testing.assert_allclose(a[2], (0.42 * np.cos(np.pi / 4), -0.42 * np.sin(np.pi / 4)), atol=1e-12)
    np.testing.assert_allclose(a[3], (-0.42, 0.0), atol=1e-12)


def test_dash_135_deg_rate_and_effort_and_body_rotation():
    # |dir| = 135: back - (back - side) * (1 - 45/90) = 0.7 - 0.3 * 0.5 = 0.55; effort 0.5; body 90 deg
    a = dash_accel(P, np.array([np.pi / 2]), np.array([100.0]), np.array([135.0]), effort=0.5)
    mag = 100 * 0.006 * 0.5 * 0.55
    ang = np.pi / 2 + np.deg2rad(135.0)
    np.testing.assert_allclose(a[0], (mag * np.cos(ang), mag * np.sin(ang)), atol=1e-12)


def test_dash_power_is_clipped_to_maxpower():
    a = dash_accel(P, np.zeros(1), np.array([250.0]), np.zeros(1))
    np.testing.assert_allclose(a[0], (0.6, 0.0), atol=1e-12)


def test_negative_dash_power_gives_no_acceleration_in_v19():
    a = dash_accel(P, np.zeros(1), np.array([-100.0]), np.zeros(1))
    np.testing.assert_allclose(a[0], (0.0, 0.0), atol=1e-12)


class _FixedRng:
    """uniform(lo, hi, size) returns ``lo + f * (hi - lo)``: a known draw."""

    def __init__(self, f):
        self.f = f

    def uniform(self, lo=0.0, hi=1.0, size=None):
        v = lo + self.f * (hi - lo)
        return v if size is None else np.full(size, v)


def test_turn_moment_inertia_and_noise():
    # turn 60 deg at speed 0.2 with the noise draw at +rand: 60 * 1.1 / (1 + 5 * 0.2) = 33 deg
    t = turn_amount(P, np.array([60.0, 400.0]), np.array([0.2, 0.0]), _FixedRng(1.0))
    assert t[0] == pytest.approx(np.deg2rad(33.0))
    assert t[1] == pytest.approx(np.deg2rad(180.0 * 1.1))  # moment clipped to maxmoment first
    t = turn_amount(P, np.array([-90.0]), np.array([0.0]), _FixedRng(0.5))  # draw 0: no noise
    assert t[0] == pytest.approx(-np.pi / 2)


def test_kick_effective_power_without_noise():
    # ball 0.385 + 0.35 = 0.735 m straight ahead: gap 0.35, dir_diff 0
    # eff = 100 * 0.027 * (1 - 0 - 0.25 * 0.35 / 0.7) = 2.7 * 0.875 = 2.3625 at 90 deg to the body
    acc = kick_accel(P, (0.0, 0.0), 0.0, (0.735, 0.0), (0.0, 0.0), 100.0, 90.0, _FixedRng(0.0))
    # noise draw f = 0: radius 0 (direction -pi irrelevant)
    np.testing.assert_allclose(acc, (0.0, 2.3625), atol=1e-12)


def test_kick_behind_the_body_and_noise_radius():
    # ball directly behind at the player's edge (gap 0): dir_diff = pi -> eff = power * rate * 0.75
    # noise with f = 1: r = kick_rand * 0.5 * (pos_rate 0.75 + speed_rate 0.5) = 0.0625 at angle +pi
    acc = kick_accel(P, (0.0, 0.0), 0.0, (-0.385, 0.0), (0.0, 0.0), 50.0, 0.0, _FixedRng(1.0))
    np.testing.assert_allclose(acc, (50 * 0.027 * 0.75 - 0.0625, 0.0), atol=1e-12)


def test_kick_acceleration_is_capped_at_ball_accel_max():
    # eff 2.7 forward; noise (f = 0.5) radius 0.5 * 0.1 * (0.5 + 0.5 + 0.5 * 3 / 2.82), angle 0 (forward):
    # |accel| = 2.78 > ball_accel_max 2.7 -> scaled back to 2.7
    acc = kick_accel(P, (0.0, 0.0), 0.0, (0.385, 0.0), (3.0, 0.0), 100.0, 0.0, _FixedRng(0.5))
    assert np.hypot(*acc) == pytest.approx(2.7)
    assert acc[1] == pytest.approx(0.0, abs=1e-12)


def test_kickable_edge_and_turn_neck_to():
    edge = 0.3 + 0.085 + 0.7
    assert kickable(P, np.array([edge - 1e-9, edge + 1e-9])).tolist() == [True, False]
    assert turn_neck_to(30.0, np.deg2rad(-60.0)) == pytest.approx(90.0)


def test_kick_power_for_inverts_the_effective_power():
    from ss2d_env.core.commands import kick_power_for

    # ball 0.35 m beyond the edge straight ahead: rate = 0.027 * (1 - 0.25 * 0.35 / 0.7) = 0.023625
    power, direction = kick_power_for(P, (0.0, 0.0), 0.0, (0.735, 0.0), (0.0, 0.0), (1.0, 0.0))
    assert power == pytest.approx(1.0 / 0.023625) and direction == pytest.approx(0.0)
    # body 90 deg, ball moving (0, 0.5) -> wanted (0.5, 0.5): need (0.5, 0), i.e. -90 deg from the body
    power, direction = kick_power_for(P, (0.0, 0.0), np.pi / 2, (0.0, 0.385), (0.0, 0.5), (0.5, 0.5))
    assert power == pytest.approx(0.5 / 0.027) and direction == pytest.approx(-90.0)
    power, _ = kick_power_for(P, (0.0, 0.0), 0.0, (0.385, 0.0), (0.0, 0.0), (10.0, 0.0))
    assert power == 100.0  # capped at maxpower


def test_kick_off_the_origin_with_a_turned_body_and_small_power():
    # player at (10, 5) facing +y, ball 0.735 m ahead of it: gap 0.35, dir_diff 0; power 0.5 (not clipped up)
    acc = kick_accel(P, (10.0, 5.0), np.pi / 2, (10.0, 5.735), (0.0, 0.0), 0.5, 0.0, _FixedRng(0.0))
    np.testing.assert_allclose(acc, (0.0, 0.5 * 0.027 * 0.875), atol=1e-12)
