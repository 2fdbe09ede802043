"""The small compiled steps around the big kernels, against the numpy code they replace.

``kernels.tracker_tick`` / ``tracker_set_self`` (``Tracker.tick`` / ``set_self``) and
``decide_kernel.side_frames`` (the side-frame inputs ``Match.step`` builds for the decisions).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import ss2d_env.core.kernels as kernels_module
import ss2d_env.core.match as match_module
from ss2d_env.core.constants import COUNT_MAX
from ss2d_env.core.fastmath import wrap_angle
from ss2d_env.core.match import Match, MatchConfig
from ss2d_env.core.params import ServerParams
from ss2d_env.core.teams.decide_kernel import side_frames
from ss2d_env.core.tracker import Tracker

# The kernels run as plain Python when numba is off (SS2D_KERNELS=numpy, the mutation runs): the
# unit tests compare them with the numpy code either way; the whole-game ones need the compiled speed.
needs_numba = pytest.mark.skipif(not kernels_module.AVAILABLE, reason="whole games need the compiled kernels")


def _random_tracker(rng, observers):
    tr = Tracker(ServerParams(), observers)
    tr.pos[:] = rng.normal(0, 20, tr.pos.shape)
    tr.vel[:] = rng.normal(0, 1, tr.vel.shape)
    tr.body[:] = rng.uniform(-3, 3, tr.body.shape)
    tr.counts[:] = rng.integers(0, COUNT_MAX + 1, tr.counts.shape)
    tr.counts[:, 0, 15:18] = COUNT_MAX  # at the cap: stays there
    tr.seen[:] = rng.random(tr.seen.shape) < 0.5
    tr.ident[:] = rng.random(tr.ident.shape) < 0.5
    return tr


def _numpy_tracker(monkeypatch):
    monkeypatch.setattr(kernels_module, "AVAILABLE", False)


@pytest.mark.parametrize("observers", [np.arange(1, 23), np.array([3, 9, 14]), np.array([22])])
def test_tick_and_set_self_equal_the_numpy_code(observers, monkeypatch):
    rng = np.random.default_rng(len(observers))
    pos, vel, body = rng.normal(0, 30, (23, 2)), rng.normal(0, 1, (23, 2)), rng.uniform(-3, 3, 23)
    a = _random_tracker(np.random.default_rng(5), observers)
    b = _random_tracker(np.random.default_rng(5), observers)
    kernels_module.tracker_tick(a.counts, a.seen, COUNT_MAX)  # the kernels themselves (plain Python without numba)
    kernels_module.tracker_set_self(a.pos, a.vel, a.body, a.counts, a.ident, a.observers, pos, vel, body)
    with monkeypatch.context() as mp:
        _numpy_tracker(mp)
        b.tick()
        b.set_self(pos, vel, body)
    for name in ("pos", "vel", "body", "counts", "seen", "ident"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    rows = np.arange(len(observers))
    assert (a.counts[:, rows, observers] == 0).all() and a.ident[rows, observers].all()
    assert not a.seen.any()


def test_tick_by_hand():
    tr = Tracker(ServerParams(), np.array([1]))
    tr.counts[:] = 5
    tr.counts[0, 0, 7] = COUNT_MAX
    tr.seen[:] = True
    tr.tick()
    assert tr.counts[0, 0, 6] == 6 and tr.counts[3, 0, 22] == 6 and tr.counts[0, 0, 7] == COUNT_MAX
    assert not tr.seen.any()


def _numpy_frames(pos, vel, body):
    sign = match_module._SIDE_SIGN
    mates = pos[1:].reshape(2, 11, 2) * sign
    mates_vel = vel[1:].reshape(2, 11, 2) * sign
    bodies = body[1:].reshape(2, 11).copy()
    bodies[1] = wrap_angle(bodies[1] + np.pi)
    ball = pos[0][None, :] * sign[:, 0]
    ball_vel = vel[0][None, :] * sign[:, 0]
    opp = pos[1:].reshape(2, 11, 2)[::-1] * sign
    return ball, ball_vel, mates, mates_vel, bodies, opp


@pytest.mark.parametrize("seed", range(5))
def test_side_frames_equal_the_numpy_frames(seed):
    rng = np.random.default_rng(seed)
    pos, vel, body = rng.normal(0, 30, (23, 2)), rng.normal(0, 1, (23, 2)), rng.uniform(-np.pi, np.pi, 23)
    body[:3] = [np.pi, -np.pi, 0.0]
    for got, want in zip(side_frames(pos, vel, body), _numpy_frames(pos, vel, body)):
        np.testing.assert_array_equal(got, want)


def test_side_frames_by_hand():
    pos, vel, body = np.zeros((23, 2)), np.zeros((23, 2)), np.zeros(23)
    pos[0], vel[0] = (10.0, -3.0), (1.0, 0.5)
    pos[2], pos[13], body[13] = (-20.0, 5.0), (30.0, 1.0), np.pi / 2  # left_2, right_2
    ball, ball_vel, mates, _, bodies, opp = side_frames(pos, vel, body)
    np.testing.assert_array_equal(ball, [[10.0, -3.0], [-10.0, 3.0]])
    np.testing.assert_array_equal(ball_vel, [[1.0, 0.5], [-1.0, -0.5]])
    np.testing.assert_array_equal(mates[0, 1], [-20.0, 5.0])
    np.testing.assert_array_equal(mates[1, 1], [-30.0, -1.0])
    np.testing.assert_array_equal(opp[0, 1], [30.0, 1.0])
    np.testing.assert_array_equal(opp[1, 1], [20.0, -5.0])
    assert bodies[1, 1] == pytest.approx(-np.pi / 2)


@needs_numba
def test_a_game_with_the_compiled_glue_equals_one_without(monkeypatch):
    def play(compiled):
        monkeypatch.setattr(kernels_module, "AVAILABLE", compiled)  # the tracker's tick and set_self
        monkeypatch.setattr(match_module, "KERNELS", compiled)  # side_frames (and the physics)
        m = Match(MatchConfig(max_cycles=300), seed=3)
        while not m.done:
            m.step()
        return m.field.pos.copy(), m.tracker.pos.copy(), m.tracker.counts.copy()

    a, b = play(True), play(False)
    np.testing.assert_allclose(a[0], b[0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(a[1], b[1], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(a[2], b[2])


def test_count_commands_equals_the_numpy_counting():
    from ss2d_env.core.command_kernels import count_commands

    rng = np.random.default_rng(0)
    n, cols = 23, 8
    counts = rng.integers(0, 50, (n, cols))
    want = counts.copy()
    kind = rng.integers(0, 6, n).astype(np.int8)
    req = rng.integers(-1, 3, n)
    width = rng.integers(0, 3, n)
    neck = np.where(rng.random(n) < 0.5, 0.0, rng.normal(0, 30, n))
    codes = match_module._BODY_CODES
    body_cols = match_module._BODY_COLS
    count_commands(counts, kind, codes, body_cols, req, width, 6, neck, 7)
    want[:, 6] += (req >= 0) & (req != width)
    for code, col in zip(codes, body_cols):
        want[:, col] += kind == code
    want[:, 7] += neck != 0.0
    np.testing.assert_array_equal(counts, want)


def test_count_commands_by_hand():
    from ss2d_env.core.command_kernels import count_commands
    from ss2d_env.core.commands import DASH, KICK

    counts = np.zeros((2, 4), dtype=np.int64)
    count_commands(counts, np.array([DASH, KICK], dtype=np.int8), np.array([DASH, KICK], dtype=np.int8),
                   np.array([0, 1]), np.array([2, 1]), np.array([1, 1]), 2, np.array([0.0, -5.0]), 3)
    np.testing.assert_array_equal(counts, [[1, 0, 1, 0], [0, 1, 0, 1]])  # a width change only where it differs


def test_the_unquantize_table_equals_the_numpy_unquantisation():
    from ss2d_env.core.tracker import unquantize_distance

    table = kernels_module.unquantize_table(0.1)
    assert table.shape == (3, kernels_module.UNQ_TABLE_SIZE)
    np.testing.assert_array_equal(table[0], np.rint(table[0] / 0.1) * 0.1)  # what the sensor prints
    avg, err = unquantize_distance(table[0], 0.1)
    np.testing.assert_allclose(table[1], avg, rtol=1e-14, atol=1e-15)  # numpy exp/log vs libm: ulps
    np.testing.assert_allclose(table[2], err, rtol=1e-14, atol=1e-13)
    # by hand, seen 0.0: lo = 0, hi = exp((rint(log(0.049999) / 0.1) + 0.49999) * 0.1) = exp(-2.950001)
    assert table[1, 0] == pytest.approx(math.exp(-2.950001) / 2.0, rel=1e-12)
    assert table[2, 0] == pytest.approx(math.exp(-2.950001) / 2.0, rel=1e-12)


@needs_numba
def test_a_tracker_update_with_the_table_equals_one_without(monkeypatch):
    """Seen distances off the table (parsed text like 12.3, gaussian noise, > 300 m) go the direct way."""
    from ss2d_env.core import tracker as tracker_module

    m = Match(MatchConfig(max_cycles=60, communication=False), seed=1)
    while not m.done:
        m.step()
    batch = m.last_see
    assert batch is not None
    mv = batch.movables
    vis = mv.kind != 0
    mv.dist[vis] = np.where(np.arange(vis.sum()) % 3 == 0, np.round(mv.dist[vis], 1) + 1e-9, mv.dist[vis])
    obs = batch.observer_index
    f = m.field

    def update(table):
        tr = Tracker(ServerParams(), np.arange(1, 23))
        if table is not None:
            monkeypatch.setattr(tr, "_rules", {a: r[:-1] + (table,) for a, r in tr._rules.items()})
        tr.update(batch, f.pos[obs], f.vel[obs], f.body[obs] + f.neck[obs])
        return tr

    a, b = update(None), update(np.zeros((3, 1)))
    assert tracker_module._unquantize_table(0.1).shape[1] > 1
    np.testing.assert_array_equal(a.pos, b.pos)
    np.testing.assert_array_equal(a.vel, b.vel)
    np.testing.assert_array_equal(a.dist_error, b.dist_error)
    assert (a.counts[0] == 0).sum() > 3 * len(obs)
