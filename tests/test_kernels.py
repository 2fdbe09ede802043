"""The numba kernels compute exactly what the numpy reference computes."""

from __future__ import annotations

import numpy as np
import pytest

from ss2d_env.core import kernels
from ss2d_env.core.match import Match, MatchConfig
from ss2d_env.core.params import ServerParams
from ss2d_env.core.see_message import see_full

pytestmark = pytest.mark.skipif(not kernels.AVAILABLE, reason="numba kernels not installed")
FIELDS = ("kind", "dist", "dir", "dist_chg", "dir_chg", "ident", "chg", "body_dir", "head_dir")


def _see(monkeypatch, compiled: bool, seed: int, **kw):
    monkeypatch.setattr(kernels, "AVAILABLE", compiled)
    rng = np.random.default_rng(seed)
    k = 9
    pos = rng.uniform([-56, -38], [56, 38], (23, 2))
    pos[5] = pos[3] + rng.uniform(-2, 2, 2)  # close objects, behind the observer too
    vel = rng.uniform(-1, 1, (23, 2))
    body = rng.uniform(-np.pi, np.pi, 23)
    neck = rng.uniform(-np.pi / 2, np.pi / 2, 23)
    obs = rng.choice(np.arange(1, 23), k, replace=False)
    width = rng.integers(0, 3, k)
    return see_full(ServerParams(), np.random.default_rng(seed + 1), observer_index=obs, pos=pos, vel=vel,
                    body=body, neck=neck, view_width=width, with_landmarks=False, **kw).movables


@pytest.mark.parametrize("mode", ["default", "focus", "gaussian"])
@pytest.mark.parametrize("seed", range(25))
def test_see_kernel_equals_numpy(monkeypatch, seed, mode):
    kw = {}
    if mode == "focus":
        kw = {"focus_dist": np.linspace(0, 40, 9), "focus_dir": np.linspace(-0.5, 0.5, 9)}
    if mode == "gaussian":
        kw = {"gaussian": True}
    a = _see(monkeypatch, True, seed, **kw)
    b = _see(monkeypatch, False, seed, **kw)
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


@pytest.mark.parametrize("association", ["sequential", "global"])
def test_tracker_kernel_matches_numpy(monkeypatch, association):
    runs = []
    for compiled in (True, False):
        monkeypatch.setattr(kernels, "AVAILABLE", compiled)
        m = Match(MatchConfig(max_cycles=400), seed=11)
        m.tracker.association = association
        while not m.done:
            m.step()
        runs.append(m)
    a, b = runs
    np.testing.assert_array_equal(a.field.pos, b.field.pos)
    np.testing.assert_array_equal(a.tracker.counts, b.tracker.counts)
    np.testing.assert_array_equal(a.tracker.ident, b.tracker.ident)
    np.testing.assert_allclose(a.tracker.pos, b.tracker.pos, rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.tracker.vel, b.tracker.vel, rtol=0, atol=1e-9)


def test_see_kernel_takes_the_structs_or_plain_tuples():
    """The compiled see accepts the NamedTuple structs themselves and their plain tuples alike."""
    from ss2d_env.core.see_message import _movable_rules
    from ss2d_env.core.sensor import ObserverArrays, SightingArrays, WorldArrays, half_cone_rad

    rng = np.random.default_rng(3)
    pos, vel = rng.uniform([-56, -38], [56, 38], (1, 23, 2)), rng.uniform(-1, 1, (1, 23, 2))
    body, neck = rng.uniform(-np.pi, np.pi, (1, 23)), rng.uniform(-1.5, 1.5, (1, 23))
    idx = np.array([2, 7, 15])
    observers = ObserverArrays(idx, pos[0, idx], vel[0, idx], body[0, idx], neck[0, idx],
                               half_cone_rad(np.array([0, 1, 2])), pos[0, idx])
    world = WorldArrays(pos, vel, body, neck)
    rules = kernels.MovableRules(*_movable_rules(ServerParams())[False])
    draws = kernels.SeeDraws(np.zeros((1, 1)), rng.random((2, 3, 23)))
    a, b = SightingArrays.empty((3, 23)), SightingArrays.empty((3, 23))
    kernels.see_movables(observers, world, rules, draws, a)
    kernels.see_movables(tuple(observers), tuple(world), tuple(rules), tuple(draws), tuple(b))
    assert (a.kind != 0).any()
    for name, x, y in zip(SightingArrays._fields, a, b):
        np.testing.assert_array_equal(x, y, err_msg=name)


def test_tracker_attributes_are_its_state():
    from ss2d_env.core.tracker import COUNT_MAX, Tracker

    t = Tracker(ServerParams(), np.array([1, 5]))
    assert t.pos is t.state.pos and t.counts is t.state.counts and t.ident is t.state.ident
    assert (t.counts == COUNT_MAX).all() and not t.known().any()
    t.pos = np.ones_like(t.pos)  # assigning an attribute replaces that field of the state
    assert t.state.pos is t.pos and (t.state.pos == 1.0).all()
