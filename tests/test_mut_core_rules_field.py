"""Known-answer tests for core/field.py (mutation-driven): rcssserver's movement model, SENSOR_NOTES 2.7.

Per cycle: v = vel + accel, clipped to the object's speed max; noise polar(U(0, rand*|v|),
U(-pi, pi)); pos += v; overlapping objects get v *= -0.1; then vel = v * decay.
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from ss2d_env.core import field as field_mod
from ss2d_env.core.field import BALL, N_OBJECTS, Field
from ss2d_env.core.params import ServerParams

P = ServerParams()
QUIET = ServerParams(player_rand=0.0, ball_rand=0.0)  # no movement noise: motion by hand


@pytest.fixture(params=["kernel", "numpy"])
def contact_path(request, monkeypatch):
    """Run a test with the numba overlap kernel and with the numpy reference."""
    if request.param == "numpy":
        monkeypatch.setattr(field_mod.kernels, "AVAILABLE", False)
    elif not field_mod.kernels.AVAILABLE:
        pytest.skip("numba not installed: the numpy path is the only one")
    return request.param


def _spread(f: Field) -> None:
    """Players on a 5 m grid far from the ball at the origin, all at rest."""
    for i in range(1, N_OBJECTS):
        f.place(i, -40.0 + 5.0 * ((i - 1) % 11), -20.0 if i < 12 else 20.0)
    f.place(BALL, 0.0, 0.0)


def test_initial_arrays_follow_the_params():
    f = Field(ServerParams(ball_decay=0.9, player_decay=0.5, ball_rand=0.02, player_rand=0.2,
                           ball_speed_max=2.5, player_speed_max=1.2, stamina_max=7000.0))
    assert f.decay[BALL] == 0.9 and (f.decay[1:] == 0.5).all()
    assert f.rand[BALL] == 0.02 and (f.rand[1:] == 0.2).all()
    assert f.speed_max[BALL] == 2.5 and (f.speed_max[1:] == 1.2).all()
    assert (f.stamina == 7000.0).all()
    assert f.pos.shape == f.vel.shape == (23, 2) and f.body.shape == f.neck.shape == (23,)
    assert not f.collided.any() and N_OBJECTS == 23 and BALL == 0


def test_free_motion_decays_after_the_move(contact_path):
    f = Field(QUIET)
    _spread(f)
    f.place(BALL, 0.0, 0.0, vel=(1.0, -0.5))
    f.place(3, -30.0, -20.0, vel=(0.2, 0.3))
    accel = np.zeros((23, 2))
    accel[5] = (0.5, 0.0)
    p5 = f.pos[5].copy()
    f.step(accel, np.random.default_rng(0))
    np.testing.assert_allclose(f.pos[BALL], (1.0, -0.5), atol=1e-9)
    np.testing.assert_allclose(f.vel[BALL], (0.94, -0.47), atol=1e-12)
    np.testing.assert_allclose(f.pos[3], (-29.8, -19.7), atol=1e-9)
    np.testing.assert_allclose(f.vel[3], (0.08, 0.12), atol=1e-12)
    np.testing.assert_allclose(f.pos[5], p5 + (0.5, 0.0), atol=1e-9)
    np.testing.assert_allclose(f.vel[5], (0.2, 0.0), atol=1e-12)
    assert not f.collided.any()


def test_speed_is_clipped_to_each_objects_maximum(contact_path):
    f = Field(QUIET)
    _spread(f)
    accel = np.zeros((23, 2))
    accel[BALL] = (4.0, 3.0)  # |v| 5 > 3 -> (2.4, 1.8)
    accel[7] = (0.0, -2.0)  # |v| 2 > 1.05 -> (0, -1.05)
    accel[8] = (0.6, 0.0)  # under the max: unchanged
    p7, p8 = f.pos[7].copy(), f.pos[8].copy()
    f.step(accel, np.random.default_rng(0))
    np.testing.assert_allclose(f.pos[BALL], (2.4, 1.8), atol=1e-9)
    np.testing.assert_allclose(f.vel[BALL], (2.4 * 0.94, 1.8 * 0.94), atol=1e-12)
    np.testing.assert_allclose(f.pos[7], p7 + (0.0, -1.05), atol=1e-9)
    np.testing.assert_allclose(f.vel[7], (0.0, -0.42), atol=1e-12)
    np.testing.assert_allclose(f.pos[8], p8 + (0.6, 0.0), atol=1e-9)


def test_noise_is_polar_with_radius_up_to_rand_times_speed(contact_path):
    f = Field(P)
    _spread(f)
    f.vel[:] = 0.0
    f.vel[BALL] = (2.0, 0.0)
    f.vel[1:] = (0.0, 0.5)
    pos0 = f.pos.copy()
    f.step(np.zeros((23, 2)), np.random.default_rng(42))
    # the same draws by hand: r = U(0, 1) * rand * |v| for the 23 objects, then the 23 angles
    g = np.random.default_rng(42)
    r = g.random(23) * np.r_[0.05, np.full(22, 0.1)] * np.r_[2.0, np.full(22, 0.5)]
    th = g.uniform(-np.pi, np.pi, 23)
    v = np.zeros((23, 2))
    v[BALL] = (2.0, 0.0)
    v[1:] = (0.0, 0.5)
    v[:, 0] += r * np.cos(th)
    v[:, 1] += r * np.sin(th)
    np.testing.assert_allclose(f.pos, pos0 + v, atol=1e-9)
    np.testing.assert_allclose(f.vel[BALL], v[BALL] * 0.94, atol=1e-12)
    np.testing.assert_allclose(f.vel[1:], v[1:] * 0.4, atol=1e-12)


def test_objects_overlapping_after_the_move_bounce_back(contact_path):
    f = Field(QUIET)
    _spread(f)
    f.place(1, 0.0, 10.0, vel=(0.5, 0.0))  # moves to x = 0.5: 0.3 m from player 2, radii sum 0.6
    f.place(2, 0.8, 10.0)
    f.step(np.zeros((23, 2)), np.random.default_rng(0))
    assert f.collided[1] and f.collided[2] and f.collided.sum() == 2
    np.testing.assert_allclose(f.vel[1], (0.5 * -0.1 * 0.4, 0.0), atol=1e-12)
    np.testing.assert_allclose(f.vel[2], (0.0, 0.0), atol=1e-12)


@pytest.mark.parametrize("gap, touching", [(0.385 * 1.00004, True), (0.385 * 1.0003, False)])
def test_contact_distance_is_the_radii_sum_with_a_small_margin(contact_path, gap, touching):
    # ball (0.085) and player (0.3): contact below 0.385 * 1.0001 after the move
    f = Field(QUIET)
    _spread(f)
    f.place(BALL, 10.0, 0.0)
    f.place(4, 10.0 + gap, 0.0)
    f.vel[BALL] = 0.0
    f.step(np.zeros((23, 2)), np.random.default_rng(0))
    assert bool(f.collided[BALL]) is touching and bool(f.collided[4]) is touching
    assert f.collided.sum() == (2 if touching else 0)


def test_an_overlap_is_pushed_apart_by_mass():
    # ball (0.2 kg) overlapping a player (60 kg) by 0.085 m at rest: pymunk finds the contact at the start
    # of the next step and splits the separation inversely to the masses, ball : player = 60 : 0.2
    f = Field(QUIET)
    _spread(f)
    f.place(BALL, 10.0, 0.0)
    f.place(4, 10.3, 0.0)
    b0, p0 = f.pos[BALL].copy(), f.pos[4].copy()
    for _ in range(2):
        f.step(np.zeros((23, 2)), np.random.default_rng(0))
    db, dp = b0[0] - f.pos[BALL][0], f.pos[4][0] - p0[0]
    assert 0.07 < db <= 0.085 + 1e-9
    assert dp / db == pytest.approx(0.2 / 60.0, rel=1e-2)


def test_goal_posts_are_four_small_static_circles():
    f = Field(P)
    posts = [s for s in f.space.static_body.shapes]
    assert len(posts) == 4
    assert all(s.radius == pytest.approx(0.06) for s in posts)
    centres = sorted((round(s.offset[0], 6), round(s.offset[1], 6)) for s in posts)
    assert centres == [(-52.5, -7.07), (-52.5, 7.07), (52.5, -7.07), (52.5, 7.07)]
    radii = sorted(s.radius for s in f.space.shapes if s.body is not f.space.static_body)
    assert radii == [0.085] + [0.3] * 22
    masses = sorted(b.mass for b in f.space.bodies)
    assert masses == [0.2] + [60.0] * 22
    assert tuple(f.space.gravity) == (0.0, 0.0) and f.space.damping == 1.0


def test_place_sets_position_and_velocity():
    f = Field(P)
    f.place(6, 3.0, -4.0, vel=(0.1, 0.2))
    np.testing.assert_array_equal(f.pos[6], (3.0, -4.0))
    np.testing.assert_array_equal(f.vel[6], (0.1, 0.2))
    f.place(6, 1.0, 1.0)
    np.testing.assert_array_equal(f.vel[6], (0.0, 0.0))


def test_pickled_field_steps_like_the_original():
    f = Field(P)
    _spread(f)
    f.vel[1:] = (0.3, 0.1)
    g = pickle.loads(pickle.dumps(f))
    for _ in range(3):
        accel = np.zeros((23, 2))
        accel[BALL] = (0.4, 0.0)
        f.step(accel, np.random.default_rng(7))
        g.step(accel, np.random.default_rng(7))
    np.testing.assert_array_equal(f.pos, g.pos)
    np.testing.assert_array_equal(f.vel, g.vel)
