"""Known answers for ss2d_env/core/sensor.py from SENSOR_NOTES.md sections 2.2-2.6.

Hand values come from the notes' worked examples and from ``ref``: the notes' formulas written
again here in scalar :mod:`math` (glibc), one object at a time, with nothing from the module.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ss2d_env.core import sensor as S
from ss2d_env.core.params import ServerParams
from ss2d_env.core.sensor import (
    ABSENT,
    CLOSE,
    SEEN,
    ObserverArrays,
    SeeRules,
    WorldArrays,
    advance_see_counter,
    half_cone_rad,
    observed_distance,
    omission_probability,
    quantize,
    see_lines,
    see_objects,
    wrap_rad,
)

R2D = 180.0 / math.pi


def wrap(a):
    """rcssserver's normalize_angle (one wrap)."""
    if a < -math.pi:
        a += 2 * math.pi
    if a > math.pi:
        a -= 2 * math.pi
    return a


def qlog(x, q):
    return math.exp(round(math.log(x + 1e-10) / q) * q)


def ref(o, body, neck, half, p, v_obj, v_obs, *, q=0.1, max_len=125.096, vis=3.0, focus=None):
    """The notes' tokens for one object: (kind, D, dir, dist_chg, dir_chg)."""
    dx, dy = p[0] - o[0], p[1] - o[1]
    d = math.sqrt(dx * dx + dy * dy)
    a = wrap(wrap(math.atan2(dy, dx) - body) - neck)
    kind = SEEN if (abs(a) < half and d < max_len) else (CLOSE if d <= vis else ABSENT)
    if focus is None:
        f = d
    else:
        fx, fy = p[0] - focus[0], p[1] - focus[1]
        f = math.sqrt(fx * fx + fy * fy)
    D = round(max(0.0, d - ((f - qlog(f, q)) + (d - qlog(d, q))) / 2) / 0.1) * 0.1
    vx, vy = v_obj[0] - v_obs[0], v_obj[1] - v_obs[1]
    ex, ey = dx / d, dy / d
    r = vx * ex + vy * ey
    w = (vy * ex - vx * ey) / d * R2D
    dist_chg = D * (round(r / d / 0.02) * 0.02)
    dir_chg = 0.0 if w == 0.0 else round(w / 0.1) * 0.1
    return kind, D, round(a * R2D), dist_chg, dir_chg


def observers(pos, body, neck, half, vel=None, focus=None):
    pos = np.atleast_2d(np.asarray(pos, float))
    k = len(pos)
    vel = np.zeros((k, 2)) if vel is None else np.atleast_2d(np.asarray(vel, float))
    body, neck, half = (np.broadcast_to(np.asarray(x, float), (k,)).copy() for x in (body, neck, half))
    return ObserverArrays(np.arange(1, k + 1), pos, vel, body, neck, half, pos if focus is None else
                          np.atleast_2d(np.asarray(focus, float)))


PLAYER = SeeRules(0.1, 125.096, 3.0, (20.0, 40.0))  # changes follow the identity


# ------------------------------------------------------------------ small functions
def test_half_cone_and_conversions():
    assert half_cone_rad(np.array([0, 1, 2])) == pytest.approx(np.radians([30.0, 60.0, 90.0]))
    p = ServerParams(visible_angle=120.0)
    assert half_cone_rad(np.array([0, 1, 2]), p) == pytest.approx(np.radians([40.0, 80.0, 120.0]))
    assert S.deg2rad(180.0) == pytest.approx(math.pi) and S.rad2deg(math.pi) == pytest.approx(180.0)
    assert S.VIEW_CONE_DEG == pytest.approx((60.0, 120.0, 180.0))


def test_see_counter_returns_who_sees():
    c = np.array([0, 1, 2, 0])
    due = advance_see_counter(c, np.array([0, 1, 2, 2]))
    assert due.tolist() == [True, True, True, False] and c.tolist() == [0, 0, 0, 1]


def test_wrap_rad_one_wrap_each_way():
    got = wrap_rad(np.array([3.5, -3.5, math.pi, -math.pi, 1.0, 0.0]))
    want = [3.5 - 2 * math.pi, -3.5 + 2 * math.pi, math.pi, -math.pi, 1.0, 0.0]
    assert got == pytest.approx(want, abs=1e-15)
    assert float(wrap_rad(math.pi)) == math.pi  # pi stays pi (the interval is closed above)


def test_quantize_half_to_even_and_sign_of_zero():
    assert quantize(np.array([0.25, 0.75, 1.25, -0.75]), 0.5).tolist() == [0.0, 1.0, 1.0, -1.0]
    assert math.copysign(1.0, float(quantize(-0.1, 0.5))) == -1.0
    assert float(quantize(0.37, 0.1)) == pytest.approx(0.4)


@pytest.mark.parametrize("q", [0.1, 0.01])
def test_quantized_log_exp_equals_glibc(q):
    xs = [0.3, 1.0, 2.5, 9.95, 18.4192, 49.4, 124.9]
    # exactly on a rounding boundary of the log: the fragile path
    xs += [math.exp((k + 0.5) * q) for k in (3, 17, 23, 40)]
    got = S._quantized_log_exp(np.array(xs), q)
    want = [math.exp(round(math.log(x) / q) * q) for x in xs]
    assert got.tolist() == want
    # beyond the table (absurd distances): the same value, computed directly
    assert float(S._quantized_log_exp(np.array([1e9]), q)[0]) == pytest.approx(
        math.exp(round(math.log(1e9) / q) * q), rel=1e-12)


def test_observed_distance_worked_examples_and_focus():
    assert float(quantize(observed_distance(18.4192, 18.4192, 0.01), 0.1)) == pytest.approx(18.4)
    assert float(quantize(observed_distance(8.7545, 8.7545, 0.1), 0.1)) == pytest.approx(9.0)
    # d = 10, f = 5: qd = e^2.3 = 9.974182, qf = e^1.6 = 4.953032
    got = float(observed_distance(10.0, 5.0, 0.1))
    assert got == pytest.approx(10.0 - ((5.0 - 4.953032) + (10.0 - 9.974182)) / 2, abs=1e-6)
    assert got == pytest.approx(9.963607, abs=1e-6)
    # focus far beyond a near object: negative, clamped to 0
    assert float(observed_distance(0.1, 41.0, 0.1)) == 0.0


def test_omission_probability_values():
    d = np.array([10.0, 20.0, 25.0, 30.0, 40.0, 50.0, np.nan])
    assert omission_probability(d, 20.0, 40.0).tolist() == [0.0, 0.0, 0.25, 0.5, 1.0, 1.0, 0.0]
    # far == too_far (team lengths in v19): a step at far
    assert omission_probability(np.array([10.0, 130.0]), 125.096, 125.096).tolist() == [0.0, 1.0]
    assert omission_probability(np.array([10.0, 1e6]), np.inf, np.inf).tolist() == [0.0, 0.0]


def test_round_sig6():
    x = np.array([123.4567, 0.001234567, 0.0, -98765.43, 1.0])
    assert S._round_sig6(x) == pytest.approx([123.457, 0.00123457, 0.0, -98765.4, 1.0], rel=1e-12, abs=0)


# ------------------------------------------------------------------ see_objects
def _place(o, head, rel_deg, dist):
    g = head + math.radians(rel_deg)
    return (o[0] + dist * math.cos(g), o[1] + dist * math.sin(g))


def test_cone_close_and_absent_by_hand():
    o, body, neck = (1.0, -2.0), math.radians(10.0), math.radians(20.0)
    head = body + neck
    objs = [_place(o, head, 25.0, 10.0),    # in the normal cone
            _place(o, head, 61.0, 10.0),    # outside, far: absent
            _place(o, head, 120.0, 2.5),    # behind, within 3 m: (P)
            (o[0] - 3.0, o[1]),             # exactly 3 m, outside the cone: still (P)
            _place(o, head, -59.0, 30.0),   # in the cone near its edge
            _place(o, head, 170.0, 3.5)]    # behind, beyond 3 m: absent
    s = see_objects(observers(o, body, neck, math.radians(60.0)), WorldArrays(np.array(objs)), PLAYER,
                    np.random.default_rng(0))
    assert s.kind[0].tolist() == [SEEN, ABSENT, CLOSE, CLOSE, SEEN, ABSENT]
    assert s.dir[0, 0] == 25.0 and s.dir[0, 4] == -59.0 and s.dir[0, 2] == 120.0
    assert s.dist[0, 0] == pytest.approx(10.0) and s.dist[0, 2] == pytest.approx(2.5)
    assert np.isnan(s.dist[0, [1, 5]]).all() and np.isnan(s.dir[0, [1, 5]]).all()
    assert not s.ident[0, 2] and not s.chg[0, 2] and np.isnan(s.dist_chg[0, 2])  # close: nothing more


def test_max_length_is_strict():
    o = (0.0, 0.0)
    rules = PLAYER._replace(max_length=20.0)
    s = see_objects(observers(o, 0.0, 0.0, math.radians(30.0)), WorldArrays(np.array([[20.0, 0.0], [19.9, 0.0]])),
                    rules, np.random.default_rng(0))
    assert s.kind[0].tolist() == [ABSENT, SEEN]
    # per-object max lengths
    rules = PLAYER._replace(max_length=np.array([25.0, 19.0]))
    s = see_objects(observers(o, 0.0, 0.0, math.radians(30.0)), WorldArrays(np.array([[20.0, 0.0], [19.9, 0.0]])),
                    rules, np.random.default_rng(0))
    assert s.kind[0].tolist() == [SEEN, ABSENT]


def test_exclude_hides_an_object():
    o = (0.0, 0.0)
    world = WorldArrays(np.array([[5.0, 0.0], [6.0, 0.0]]))
    s = see_objects(observers(o, 0.0, 0.0, 1.0), world, PLAYER, np.random.default_rng(0),
                    exclude=np.array([[True, False]]))
    assert s.kind[0].tolist() == [ABSENT, SEEN] and np.isnan(s.dist[0, 0]) and np.isnan(s.dir[0, 0])


def test_tokens_match_the_notes_formulas_on_many_objects():
    rng = np.random.default_rng(7)
    m = 40
    o, vo = (3.0, -4.0), (0.3, -0.2)
    body, neck = 0.7, -0.4
    pos = np.column_stack([rng.uniform(-50, 50, m), rng.uniform(-34, 34, m)])
    vel = rng.normal(0.0, 0.5, (m, 2))
    half = math.radians(90.0)
    s = see_objects(observers(o, body, neck, half, vel=vo), WorldArrays(pos, vel),
                    PLAYER._replace(ident_far=(1e3, 2e3)), np.random.default_rng(1))
    n_seen = 0
    for j in range(m):
        kind, D, a, dchg, wchg = ref(o, body, neck, half, pos[j], vel[j], vo)
        assert s.kind[0, j] == kind
        if kind == SEEN:
            n_seen += 1
            assert s.dist[0, j] == pytest.approx(D, abs=1e-9) and s.dir[0, j] == a
            assert s.dist_chg[0, j] == pytest.approx(dchg, abs=1e-9)
            assert s.dir_chg[0, j] == pytest.approx(wchg, abs=1e-9)
    assert n_seen >= 10


def test_focus_point_changes_the_distance_as_the_notes_say():
    o, focus = (0.0, 0.0), (10.0, 0.0)
    pos = np.array([[14.0, 3.0], [30.0, -5.0], [6.0, 1.0]])
    s = see_objects(observers(o, 0.0, 0.0, math.radians(60.0), focus=focus), WorldArrays(pos), PLAYER,
                    np.random.default_rng(0))
    changed = 0
    for j in range(3):
        _, D, *_ = ref(o, 0.0, 0.0, 1.0, pos[j], (0, 0), (0, 0), focus=focus)
        _, D0, *_ = ref(o, 0.0, 0.0, 1.0, pos[j], (0, 0), (0, 0))
        assert s.dist[0, j] == pytest.approx(D, abs=1e-9)
        changed += D != D0
    assert changed >= 1  # the focus does change a token here


def test_direction_on_a_rounding_tie_uses_glibc():
    body, neck = 0.3, 0.2
    half = math.radians(60.0)
    pos = np.array([_place((0.0, 0.0), body + neck, rel, 10.0) for rel in (22.5, -37.5, 0.5, 59.9999999999)])
    s = see_objects(observers((0.0, 0.0), body, neck, half), WorldArrays(pos), PLAYER, np.random.default_rng(0))
    for j in range(len(pos)):
        kind, _, a, *_ = ref((0.0, 0.0), body, neck, half, pos[j], (0, 0), (0, 0))
        assert s.kind[0, j] == kind and (kind == ABSENT or s.dir[0, j] == a)


def test_identity_team_and_change_omissions_follow_the_draws():
    o = (0.0, 0.0)
    m = 30
    ang = np.linspace(-1.0, 1.0, m)
    pos = np.column_stack([30.0 * np.cos(ang), 30.0 * np.sin(ang)])  # D = 30.0: p = 0.5 in a 20-40 band
    vel = np.full((m, 2), 0.2)
    obs = observers(o, 0.0, 0.0, math.radians(90.0))
    u = np.random.default_rng(3).random((2, 1, m))
    # changes follow the identity; the team drawn from the second uniform
    rules = SeeRules(0.1, 125.096, 3.0, (20.0, 40.0), team_far=(20.0, 40.0))
    s = see_objects(obs, WorldArrays(pos, vel), rules, np.random.default_rng(3))
    assert (s.dist[0] == 30.0).all()
    team = ~(u[1, 0] < 0.5)
    ident = ~(u[0, 0] < 0.5) & team
    assert s.team[0].tolist() == team.tolist() and s.ident[0].tolist() == ident.tolist()
    assert s.chg[0].tolist() == ident.tolist()
    assert np.isnan(s.dist_chg[0, ~ident]).all() and not np.isnan(s.dist_chg[0, ident]).any()
    assert 0 < ident.sum() < team.sum() < m
    # changes on their own lengths (ball, landmarks); the identity always shown
    rules = SeeRules(0.1, 125.096, 3.0, (np.inf, np.inf), chg_far=(20.0, 40.0))
    s = see_objects(obs, WorldArrays(pos, vel), rules, np.random.default_rng(3))
    assert s.team is None and s.ident[0].all()
    assert s.chg[0].tolist() == (~(u[1, 0] < 0.5)).tolist()
    # a per-object mix: the first half follows the identity
    follows = np.arange(m) < m // 2
    rules = SeeRules(0.1, 125.096, 3.0, (20.0, 40.0), chg_far=(np.inf, np.inf), chg_follows_ident=follows)
    s = see_objects(obs, WorldArrays(pos, vel), rules, np.random.default_rng(3))
    ident = ~(u[0, 0] < 0.5)
    assert s.ident[0].tolist() == ident.tolist()
    assert s.chg[0].tolist() == np.where(follows, ident, True).tolist()


def test_gaussian_see_draws_and_tokens():
    o, vo = (0.0, 0.0), (0.1, 0.0)
    pos = np.array([[10.0, 2.0], [-20.0, 5.0], [40.0, -3.0]])
    vel = np.array([[0.5, 0.1], [0.0, -0.3], [-0.2, 0.2]])
    obs = observers(o, 0.0, 0.0, math.radians(180.0), vel=vo, focus=(5.0, 0.0))
    rules = PLAYER._replace(ident_far=(1e3, 2e3), gaussian=(0.0125, 0.02))
    s = see_objects(obs, WorldArrays(pos, vel), rules, np.random.default_rng(5))
    z = np.random.default_rng(5).standard_normal((1, 3))[0]
    for j in range(3):
        dx, dy = pos[j]
        d = math.sqrt(dx * dx + dy * dy)
        f = math.hypot(dx - 5.0, dy)
        noisy = max(0.0, d + (d * 0.0125 + f * 0.02) * z[j])
        D = float("%.6g" % noisy)
        assert s.dist[0, j] == pytest.approx(D, rel=1e-12)
        r = ((vel[j, 0] - 0.1) * dx + vel[j, 1] * dy) / d
        assert s.dist_chg[0, j] == pytest.approx(round(r * D / d / 0.01) * 0.01, abs=1e-12)
    # a sigma large enough to go below zero is clamped at 0
    rules = PLAYER._replace(ident_far=(1e3, 2e3), gaussian=(50.0, 0.0))
    s = see_objects(observers(o, 0.0, 0.0, math.radians(180.0)), WorldArrays(pos), rules, np.random.default_rng(5))
    neg = z < -0.02
    assert neg.any() and (s.dist[0, neg] == 0.0).all()


def test_landmark_changes_of_a_still_observer_are_plus_zero():
    # landmarks (vel None): v_rel = 0 - v_obs; -v would print "-0"
    s = see_objects(observers((0.0, 0.0), 0.0, 0.0, 1.0), WorldArrays(np.array([[10.0, 0.0]])),
                    SeeRules(0.01, 125.096, 3.0, (np.inf, np.inf), chg_far=(20.0, 40.0)), np.random.default_rng(0))
    assert s.chg[0, 0] and s.dist_chg[0, 0] == 0.0 and math.copysign(1.0, s.dist_chg[0, 0]) == 1.0
    assert s.dir_chg[0, 0] == 0.0
    # a moving observer: the landmark moves the other way
    s = see_objects(observers((0.0, 0.0), 0.0, 0.0, 1.0, vel=(0.0, 0.5)), WorldArrays(np.array([[10.0, 0.0]])),
                    SeeRules(0.01, 125.096, 3.0, (np.inf, np.inf), chg_far=(20.0, 40.0)), np.random.default_rng(0))
    _, D, _, dchg, wchg = ref((0.0, 0.0), 0.0, 0.0, 1.0, (10.0, 0.0), (0.0, 0.0), (0.0, 0.5), q=0.01)
    assert s.dist_chg[0, 0] == pytest.approx(dchg, abs=1e-12) and s.dir_chg[0, 0] == pytest.approx(wchg)
    assert wchg == pytest.approx(-2.9)  # -0.5 / 10 rad = -2.865 deg -> -2.9


def test_dir_chg_exact_zero_and_object_on_the_observer():
    # radial motion only: w is exactly 0, dir_chg is +0
    s = see_objects(observers((0.0, 0.0), 0.0, 0.0, 1.0), WorldArrays(np.array([[10.0, 0.0], [0.0, 0.0]]),
                                                                     np.array([[-0.62, 0.0], [0.3, 0.1]])),
                    PLAYER, np.random.default_rng(0))
    assert s.dir_chg[0, 0] == 0.0 and math.copysign(1.0, s.dir_chg[0, 0]) == 1.0
    assert s.dist_chg[0, 0] == pytest.approx(10.0 * -0.06)  # r/d = -0.062 -> Q(., 0.02) = -0.06
    # on the observer: d = 0, both changes 0
    assert s.kind[0, 1] == SEEN and s.dist[0, 1] == 0.0
    assert s.dist_chg[0, 1] == 0.0 and s.dir_chg[0, 1] == 0.0


def test_body_and_head_dirs_by_hand():
    body, neck = math.radians(106.37), math.radians(90.0)
    o = (11.3777, -19.515)
    pos = np.array([_place(o, body + neck, 48.0, 8.7545), _place(o, body + neck, -10.0, 35.0)])
    ob = np.radians([-155.61, 30.0])
    on = np.radians([-16.7, 0.0])
    rules = PLAYER._replace(ident_far=(20.0, 20.0))  # the second one (D 35) never shows its unum
    s = see_objects(observers(o, body, neck, math.radians(90.0)), WorldArrays(pos, np.zeros((2, 2)), ob, on), rules,
                    np.random.default_rng(0))
    assert s.dist[0, 0] == 9.0 and s.dir[0, 0] == 48.0  # the notes' "(p "TeamA" 3) 9 48 -0 0 8 -9"
    assert s.body_dir[0, 0] == 8.0 and s.head_dir[0, 0] == -9.0
    assert not s.ident[0, 1] and np.isnan(s.body_dir[0, 1]) and np.isnan(s.head_dir[0, 1])
    # no neck given: the head is the body
    s = see_objects(observers(o, body, neck, math.radians(90.0)), WorldArrays(pos, np.zeros((2, 2)), ob), rules,
                    np.random.default_rng(0))
    assert s.head_dir[0, 0] == s.body_dir[0, 0] == 8.0


def test_worked_flag_example():
    body, neck = math.radians(106.37), math.radians(90.0)
    s = see_objects(observers((11.3777, -19.515), body, neck, math.radians(90.0)),
                    WorldArrays(np.array([[0.0, -34.0]])),
                    SeeRules(0.01, 125.096, 3.0, (np.inf, np.inf), chg_far=(20.0, 40.0)), np.random.default_rng(0))
    assert s.dist[0, 0] == pytest.approx(18.4) and s.dir[0, 0] == 35.0


def test_shared_and_per_observer_worlds_agree():
    pos = np.array([[10.0, 2.0], [-5.0, 8.0]])
    obs = observers([(0.0, 0.0), (1.0, 1.0)], [0.0, 2.0], [0.1, -0.1], math.radians(90.0))
    a = see_objects(obs, WorldArrays(pos), PLAYER, np.random.default_rng(0))
    b = see_objects(obs, WorldArrays(np.stack([pos, pos])), PLAYER, np.random.default_rng(0))
    for key in ("kind", "dist", "dir"):
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key))
    for r, (o, bd, nk) in enumerate((((0.0, 0.0), 0.0, 0.1), ((1.0, 1.0), 2.0, -0.1))):
        for j in range(2):
            kind, D, d_, *_ = ref(o, bd, nk, math.radians(90.0), pos[j], (0, 0), (0, 0))
            assert a.kind[r, j] == kind and (kind == ABSENT or (a.dist[r, j] == pytest.approx(D) and a.dir[r, j] == d_))


def test_arrays_fill_missing_fields():
    s = see_objects(observers((0.0, 0.0), 0.0, 0.0, 1.0), WorldArrays(np.array([[5.0, 0.0]])), PLAYER,
                    np.random.default_rng(0))
    a = s.arrays()
    assert a.team.tolist() == [[True]] and np.isnan(a.body_dir).all() and np.isnan(a.head_dir).all()
    assert a.kind is s.kind and a.dist is s.dist
    e = S.SightingArrays.empty((2, 3))
    assert e.kind.shape == (2, 3) and e.kind.dtype == np.int8 and e.ident.dtype == np.bool_


# ------------------------------------------------------------------ lines
def _lines(pos, body, neck=0.0):
    ls = see_lines(np.array([pos]), np.array([body]), np.array([neck]))
    return ls.seen[0].tolist(), ls.dist[0], ls.dir[0]


def test_line_straight_ahead_and_at_an_angle():
    seen, d, a = _lines((0.0, 0.0), 0.0)
    assert seen == [False, True, False, False]
    assert d[1] == pytest.approx(52.5) and a[1] == 90.0  # e^3.96 = 52.457 -> 52.5; alpha 0 -> +90
    seen, d, a = _lines((0.0, 0.0), math.radians(10.0), math.radians(20.0))
    # alpha = -30 deg; ray 52.5 / cos 30 = 60.622 -> ln 4.10466 -> 4.10 -> 60.340 -> 60.3; dir -30 + 90
    assert seen == [False, True, False, False] and d[1] == pytest.approx(60.3) and a[1] == 60.0
    seen, d, a = _lines((0.0, 0.0), math.radians(-30.0))
    assert seen == [False, True, False, False] and a[1] == -60.0  # alpha 30 > 0: 30 - 90


def test_line_hit_beyond_the_segment_is_not_seen():
    # body 80 deg: the right line is met at y = 297 (off the segment); the bottom one at x = 5.995
    seen, d, a = _lines((0.0, 0.0), math.radians(80.0))
    assert seen == [False, False, False, True]
    assert d[3] == pytest.approx(34.5) and a[3] == -80.0  # 34 / cos 10 = 34.525 -> e^3.54 = 34.467
    seen, d, _ = _lines((0.0, 0.0), math.pi)
    assert seen == [True, False, False, False] and d[0] == pytest.approx(52.5)


def test_lines_off_the_pitch_two_at_most_and_flipped_normals():
    seen, d, a = _lines((-56.0, 0.0), 0.0)  # beyond the left line, facing +x
    assert seen == [True, True, False, False]
    assert d[0] == pytest.approx(3.5) and d[1] == pytest.approx(108.9)  # e^1.25 = 3.490; e^4.69 = 108.86
    assert a.tolist()[:2] == [90.0, 90.0] and np.isnan(a[2:]).all() and np.isnan(d[2:]).all()
    seen, d, _ = _lines((56.0, 0.0), math.pi)  # beyond the right line, facing -x
    assert seen == [True, True, False, False] and d[1] == pytest.approx(3.5) and d[0] == pytest.approx(108.9)
    seen, d, a = _lines((0.0, -40.0), math.pi / 2)  # beyond the top line, facing +y
    assert seen == [False, False, True, True]
    assert d[2] == pytest.approx(6.0) and d[3] == pytest.approx(73.7)  # e^1.79 = 5.989; e^4.30 = 73.70
    seen, _, _ = _lines((0.0, -40.0), -math.pi / 2)  # facing away from the pitch: nothing
    assert seen == [False, False, False, False]


def test_line_custom_pitch_size():
    p = ServerParams(pitch_length=100.0)
    ls = see_lines(np.array([[0.0, 0.0]]), np.array([0.0]), np.array([0.0]), p)
    assert ls.seen[0].tolist() == [False, True, False, False]
    assert ls.dist[0, 1] == pytest.approx(49.9)  # e^3.91 = 49.899


try:
    from hypothesis import given, settings
    from hypothesis import strategies as st
except ImportError:  # pragma: no cover - hypothesis is a test dependency
    given = None

if given is not None:
    coord = st.floats(-60.0, 60.0, allow_nan=False)
    ang = st.floats(-math.pi, math.pi, allow_nan=False)

    @settings(max_examples=60, deadline=None)
    @given(ox=coord, oy=coord, px=coord, py=coord, body=ang, neck=st.floats(-math.pi / 2, math.pi / 2),
           width=st.integers(0, 2), vx=st.floats(-2, 2), vy=st.floats(-2, 2))
    def test_property_tokens_equal_the_notes_formulas(ox, oy, px, py, body, neck, width, vx, vy):
        """Any observer, any object: the numpy reference gives the notes' tokens."""
        half = float(half_cone_rad(width))
        if math.hypot(px - ox, py - oy) < 1e-6:
            return
        s = see_objects(observers((ox, oy), body, neck, half), WorldArrays(np.array([[px, py]]),
                                                                          np.array([[vx, vy]])),
                        PLAYER._replace(ident_far=(1e3, 2e3)), np.random.default_rng(0))
        kind, D, a, dchg, wchg = ref((ox, oy), body, neck, half, (px, py), (vx, vy), (0.0, 0.0))
        assert s.kind[0, 0] == kind
        if kind != ABSENT:
            assert s.dist[0, 0] == pytest.approx(D, abs=1e-9) and s.dir[0, 0] == a
        if kind == SEEN:
            assert s.dist_chg[0, 0] == pytest.approx(dchg, abs=1e-9)
            assert s.dir_chg[0, 0] == pytest.approx(wchg, abs=1e-9)


def test_direction_exactly_behind_is_plus_or_minus_180_as_the_server_wraps():
    # atan2(+0, -2) = pi: a stays pi (normalize_angle wraps only a > pi) -> token 180
    s = see_objects(observers((0.0, 0.0), 0.0, 0.0, 1.0), WorldArrays(np.array([[-2.0, 0.0]])), PLAYER,
                    np.random.default_rng(0))
    assert s.kind[0, 0] == CLOSE and s.dir[0, 0] == 180.0
    # object ahead of a body turned by pi: 0 - pi = -pi stays -pi (only a < -pi wraps) -> -180
    s = see_objects(observers((0.0, 0.0), math.pi, 0.0, 1.0), WorldArrays(np.array([[2.0, 0.0]])), PLAYER,
                    np.random.default_rng(0))
    assert s.kind[0, 0] == CLOSE and s.dir[0, 0] == -180.0


def test_arrays_keep_the_fields_that_are_set():
    s = see_objects(observers((0.0, 0.0), 0.0, 0.0, 1.0), WorldArrays(np.array([[5.0, 0.0]]), np.zeros((1, 2)),
                                                                     np.array([0.5]), np.array([0.2])),
                    PLAYER._replace(team_far=(20.0, 40.0)), np.random.default_rng(0))
    a = s.arrays()
    assert a.head_dir is s.head_dir and a.body_dir is s.body_dir and a.team is s.team
    assert a.head_dir[0, 0] == round(math.degrees(0.7)) and a.body_dir[0, 0] == round(math.degrees(0.5))
    s.team = None
    assert s.arrays().team.dtype == np.bool_
