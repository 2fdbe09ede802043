"""The cyrus2024 set estimator: known answers by hand, the set always holds the truth, the plug-in contract.

Sectors by hand: an object seen at distance ``s`` straight along the observer's face lies in
``lo <= rho <= hi`` (librcsc's rows: 10.0 -> 9.9867 +- 0.4989 m, 20.1 -> 20.1106 +- 1.0047 m) and
within +-0.5 deg; the estimator's convex superset is the trapezoid ``lo cos(a) <= x <= hi``,
``|y| <= x tan(a)`` (a = 0.5 deg) in the ray's frame, whose centroid is
``x_c = 2/3 (x1^3 - x0^3) / (x1^2 - x0^2)`` (a triangle-fan integral: the width grows as x).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from estimators.base import Estimator, Observation, check_online_estimator, make_estimator, online_estimators
from estimators.cyrus2024 import Cyrus2024, distance_bounds, sector_halfplanes
from ss2d_env.core.constants import COUNT_MAX
from ss2d_env.core.match import sense_and_track
from ss2d_env.core.params import ServerParams
from ss2d_env.core.sensor import observed_distance, quantize
from ss2d_env.core.tracker import Tracker, unquantize_distance

ME, TARGET = 9, 3
A = math.radians(0.5)
REACH = 1.05 * 1.1  # player_speed_max * (1 + player_rand), v19 defaults


def _seen_distance(d: float) -> float:
    """What the sensor prints for an object ``d`` m away (default focus)."""
    return float(quantize(observed_distance(d, d, 0.1), 0.1))


def _obs(cycle, me_pos=(0.0, 0.0), face=0.0, seen=None, counts=None, heard=None, vel=None):
    """Observer left_9 at ``me_pos`` facing ``face`` [rad]; ``seen`` {object: (printed dist, dir [deg])}.

    Positions are globalised as the tracker does (interval midpoint along the seen direction,
    half-width as ``dist_error``); ``counts`` {object: pos_count} for objects not seen now;
    ``heard`` {object: (x, y)}; ``vel`` {object: (vx, vy)} seen this cycle (vel_count 0).
    """
    pos, v = np.zeros((23, 2)), np.zeros((23, 2))
    c = np.full((4, 23), COUNT_MAX)
    de = np.zeros(23)
    sn = np.zeros(23, bool)
    pos[ME] = me_pos
    c[:, ME] = 0
    for j, n in (counts or {}).items():
        c[0, j] = c[1, j] = n
        pos[j] = (1.0, 1.0)  # the tracker's old value (not used for an already known object)
    for j, (dist, direction) in (seen or {}).items():
        mid, half = unquantize_distance(dist, 0.1)
        g = math.radians(direction) + face
        pos[j] = (me_pos[0] + mid * math.cos(g), me_pos[1] + mid * math.sin(g))
        de[j], c[0, j], c[1, j], sn[j] = half, 0, 0, True
    for j, vv in (vel or {}).items():
        v[j], c[2, j] = vv, 0
    h = None
    if heard:
        hp = np.full((23, 2), np.nan)
        for j, xy in heard.items():
            hp[j] = xy
        h = (hp, np.full((23, 2), np.nan), np.zeros(23, int), np.full(23, -1), False)
    return Observation.from_arrays(cycle, ME, pos, v, np.zeros(23), c, sn, sn, saw=bool(seen), face=face,
                                   dist_error=de, heard=h)


def _trapezoid_centroid(x0: float, x1: float) -> float:
    return 2.0 / 3.0 * (x1 ** 3 - x0 ** 3) / (x1 ** 2 - x0 ** 2)


def _fresh(params=None) -> Cyrus2024:
    e = Cyrus2024()
    e.reset(params=params or ServerParams())
    return e


# ---------------------------------------------------------------- sectors by hand
@pytest.mark.parametrize("seen, mid, half", [(10.0, 9.9867, 0.4989), (20.1, 20.1106, 1.0047)])
def test_distance_bounds_are_librcsc_rows(seen, mid, half):
    lo, hi = distance_bounds(seen)
    assert (lo + hi) / 2 == pytest.approx(mid, abs=1e-4)  # the rows are printed to 4 decimals
    assert (hi - lo) / 2 == pytest.approx(half, abs=1e-4)


def test_sector_corners_and_lines():
    n, c, corners = sector_halfplanes(np.zeros(2), np.array([0.0]), np.array([9.4878]), np.array([10.4856]), A)
    np.testing.assert_allclose(np.hypot(*corners[0].T), [9.4878, 9.4878, 10.4856 / math.cos(A),
                                                         10.4856 / math.cos(A)])
    np.testing.assert_allclose(np.degrees(np.arctan2(corners[0, :, 1], corners[0, :, 0])), [0.5, -0.5, 0.5, -0.5])
    # every corner is on two of the lines and inside the others
    lhs = np.einsum("lk,vk->vl", n[0], corners[0]) - c[0]
    assert (lhs <= 1e-9).all() and ((np.abs(lhs) < 1e-9).sum(axis=1) == 2).all()


def test_one_sighting_centre_is_the_trapezoid_centroid():
    e = _fresh()
    e.update(_obs(0, seen={TARGET: (10.0, 0)}))
    lo, hi = distance_bounds(10.0)
    est = e.predict()
    assert est.pos[TARGET, 0] == pytest.approx(_trapezoid_centroid(lo * math.cos(A), hi), abs=2e-4)
    assert est.pos[TARGET, 1] == pytest.approx(0.0, abs=1e-9)
    # the same sector seen along 90 deg from (5, -3): rotated and moved
    e.update(_obs(1, me_pos=(5.0, -3.0), face=math.pi / 2, seen={TARGET: (10.0, 0)}))
    est = e.predict()
    assert est.pos[TARGET] == pytest.approx((5.0, -3.0 + _trapezoid_centroid(lo * math.cos(A), hi)), abs=2e-4)


def test_stationary_object_seen_twice_shrinks_to_the_intersection():
    """Object at (10, 0), no reach: seen from (0, 0) facing +x, then from (20.5, 0) facing -x."""
    assert _seen_distance(10.0) == pytest.approx(10.0) and _seen_distance(10.5) == pytest.approx(11.0)
    e = _fresh(ServerParams(player_speed_max=1e-9))
    e.update(_obs(0, seen={TARGET: (10.0, 0)}))
    rms_one = e.predict().error[TARGET]
    e.update(_obs(1, me_pos=(20.5, 0.0), face=math.pi, seen={TARGET: (11.0, 0)}))
    lo1, hi1 = distance_bounds(10.0)
    lo2, hi2 = distance_bounds(11.0)
    # by hand: sector 2 spans x in [20.5 - hi2, 20.5 - lo2 cos a] = [8.91, 10.01]: it cuts sector
    # 1's far part off; its wedge (|y| <= (20.5 - x) tan a) is wider than sector 1's there
    x0, x1 = lo1 * math.cos(A), 20.5 - lo2 * math.cos(A)
    assert 20.5 - hi2 < x0 < x1 < hi1
    est = e.predict()
    assert est.pos[TARGET, 0] == pytest.approx(_trapezoid_centroid(x0, x1), abs=2e-4)
    assert est.pos[TARGET, 1] == pytest.approx(0.0, abs=1e-9)
    assert est.error[TARGET] < 0.6 * rms_one
    assert e.contains(np.tile([10.0, 0.0], (23, 1)))[TARGET]
    assert not e.contains(np.tile([10.2, 0.0], (23, 1)))[TARGET]  # inside sector 1, cut off by sector 2


def test_the_set_grows_by_the_reach_per_unseen_cycle():
    e = _fresh()
    e.update(_obs(0, seen={TARGET: (10.0, 0)}))
    lo, hi = distance_bounds(10.0)
    rms = [e.predict().error[TARGET]]
    for k in (1, 2, 3):
        e.update(_obs(k, counts={TARGET: k}))
        far, near = hi + k * REACH, lo * math.cos(A) - k * REACH
        for x, inside in ((far - 1e-3, True), (far + 1e-3, False), (near + 1e-3, True), (near - 1e-3, False)):
            assert e.contains(np.tile([x, 0.0], (23, 1)))[TARGET] == inside, (k, x)
        side = math.tan(A) * hi + k * REACH  # the outer corners move out along y by the reach too
        assert e.contains(np.tile([hi, side - 1e-3], (23, 1)))[TARGET]
        assert not e.contains(np.tile([hi, side + 1e-3], (23, 1)))[TARGET]
        est = e.predict()
        assert est.pos[TARGET, 1] == pytest.approx(0.0, abs=1e-9)
        rms.append(est.error[TARGET])
    assert np.all(np.diff(rms) > 0.5)


def test_an_empty_intersection_restarts_from_the_new_sector():
    e = _fresh()
    e.update(_obs(0, seen={TARGET: (10.0, 0)}))
    e.update(_obs(1, seen={TARGET: (30.0, 0)}))  # 20 m in a cycle: beyond any reach
    alone = _fresh()
    alone.update(_obs(1, seen={TARGET: (30.0, 0)}))
    np.testing.assert_allclose(e.predict().pos[TARGET], alone.predict().pos[TARGET], atol=1e-9)
    lo, hi = distance_bounds(30.0)
    assert e.predict().pos[TARGET, 0] == pytest.approx(_trapezoid_centroid(lo * math.cos(A), hi), abs=5e-4)


def test_never_seen_objects_are_missing_and_reset_clears():
    e = _fresh()
    est = e.predict()
    assert np.isnan(est.pos).all() and np.isinf(est.error).all()
    e.update(_obs(0, seen={TARGET: (10.0, 0)}))
    est = e.predict()
    unknown = np.ones(23, bool)
    unknown[[ME, TARGET]] = False
    assert np.isnan(est.pos[unknown]).all() and np.isinf(est.error[unknown]).all()
    assert np.isfinite(est.pos[[ME, TARGET]]).all() and est.error[ME] == 0.0
    np.testing.assert_allclose(est.pos[ME], (0.0, 0.0))
    e.reset(params=ServerParams())
    est = e.predict()
    assert np.isnan(est.pos).all() and np.isinf(est.error).all()
    # forgotten by the tracker (pos_count back to COUNT_MAX, the kick-off rule): missing again
    e.update(_obs(0, seen={TARGET: (10.0, 0)}))
    e.update(_obs(1))
    assert np.isnan(e.predict().pos[TARGET]).all()


def test_a_heard_position_is_a_disc_intersected_like_a_sighting():
    e = _fresh()
    e.update(_obs(0, heard={TARGET: (10.0, 5.0)}))
    est = e.predict()
    np.testing.assert_allclose(est.pos[TARGET], (10.0, 5.0), atol=1e-9)  # the 16-gon's centre
    assert 1.5 / math.sqrt(2) <= est.error[TARGET] <= 1.5 / math.cos(math.pi / 16) / math.sqrt(2) + 1e-9
    # seen 3 cycles later along +x at 10 m: the sector meets the grown disc, the centre is in both
    e.update(_obs(3, seen={TARGET: (10.0, 0)}))
    inside = e.contains(np.tile(e.predict().pos[TARGET], (23, 1)))
    assert inside[TARGET]


def test_the_ball_moves_with_its_seen_velocity():
    e = _fresh(ServerParams(ball_rand=0.0))
    e.update(_obs(0, seen={0: (10.0, 0)}, vel={0: (0.5, 0.0)}))
    c0 = e.predict().pos[0].copy()
    e.update(_obs(1, counts={0: 1}))
    est = e.predict()
    assert est.pos[0, 0] - c0[0] == pytest.approx(0.5, abs=0.05)
    assert est.pos[0, 1] == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(est.vel[0], (0.5 * 0.94, 0.0))


# ---------------------------------------------------------------- the set always holds the truth
@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1))
def test_the_true_position_always_lies_in_the_set(seed):
    """Player 3 steps at most its reach a cycle; the ball moves as the server moves it (no kick).

    The sightings come from the real sensor and tracker (``sense_and_track``): random faces,
    random missed sees, the observer itself moving. Within 18 m the player's number is always
    shown (no association by the tracker: the set's guarantee assumes the right identity).
    """
    rng = np.random.default_rng(seed)
    p = ServerParams()
    # the other players beyond the sensor's 125 m: no numberless sighting lands in our slots
    pos = np.column_stack([np.full(23, 500.0), np.arange(23.0)])
    me = rng.uniform(-20, 20, 2)
    pos[ME] = me
    pos[TARGET] = me + rng.uniform(-12, 12, 2)
    pos[0] = me + rng.uniform(-10, 10, 2)
    vel = np.zeros((23, 2))
    ang = rng.uniform(-np.pi, np.pi)
    vel[0] = rng.uniform(0.0, 2.5) * np.array([np.cos(ang), np.sin(ang)])
    vel[ME] = rng.uniform(-0.3, 0.3, 2)
    body, neck = np.zeros(23), np.zeros(23)
    view_width = np.ones(23, int)
    tracker = Tracker(p, np.array([ME]))
    sensor_rng = np.random.default_rng(seed + 1)
    est = Cyrus2024()
    est.reset(params=p)
    for t in range(40):
        body[ME] = rng.uniform(-np.pi, np.pi)
        due = np.zeros(23, bool)
        due[ME] = rng.random() < 0.6
        sense_and_track(p, sensor_rng, tracker, due, pos, vel, body, neck, view_width,
                        np.zeros(23), np.zeros(23))
        obs = Observation.from_arrays(t, ME, tracker.pos[0], tracker.vel[0], tracker.body[0], tracker.counts[:, 0],
                                      tracker.seen[0], tracker.ident[0], saw=bool(due[ME]), face=float(body[ME]),
                                      dist_error=tracker.dist_error[0])
        est.update(obs)
        inside = est.contains(pos, tol=1e-6)
        for j in (0, TARGET):
            if est.known[j]:
                assert inside[j], (t, j)
        # move: the player by at most its reach, the ball by the server's rule, the observer by its velocity
        step = rng.uniform(0.0, REACH) * np.array([math.cos(a := rng.uniform(-np.pi, np.pi)), math.sin(a)])
        if np.hypot(*(pos[TARGET] + step - me)) > 18.0:
            step = -step
        pos[TARGET] += step
        speed = np.hypot(*vel[0])
        r, th = rng.uniform(0.0, p.ball_rand * speed), rng.uniform(-np.pi, np.pi)
        v = vel[0] + r * np.array([np.cos(th), np.sin(th)])
        pos[0] += v
        vel[0] = v * p.ball_decay
        pos[ME] += vel[ME]
        me = pos[ME].copy()


# ---------------------------------------------------------------- plug-in contract
def test_registered_online_and_a_protocol_estimator():
    assert "cyrus2024" in online_estimators()
    check_online_estimator("cyrus2024")
    e = make_estimator("cyrus2024")
    assert isinstance(e, Cyrus2024) and isinstance(e, Estimator)
    assert Cyrus2024.needs_checkpoint is False


def test_bad_arguments():
    with pytest.raises(ValueError, match="n_dirs"):
        Cyrus2024(n_dirs=5)
    with pytest.raises(ValueError, match="n_sectors"):
        Cyrus2024(n_sectors=0)
    with pytest.raises(ValueError, match="heard"):
        Cyrus2024(heard_radius=0.0)
