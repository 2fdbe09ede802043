"""Property tests (hypothesis) for the sensor maths."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ss2d_env.core.params import ServerParams
from ss2d_env.core.see_message import see_full
from ss2d_env.core.sensor import ABSENT, CLOSE, SEEN, half_cone_rad, observed_distance, quantize
from ss2d_env.core.tracker import unquantize_distance

P = ServerParams()


@given(st.floats(0.05, 130.0), st.sampled_from([0.1, 0.01]))
def test_quantisation_error_bounded_by_interval(d, q):
    D = float(quantize(observed_distance(d, d, q), 0.1))
    # log step: |ln qd - ln d| <= q/2, then 0.05 m of output rounding
    assert abs(D - d) <= d * (math.exp(q / 2) - 1) + 0.05 + 1e-9


@given(st.floats(0.2, 120.0))
def test_unquantize_interval_contains_truth(d):
    D = float(quantize(observed_distance(d, d, 0.1), 0.1))
    mid, half = unquantize_distance(D, 0.1)
    assert abs(mid - d) <= half + 1e-6


def test_librcsc_table_rows():
    # rows from ESTIMATION_NOTES.md (librcsc ObjectTable)
    for seen, mid, err in ((10.0, 9.9867, 0.4989), (20.1, 20.1106, 1.0047), (30.0, 30.0016, 1.4988),
                           (49.4, 49.4642, 2.4712)):
        m, e = unquantize_distance(seen, 0.1)
        assert abs(m - mid) < 1e-3 and abs(e - err) < 1e-3


world = st.tuples(
    st.lists(st.tuples(st.floats(-55, 55), st.floats(-37, 37)), min_size=23, max_size=23),
    st.floats(-math.pi, math.pi), st.floats(-math.pi / 2, math.pi / 2), st.integers(0, 2),
    st.integers(0, 2**31),
)


@settings(max_examples=60, deadline=None)
@given(world)
def test_cone_visibility_and_identity_rules(w):
    pts, body, neck, width, seed = w
    pos = np.array(pts, dtype=float)
    bodies = np.zeros(23)
    bodies[1] = body
    necks = np.zeros(23)
    necks[1] = neck
    batch = see_full(P, np.random.default_rng(seed), observer_index=np.array([1]), pos=pos,
                     vel=np.zeros((23, 2)), body=bodies, neck=necks, view_width=np.array([width]),
                     with_landmarks=True)
    half = float(half_cone_rad(width))
    rel = pos - pos[1]
    d = np.hypot(rel[:, 0], rel[:, 1])
    ang = np.angle(np.exp(1j * (np.arctan2(rel[:, 1], rel[:, 0]) - body - neck)))
    kinds = np.concatenate([batch.ball.kind[0], batch.players.kind[0]])
    for j in range(23):
        if j == 1:
            assert kinds[j] == ABSENT
            continue
        inside = abs(ang[j]) < half - 1e-9 and d[j] < 125.096
        outside = abs(ang[j]) > half + 1e-9
        if kinds[j] == SEEN:
            assert not outside
        if kinds[j] == CLOSE:
            assert d[j] <= P.visible_distance + 1e-9 and not inside
        if outside and d[j] > P.visible_distance + 1e-9:
            assert kinds[j] == ABSENT
    s = batch.players
    shown = s.ident[0] & (s.kind[0] == SEEN)
    assert not (shown & (s.dist[0] >= P.unum_too_far_length)).any()
    assert (shown | (s.kind[0] != SEEN) | (s.dist[0] > P.unum_far_length)).all()
    # velocity and body only with the unum
    assert np.isnan(s.dist_chg[0][~shown]).all() and np.isnan(s.body_dir[0][~shown]).all()
