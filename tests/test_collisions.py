"""core/collisions.py and Field.step: rcssserver 19's same-step collisions and movement, answers by hand.

``Stadium::collisions`` makes up to 10 passes; in each, every overlapping pair (centre distance
strictly below the sum of the sizes) is moved apart from its midpoint to ``size_sum / 2 + EPS``
each (``calcCollisionPos``; outside play_on the ball stays and the player goes to ``size_sum +
EPS`` from it, ``calcBallCollisionPos``), and every object goes to the mean of the positions its
collisions gave it. Both ``resolve_python`` and the compiled ``resolve`` are checked.

The limit of 10 passes: a single overlapping pair is always separated (the second pass finds
nothing); three objects in a chain are not (each pass halves the deficit: 0.1 m of overlap leaves
0.1 / 2^10 = 9.8e-5 m, :func:`test_chain_of_three_needs_more_than_ten_passes`), and over random
three-object overlaps the residual measured at most 5.6 % of the initial overlap (20 000 draws;
the property below asserts 10 %). ``MPObject::_inc``: the push is clipped to ``accel_max`` before
it is added and the speed is clipped only when the object was pushed.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ss2d_env.core import collisions
from ss2d_env.core.collisions import EPS, MAX_PASSES, resolve_python
from ss2d_env.core.field import BALL, N_OBJECTS, Field, goal_post_centres
from ss2d_env.core.params import ServerParams
from ss2d_env.core.player_types import TypeArrays

P = ServerParams()
QUIET = ServerParams(player_rand=0.0, ball_rand=0.0)  # no movement noise: motion by hand
BALL_SIZE, PLAYER = 0.085, 0.3


def _compiled(*args):
    if collisions._resolve_compiled is None:
        pytest.skip("numba not installed: the Python path is the only one")
    return collisions.resolve(*args)


@pytest.fixture(params=["python", "compiled"])
def res(request):
    """A resolver: (pos, size, play_on, catcher) -> (passes, collided, ball_collided, player_collided); pos in place."""
    fn = resolve_python if request.param == "python" else _compiled

    def run(pos, size, play_on=True, catcher=-1):
        n = len(size)
        flags = [np.zeros(n, dtype=bool) for _ in range(3)]
        passes = fn(pos, np.asarray(size, dtype=np.float64), play_on, catcher, *flags)
        return (passes, *flags)

    return run


def _objs(*xy):
    return np.array(xy, dtype=np.float64)


# ---------------------------------------------------------------- resolve: known answers

def test_ball_player_overlap_in_play_on_moves_both_from_the_midpoint(res):
    pos = _objs((0.0, 0.0), (0.3, 0.0))  # 0.3 < 0.085 + 0.3
    passes, col, ball_col, pl_col = res(pos, [BALL_SIZE, PLAYER])
    half = (BALL_SIZE + PLAYER) / 2.0
    np.testing.assert_allclose(pos, [[0.15 - half - EPS, 0.0], [0.15 + half + EPS, 0.0]], atol=1e-13)
    assert passes == 2  # the second pass finds nothing
    assert col.tolist() == [True, True] and ball_col.tolist() == [False, True] and not pl_col.any()


def test_ball_player_overlap_outside_play_on_moves_the_player_only(res):
    pos = _objs((1.0, 2.0), (1.0, 2.2))
    passes, col, ball_col, _ = res(pos, [BALL_SIZE, PLAYER], play_on=False)
    np.testing.assert_allclose(pos, [[1.0, 2.0], [1.0, 2.0 + BALL_SIZE + PLAYER + EPS]], atol=1e-13)
    assert col.tolist() == [True, True] and ball_col[1]
    pos = _objs((1.0, 2.0), (1.0, 2.0))  # on the ball: along +x (the server draws an angle)
    res(pos, [BALL_SIZE, PLAYER], play_on=False)
    np.testing.assert_allclose(pos[1], (1.0 + BALL_SIZE + PLAYER + EPS, 2.0), atol=1e-13)


def test_goalie_holding_the_ball_does_not_collide_with_it(res):
    pos = _objs((0.0, 0.0), (0.2, 0.0))
    passes, col, ball_col, _ = res(pos, [BALL_SIZE, PLAYER], catcher=1)
    assert passes == 1 and not col.any() and not ball_col.any()
    np.testing.assert_array_equal(pos, [[0.0, 0.0], [0.2, 0.0]])
    passes, col, ball_col, _ = res(pos, [BALL_SIZE, PLAYER], catcher=-1)  # nobody holds it: they collide
    assert ball_col[1] and col.all()


def test_player_player_overlap(res):
    pos = _objs((50.0, 30.0), (0.0, 0.0), (0.4, 0.0))
    passes, col, ball_col, pl_col = res(pos, [BALL_SIZE, PLAYER, PLAYER])
    np.testing.assert_allclose(pos[1:], [[0.2 - 0.3 - EPS, 0.0], [0.2 + 0.3 + EPS, 0.0]], atol=1e-13)
    assert pl_col.tolist() == [False, True, True] and not ball_col.any()
    assert col.tolist() == [False, True, True] and passes == 2


def test_chain_of_three_needs_more_than_ten_passes(res):
    # l1 - l2 - l3 on a line, 0.5 m apart: l2 stays at 0.5 (the mean of its two collisions) and
    # each pass sets gap' = gap / 2 + 0.3 + EPS, so gap_k = 0.6 + 2 EPS - (0.1 + 2 EPS) / 2^k
    pos = _objs((50.0, 30.0), (0.0, 0.0), (0.5, 0.0), (1.0, 0.0))
    passes, col, _, pl_col = res(pos, [BALL_SIZE, PLAYER, PLAYER, PLAYER])
    assert passes == MAX_PASSES
    gap = 0.6 + 2 * EPS - (0.1 + 2 * EPS) / 2.0**MAX_PASSES
    np.testing.assert_allclose(pos[1:, 0], [0.5 - gap, 0.5, 0.5 + gap], atol=1e-12)
    assert 0.6 - gap == pytest.approx(9.77e-5, rel=1e-3)  # the overlap the server's 10 passes leave
    assert pl_col[1:].all()


def test_chain_where_the_second_pass_moves_a_bystander(res):
    # pass 1: only l1-l2 overlap, l2 goes to 0.55 + EPS; pass 2: l2 now overlaps l3 (0.55 apart)
    pos = _objs((50.0, 30.0), (0.0, 0.0), (0.5, 0.0), (1.1, 0.0))
    once = pos.copy()
    collisions_before = np.hypot(*(once[3] - once[2]))
    assert collisions_before >= 0.6  # l3 untouched before the first pass
    passes, col, _, pl_col = res(pos, [BALL_SIZE, PLAYER, PLAYER, PLAYER])
    assert passes >= 3 and pl_col[3] and col[3]
    assert pos[3, 0] > 1.1  # pushed by the second pass


def test_coincident_centres_separated_along_x(res):
    pos = _objs((50.0, 30.0), (1.0, 1.0), (1.0, 1.0))
    res(pos, [BALL_SIZE, PLAYER, PLAYER])
    np.testing.assert_allclose(pos[1:], [[1.3 + EPS, 1.0], [0.7 - EPS, 1.0]], atol=1e-13)
    pos = _objs((2.0, 0.0), (2.0, 0.0))  # ball and player in play_on: the ball to +x
    res(pos, [BALL_SIZE, PLAYER])
    half = (BALL_SIZE + PLAYER) / 2.0
    np.testing.assert_allclose(pos, [[2.0 + half + EPS, 0.0], [2.0 - half - EPS, 0.0]], atol=1e-13)


def test_exactly_touching_is_no_collision(res):
    pos = _objs((50.0, 30.0), (0.0, 0.0), (0.6, 0.0), (0.0, 0.6))  # 0.3 + 0.3 = 0.6 exactly: not <
    passes, col, _, _ = res(pos, [BALL_SIZE, PLAYER, PLAYER, PLAYER])
    assert passes == 1 and not col.any()
    pos = _objs((0.0, 0.0), (0.385, 0.0))
    passes, col, _, _ = res(pos, [BALL_SIZE, PLAYER])
    assert passes == 1 and not col.any()


def test_flags_name_who_touched_what(res):
    # the ball touches l1, l1 touches l2, l3 apart
    pos = _objs((0.0, 0.0), (0.3, 0.0), (0.8, 0.0), (5.0, 5.0))
    _, col, ball_col, pl_col = res(pos, [BALL_SIZE, PLAYER, PLAYER, PLAYER])
    assert col.tolist() == [True, True, True, False]
    assert ball_col.tolist() == [False, True, False, False]
    assert pl_col.tolist() == [False, True, True, False]


# ---------------------------------------------------------------- resolve: properties

def _overlap(pos, size, catcher: int = -1) -> float:
    """The largest overlap [m] of any pair (the ball and the goalie holding it excepted)."""
    n, worst = len(size), 0.0
    for i in range(n):
        for j in range(i + 1, n):
            if i == 0 and j == catcher:
                continue
            worst = max(worst, size[i] + size[j] - float(np.hypot(*(pos[i] - pos[j]))))
    return worst


@settings(max_examples=150, deadline=None)
@given(st.integers(2, N_OBJECTS), st.integers(0, 2**32 - 1), st.booleans(), st.floats(0.3, 3.0))
def test_property_compiled_equals_python_bit_for_bit(n, seed, play_on, spread):
    if collisions._resolve_compiled is None:
        pytest.skip("numba not installed")
    rng = np.random.default_rng(seed)
    pos = rng.uniform(-spread, spread, (n, 2))
    if n > 3:
        pos[2] = pos[3]  # coincident centres too
    size = np.r_[BALL_SIZE, rng.uniform(0.2, 0.4, n - 1)]
    catcher = int(rng.integers(-1, n))
    a, b = pos.copy(), pos.copy()
    fa = [np.zeros(n, dtype=bool) for _ in range(3)]
    fb = [np.zeros(n, dtype=bool) for _ in range(3)]
    pa = resolve_python(a, size, play_on, catcher, *fa)
    pb = collisions.resolve(b, size, play_on, catcher, *fb)
    assert pa == pb
    np.testing.assert_array_equal(a, b)
    for x, y in zip(fa, fb):
        np.testing.assert_array_equal(x, y)
    if pa < MAX_PASSES:  # the loop stopped on a pass with no overlap: none is left
        assert _overlap(a, size, catcher) <= 0.0


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-0.4, 0.4), min_size=6, max_size=6), st.lists(st.floats(0.05, 0.4), min_size=3,
       max_size=3), st.booleans())
def test_property_two_objects_separated_three_nearly(xy, sizes, play_on):
    pos, size = np.array(xy).reshape(3, 2), np.array(sizes)
    two = pos[:2].copy()
    flags = [np.zeros(2, dtype=bool) for _ in range(3)]
    resolve_python(two, size[:2], play_on, -1, *flags)
    assert _overlap(two, size[:2]) <= 0.0  # a single pair: always separated
    before = _overlap(pos, size)
    flags = [np.zeros(3, dtype=bool) for _ in range(3)]
    resolve_python(pos, size, play_on, -1, *flags)
    assert _overlap(pos, size) <= 0.1 * max(before, 0.0) + 1e-9  # the 10-pass limit (module doc)


# ---------------------------------------------------------------- Field.step

def _field(params=QUIET, types=None) -> Field:
    f = Field(params, types)
    for i in range(N_OBJECTS):
        f.place(i, -40.0 + 3.0 * i, 20.0)  # everyone 3 m apart, at rest
    return f


def _step(f: Field, accel=None, **kw):
    a = np.zeros((N_OBJECTS, 2)) if accel is None else accel
    f.step(a, np.random.default_rng(0), **kw)


def test_accel_clipped_before_it_is_added():
    f = _field()
    f.place(1, 0.0, 0.0, vel=(-0.5, 0.0))
    f.place(BALL, 10.0, 0.0)
    a = np.zeros((N_OBJECTS, 2))
    a[1] = (2.0, 0.0)  # clipped to player_accel_max 1.0: -0.5 + 1.0 = 0.5 (not 1.5 -> 1.05)
    a[BALL] = (3.0, 4.0)  # 5 clipped to ball_accel_max 2.7
    _step(f, a)
    np.testing.assert_allclose(f.pos[1], (0.5, 0.0), atol=1e-12)
    np.testing.assert_allclose(f.vel[1], (0.2, 0.0), atol=1e-12)
    np.testing.assert_allclose(f.pos[BALL], (10.0 + 1.62, 2.16), atol=1e-12)
    np.testing.assert_allclose(f.vel[BALL], (1.62 * 0.94, 2.16 * 0.94), atol=1e-12)


def test_speed_clipped_only_when_pushed():
    f = _field()
    f.place(1, 0.0, 0.0, vel=(2.0, 0.0))  # no push: the server does not clip
    f.place(2, 0.0, 5.0, vel=(1.0, 0.0))  # pushed: 1.5 -> player_speed_max 1.05
    a = np.zeros((N_OBJECTS, 2))
    a[2] = (0.5, 0.0)
    _step(f, a)
    np.testing.assert_allclose(f.pos[1], (2.0, 0.0))
    np.testing.assert_allclose(f.vel[1], (0.8, 0.0))
    np.testing.assert_allclose(f.pos[2], (1.05, 5.0), atol=1e-12)


def test_goal_post_centres():
    np.testing.assert_allclose(goal_post_centres(P), [[-52.44, -7.07], [-52.44, 7.07], [52.44, -7.07],
                                                      [52.44, 7.07]], atol=1e-12)


def test_a_move_into_a_goal_post_bounces():
    f = _field()
    f.place(BALL, 51.0, 7.07, vel=(2.0, 0.0))  # straight at the post (52.44, 7.07)
    _step(f)
    # first contact at 52.44 - (0.06 + 0.085) = 52.295; the remaining 0.705 m mirrored back
    np.testing.assert_allclose(f.pos[BALL], (52.295 - 0.705, 7.07), atol=1e-9)
    np.testing.assert_allclose(f.vel[BALL], (-2.0 * 0.94, 0.0), atol=1e-9)
    assert f.post_collided[BALL] and not f.post_collided[1:].any()
    f.place(BALL, 51.0, 7.07 + 0.2, vel=(2.0, 0.0))  # 0.2 m off the centre line: 0.145 m reach, no contact
    _step(f)
    np.testing.assert_allclose(f.pos[BALL], (53.0, 7.27), atol=1e-12)
    assert not f.post_collided[BALL]


def test_per_type_decay_speed_max_and_size():
    t = TypeArrays.default(P)
    decay, smax, size = t.player_decay.copy(), t.player_speed_max.copy(), t.player_size.copy()
    decay[1], smax[2], size[3] = 0.5, 0.8, 0.2
    f = _field(types=dataclasses.replace(t, player_decay=decay, player_speed_max=smax, player_size=size))
    f.place(1, 0.0, 0.0, vel=(0.4, 0.0))
    f.place(2, 0.0, 5.0, vel=(0.7, 0.0))
    f.place(3, 0.0, 10.0)
    f.place(4, 0.55, 10.0)  # 0.55 > 0.2 + 0.3: no contact (type 0 sizes would overlap)
    a = np.zeros((N_OBJECTS, 2))
    a[2] = (0.5, 0.0)  # 1.2 -> the type's 0.8
    _step(f, a)
    np.testing.assert_allclose(f.vel[1], (0.2, 0.0), atol=1e-12)  # decay 0.5
    np.testing.assert_allclose(f.pos[2], (0.8, 5.0), atol=1e-12)
    assert not f.collided[3] and not f.collided[4]
    f.place(4, 0.45, 10.0)  # 0.45 < 0.5: moved from the midpoint to 0.25 + EPS each
    _step(f)
    np.testing.assert_allclose(f.pos[3], (0.225 - 0.25 - EPS, 10.0), atol=1e-12)
    np.testing.assert_allclose(f.pos[4], (0.225 + 0.25 + EPS, 10.0), atol=1e-12)


def test_same_step_collision_velocity_after_decay():
    f = _field()
    f.place(1, 0.0, 0.0, vel=(0.5, 0.0))
    f.place(2, 1.0, 0.0)
    _step(f)
    np.testing.assert_allclose(f.pos[1], (0.45 - EPS, 0.0), atol=1e-12)
    np.testing.assert_allclose(f.vel[1], (-0.1 * 0.4 * 0.5, 0.0), atol=1e-15)
    assert f.player_collided[1] and f.player_collided[2] and not f.ball_collided.any()


# ---------------------------------------------------------------- survivors of the mutation run

def test_a_player_between_two_goes_to_the_mean_of_its_two_collision_positions(res):
    # ball far away; players B (0.55) between A (0) and C (1.1): each pair overlaps by 0.05. In every pass
    # B gets two positions, symmetric about 0.55: their mean keeps B at 0.55 exactly; A and C move apart
    # symmetrically (an overwrite instead of a sum, a count of 1 or a product would move B)
    pos = _objs((50.0, 30.0), (0.0, 0.0), (0.55, 0.0), (1.1, 0.0))
    passes, col, _, pl_col = res(pos, [BALL_SIZE, PLAYER, PLAYER, PLAYER])
    assert pos[2, 0] == pytest.approx(0.55, abs=1e-12) and pos[2, 1] == 0.0
    assert pos[1, 0] + pos[3, 0] == pytest.approx(1.1, abs=1e-9)
    assert pos[1, 0] < -0.024 and pos[3, 0] > 1.124  # the first pass alone moves them by 0.025
    assert col.tolist() == [False, True, True, True] and pl_col.tolist() == [False, True, True, True]


def test_the_ball_between_two_players_goes_to_the_mean(res):
    # the ball at 0 between players at -0.35 and +0.35 (each 0.035 too close): symmetric, it stays
    pos = _objs((0.0, 0.0), (-0.35, 0.0), (0.35, 0.0))
    res(pos, [BALL_SIZE, PLAYER, PLAYER])
    assert pos[0, 0] == pytest.approx(0.0, abs=1e-12)
    assert pos[1, 0] < -0.35 and pos[2, 0] > 0.35 and pos[1, 0] == pytest.approx(-pos[2, 0], abs=1e-12)


def test_a_player_on_the_ball_outside_play_on_goes_along_x_by_size_sum_plus_eps(res):
    pos = _objs((3.0, -1.0), (3.0, -1.0))
    res(pos, [BALL_SIZE, PLAYER], play_on=False)
    assert pos[0].tolist() == [3.0, -1.0]
    assert pos[1, 0] == 3.0 + (BALL_SIZE + PLAYER) + EPS and pos[1, 1] == -1.0
