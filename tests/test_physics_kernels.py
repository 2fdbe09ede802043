"""The compiled field step, body commands and stamina update against their numpy references.

``Field._step_compiled`` vs ``Field._step_numpy``, ``command_kernels.body_commands`` vs
``Match._body_commands_numpy`` and ``stamina._update_compiled`` vs ``update_stamina_numpy``: the
same inputs and random streams give the same results (bit for bit where no cos/sin is involved),
on random states built to reach every branch (pushes over the limits, moves into the posts, the
non-play_on ball rule, a goalie holding the ball, tackle lockouts, stamina thresholds), and a whole
game with the compiled paths equals one with the numpy paths.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest

import ss2d_env.core.field as field_module
import ss2d_env.core.match as match_module
import ss2d_env.core.stamina as stamina_module
from ss2d_env.core import kernels
from ss2d_env.core.commands import CATCH, DASH, KICK, NONE, TACKLE, TURN
from ss2d_env.core.field import BALL, N_OBJECTS, Field, goal_post_centres
from ss2d_env.core.match import Match, MatchConfig
from ss2d_env.core.params import ServerParams
from ss2d_env.core.stamina import StaminaState, update_stamina, update_stamina_numpy

# The kernels run as plain Python when numba is off (SS2D_KERNELS=numpy, the mutation runs): the
# unit tests compare them with the numpy code either way; the whole-game ones need the compiled speed.
needs_numba = pytest.mark.skipif(not kernels.AVAILABLE, reason="whole games need the compiled kernels")

P = ServerParams()


def _random_field(rng: np.random.Generator, near_posts: bool) -> Field:
    f = Field(P)
    f.pos = np.column_stack([rng.uniform(-55, 55, N_OBJECTS), rng.uniform(-36, 36, N_OBJECTS)])
    f.vel = rng.normal(0.0, 0.6, (N_OBJECTS, 2))
    if near_posts:  # half the objects next to a post, moving into it
        posts = goal_post_centres(P)
        k = rng.integers(0, 4, N_OBJECTS // 2)
        f.pos[: N_OBJECTS // 2] = posts[k] + rng.normal(0.0, 0.4, (N_OBJECTS // 2, 2))
        f.vel[: N_OBJECTS // 2] = (posts[k] - f.pos[: N_OBJECTS // 2]) * rng.uniform(0.5, 3.0, (N_OBJECTS // 2, 1))
    else:  # a crowd around the ball: collisions
        f.pos[1:9] = f.pos[BALL] + rng.normal(0.0, 0.5, (8, 2))
    return f


@pytest.mark.parametrize("seed", range(12))
def test_the_compiled_step_equals_the_numpy_step(seed):
    rng = np.random.default_rng(seed)
    f = _random_field(rng, near_posts=seed % 3 == 0)
    accel = rng.normal(0.0, 1.5, (N_OBJECTS, 2))  # many over player_accel_max / ball_accel_max
    accel[rng.random(N_OBJECTS) < 0.3] = 0.0  # unpushed objects: no top-speed clip
    play_on = seed % 2 == 0
    catcher = 1 if seed % 4 == 1 else -1
    g = copy.deepcopy(f)
    g.space = f.space
    r1, r2 = np.random.default_rng(100 + seed), np.random.default_rng(100 + seed)
    f._step_compiled(accel, r1, play_on, catcher)
    g._step_numpy(accel, r2, play_on, catcher)
    assert r1.bit_generator.state == r2.bit_generator.state  # the same draws, in the same order
    np.testing.assert_allclose(f.pos, g.pos, rtol=0, atol=1e-12)
    np.testing.assert_allclose(f.vel, g.vel, rtol=0, atol=1e-12)
    for name in ("collided", "ball_collided", "player_collided", "post_collided"):
        np.testing.assert_array_equal(getattr(f, name), getattr(g, name), err_msg=name)


def test_the_random_states_reach_the_branches():
    """The states above do hit posts, collide and clip (else the equality test proves little)."""
    hits = {"post": 0, "collided": 0}
    for seed in range(12):
        rng = np.random.default_rng(seed)
        f = _random_field(rng, near_posts=seed % 3 == 0)
        f._step_compiled(rng.normal(0.0, 1.5, (N_OBJECTS, 2)), np.random.default_rng(seed), seed % 2 == 0, -1)
        hits["post"] += int(f.post_collided.sum())
        hits["collided"] += int(f.collided.sum())
    assert hits["post"] >= 5 and hits["collided"] >= 20, hits


def test_a_known_move_by_hand():
    """One object, no noise (rand 0): push 2.0 clipped to accel_max 1.0, top speed 1.05, decay 0.4."""
    f = Field(P)
    f.pos[:] = np.arange(N_OBJECTS)[:, None] * np.array([3.0, 0.0]) - np.array([33.0, 20.0])  # far apart
    f.vel[:] = 0.0
    f.rand[:] = 0.0
    accel = np.zeros((N_OBJECTS, 2))
    accel[5] = (0.0, 2.0)  # clipped to player_accel_max 1.0
    f.vel[5] = (0.3, 0.0)
    start = f.pos[5].copy()
    f._step_compiled(accel, np.random.default_rng(0), True, -1)
    v = np.array([0.3, 1.0])
    v = v * f.speed_max[5] / np.hypot(*v) if np.hypot(*v) > f.speed_max[5] else v
    np.testing.assert_allclose(f.pos[5], start + v, atol=1e-15)
    np.testing.assert_allclose(f.vel[5], v * f.decay[5], atol=1e-15)


def _match_at(seed: int, cycles: int) -> Match:
    m = Match(MatchConfig(max_cycles=cycles + 10, communication=False), seed=seed)
    for _ in range(cycles):
        m.step()
    return m


@pytest.mark.parametrize("seed", range(6))
def test_the_compiled_body_commands_equal_the_numpy_ones(seed, monkeypatch):
    m = _match_at(seed % 2, 40)
    rng = np.random.default_rng(seed)
    kind = rng.choice([NONE, DASH, TURN, KICK, CATCH, TACKLE], N_OBJECTS).astype(np.int8)
    kind[BALL] = NONE
    power = rng.uniform(-200.0, 200.0, N_OBJECTS)
    direction = rng.uniform(-200.0, 200.0, N_OBJECTS)
    neck = rng.uniform(-250.0, 250.0, N_OBJECTS)
    m.tackle_left = rng.integers(0, 3, N_OBJECTS) * (rng.random(N_OBJECTS) < 0.3)
    m.energy.stamina = rng.uniform(0.0, 8000.0, N_OBJECTS)
    m.energy.stamina[:4] = rng.uniform(0.0, 20.0, 4)  # the consumption capped by stamina + extra
    m.field.pos[BALL] = rng.uniform(-30.0, 30.0, 2)  # off the centre spot: the distances to it
    m.field.pos[1:] = rng.uniform(-50.0, 50.0, (22, 2))
    if seed % 2:  # both halves of the field, different slowness on top per side
        m._dash_rules = m._dash_rules[:7] + (1.25, 0.8) + m._dash_rules[9:]
        monkeypatch.setattr(m, "params", ServerParams(slowness_on_top_for_left_team=1.25,
                                                      slowness_on_top_for_right_team=0.8))
    other = copy.deepcopy(m)
    m.rng = np.random.default_rng(7)
    other.rng = np.random.default_rng(7)
    k1, a1, neck1, st1, d1, act1 = m._body_commands_compiled(kind, power, direction, neck)
    k2, a2, d2, act2 = other._body_commands_numpy(kind, power, direction, neck)
    assert m.rng.bit_generator.state == other.rng.bit_generator.state
    np.testing.assert_array_equal(k1, k2)
    np.testing.assert_array_equal(act1, act2)
    np.testing.assert_array_equal(m.field.body, other.field.body)
    np.testing.assert_array_equal(neck1, other.field.neck)
    np.testing.assert_array_equal(st1, other.energy.stamina)
    np.testing.assert_array_equal(d1, d2)
    np.testing.assert_allclose(a1, a2, rtol=0, atol=1e-15)
    assert (k1[m.tackle_left > 0] == NONE).all()


def test_the_tackle_lockout_takes_the_turn_out_of_the_draws():
    """A locked turner draws no turn noise: the stream moves by the unlocked turners only."""
    m = _match_at(0, 5)
    kind = np.full(N_OBJECTS, TURN, dtype=np.int8)
    kind[BALL] = NONE
    m.tackle_left = np.zeros(N_OBJECTS, dtype=np.int64)
    m.tackle_left[1:11] = 4
    m.rng = np.random.default_rng(3)
    m._body_commands_compiled(kind, np.full(N_OBJECTS, 30.0), np.zeros(N_OBJECTS), np.zeros(N_OBJECTS))
    ref = np.random.default_rng(3)
    ref.uniform(-1, 1, 12)  # 22 turners - 10 locked
    assert m.rng.bit_generator.state == ref.bit_generator.state


def _random_energy(rng, n):
    s = StaminaState(stamina=rng.uniform(0.0, 8000.0, n), effort=rng.uniform(0.55, 1.0, n),
                     recovery=rng.uniform(0.45, 1.0, n), capacity=rng.uniform(-5.0, 200.0, n))
    s.stamina[: n // 4] = rng.choice([0.0, 2000.0, 2400.0, 2400.0001, 4800.0, 8000.0], n // 4)  # thresholds
    return s


@pytest.mark.parametrize("capacity", [130600.0, 100.0, 0.5, 0.0, -1.0])  # 0 and 0.5: the capacity caps the gain
def test_the_compiled_stamina_update_equals_the_numpy_one(capacity):
    p = ServerParams(stamina_capacity=capacity)
    rng = np.random.default_rng(int(capacity) % 97)
    n = 500
    inc, emin, emax = rng.uniform(40, 60, n), rng.uniform(0.55, 0.65, n), rng.uniform(0.9, 1.0, n)
    a = _random_energy(rng, n)
    b = a.copy()
    before = a.copy()
    # the kernel itself (plain Python without numba), against the numpy reference
    a.stamina, a.effort, a.recovery, a.capacity = stamina_module._update_compiled(
        a.stamina, a.effort, a.recovery, a.capacity, inc, emin, emax, stamina_module._rules(p))
    update_stamina_numpy(p, b, inc, emin, emax)
    for name in ("stamina", "effort", "recovery", "capacity"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert (a.effort != before.effort).any() and (a.recovery != before.recovery).any()


def test_the_stamina_update_never_writes_the_old_arrays():
    rng = np.random.default_rng(0)
    s = _random_energy(rng, 23)
    old = s.stamina
    kept = old.copy()
    update_stamina(P, s, np.full(23, 45.0), np.full(23, 0.6), np.full(23, 1.0))
    assert s.stamina is not old
    np.testing.assert_array_equal(old, kept)


def test_other_shapes_take_the_numpy_path():
    """(2, 3) arrays, or one array of another length: the numpy reference (broadcasting), not the kernel."""
    s = StaminaState(stamina=np.full((2, 3), 1000.0), effort=np.full((2, 3), 0.8), recovery=np.ones((2, 3)),
                     capacity=np.full((2, 3), 130600.0))
    update_stamina(P, s, np.full(3, 45.0), np.full(3, 0.6), np.full(3, 1.0))
    # by hand: 1000 <= 0.3 * 8000, so recovery 1 - 0.002 and effort 0.8 - 0.005; gain 0.998 * 45
    np.testing.assert_allclose(s.recovery, 0.998, rtol=0, atol=1e-15)
    np.testing.assert_allclose(s.effort, 0.795, rtol=0, atol=1e-15)
    np.testing.assert_allclose(s.stamina, 1000.0 + 0.998 * 45.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(s.capacity, 130600.0 - 0.998 * 45.0, rtol=0, atol=1e-9)
    assert not stamina_module._one_length(np.zeros(3), np.zeros(4))
    assert not stamina_module._one_length(np.zeros(3), np.zeros(3, dtype=np.float32))
    assert not stamina_module._one_length(np.zeros((3, 1)))
    assert stamina_module._one_length(np.zeros(3), np.zeros(3), np.ones(3))


@needs_numba
def test_a_game_with_the_compiled_physics_equals_one_with_the_numpy_physics(monkeypatch):
    def play(compiled: bool):
        for mod in (match_module, field_module, stamina_module):
            monkeypatch.setattr(mod, "KERNELS", compiled)
        m = Match(MatchConfig(max_cycles=600, communication=False), seed=4)
        while not m.done:
            m.step()
        return m.field.pos.copy(), m.field.body.copy(), m.energy.stamina.copy(), tuple(m.referee.score)

    a, b = play(True), play(False)
    np.testing.assert_allclose(a[0], b[0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(a[1], b[1], rtol=0, atol=1e-9)
    np.testing.assert_allclose(a[2], b[2], rtol=0, atol=1e-6)
    assert a[3] == b[3]


def test_update_stamina_dispatches_one_length_arrays_to_the_kernel(monkeypatch):
    calls = []

    def spy(*args):
        calls.append(args)
        return tuple(a.copy() for a in args[:4])

    monkeypatch.setattr(stamina_module, "KERNELS", True)
    monkeypatch.setattr(stamina_module, "_update_compiled", spy)
    s = _random_energy(np.random.default_rng(1), 23)
    inc, emin, emax = np.full(23, 45.0), np.full(23, 0.6), np.full(23, 1.0)
    given = (s.stamina, s.effort, s.recovery, s.capacity, inc, emin, emax)
    update_stamina(P, s, inc, emin, emax)
    assert len(calls) == 1 and all(a is b for a, b in zip(calls[0][:7], given))
    assert calls[0][7] == stamina_module._rules(P) and calls[0][7][0] == P.stamina_max
    for bad in ("stamina", "effort", "recovery", "capacity"):  # any one of another shape: the numpy path
        t = _random_energy(np.random.default_rng(2), 23)
        setattr(t, bad, np.full((23, 1), getattr(t, bad)[0]))
        update_stamina(P, t, inc, emin, emax)
        assert len(calls) == 1, bad
    for k in range(3):  # a per-type array of another shape (broadcastable): the numpy path
        args = [inc, emin, emax]
        args[k] = np.full((1, 23), args[k][0])
        update_stamina(P, _random_energy(np.random.default_rng(3), 23), *args)
        assert len(calls) == 1
    monkeypatch.setattr(stamina_module, "KERNELS", False)
    update_stamina(P, s, inc, emin, emax)
    assert len(calls) == 1  # numba off: the numpy path


def test_the_kernel_rules_are_built_once_per_params():
    p = ServerParams(stamina_max=7000.0)
    first = stamina_module._rules(p)
    assert stamina_module._rules(p) is first
    assert first == (7000.0, p.recover_dec_thr, p.recover_dec, p.recover_min, p.effort_dec_thr, p.effort_dec,
                     p.effort_inc_thr, p.effort_inc, p.stamina_capacity)
    assert stamina_module._rules(ServerParams(stamina_max=6000.0))[0] == 6000.0


def test_a_move_grazing_a_post_is_caught_by_the_box_test():
    """An object heading straight at a post, ending 5 mm inside the contact distance, bounces off it.

    The box test's 0.01 m margin matters here: without it the move would not reach the exact rule.
    """
    f = Field(P)
    f.pos[:] = np.arange(N_OBJECTS)[:, None] * np.array([2.0, 0.0]) - np.array([40.0, 25.0])
    f.vel[:] = 0.0
    f.rand[:] = 0.0
    hx, hy = goal_post_centres(P)[3]
    contact = 0.06 + f.size[3]
    speed = 0.8
    f.pos[3] = (hx - contact - speed + 0.005, hy)  # moving +x by 0.8 ends 5 mm past contact
    f.vel[3] = (speed, 0.0)
    g = copy.deepcopy(f)
    g.space = f.space
    f._step_compiled(np.zeros((N_OBJECTS, 2)), np.random.default_rng(0), True, -1)
    g._step_numpy(np.zeros((N_OBJECTS, 2)), np.random.default_rng(0), True, -1)
    assert f.post_collided[3] and g.post_collided[3]
    assert f.pos[3, 0] < hx - contact + 1e-9  # stopped at the post, not through it
    np.testing.assert_allclose(f.pos, g.pos, rtol=0, atol=1e-12)


def test_the_goalie_holding_the_ball_does_not_collide_with_it():
    f = Field(P)
    f.pos[:] = np.arange(N_OBJECTS)[:, None] * np.array([2.0, 0.0]) - np.array([40.0, 25.0])
    f.vel[:] = 0.0
    f.rand[:] = 0.0
    f.pos[1] = (-50.0, 0.0)
    f.pos[BALL] = (-49.8, 0.0)  # 0.2 m: overlapping (sizes 0.3 + 0.085)
    held = copy.deepcopy(f)
    held.space = f.space
    f._step_compiled(np.zeros((N_OBJECTS, 2)), np.random.default_rng(0), True, -1)
    held._step_compiled(np.zeros((N_OBJECTS, 2)), np.random.default_rng(0), True, 1)
    assert f.collided[1] and f.ball_collided[1]
    assert not held.collided[1] and not held.collided[BALL]
    np.testing.assert_array_equal(held.pos[[BALL, 1]], [[-49.8, 0.0], [-50.0, 0.0]])
