"""Known-answer tests for core/field.py (mutation-driven): rcssserver's movement model, SENSOR_NOTES 2.7.

Per cycle: v = vel + accel, clipped to the object's speed max; noise polar(U(0, rand*|v|),
U(-pi, pi)); pos += v; vel *= decay; overlaps resolved in the same step (Stadium::collisions:
both moved apart from the midpoint), colliding objects get vel *= -0.1.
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
    """Run a test with the compiled collision resolution and with the Python reference."""
    if request.param == "numpy":
        monkeypatch.setattr(field_mod.collisions, "_resolve_compiled", None)
    elif field_mod.collisions._resolve_compiled is None:
        pytest.skip("numba not installed: the Python path is the only one")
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
    f.vel[BALL] = (1.6, 1.2)
    accel[BALL] = (1.6, 1.2)  # |v| 4 > 3 -> (2.4, 1.8)
    f.vel[7] = (0.0, -0.5)
    accel[7] = (0.0, -1.0)  # |v| 1.5 > 1.05 -> (0, -1.05)
    accel[8] = (0.6, 0.0)  # under the max: unchanged
    p7, p8 = f.pos[7].copy(), f.pos[8].copy()
    f.step(accel, np.random.default_rng(0))
    np.testing.assert_allclose(f.pos[BALL], (2.4, 1.8), atol=1e-9)
    np.testing.assert_allclose(f.vel[BALL], (2.4 * 0.94, 1.8 * 0.94), atol=1e-12)
    np.testing.assert_allclose(f.pos[7], p7 + (0.0, -1.05), atol=1e-9)
    np.testing.assert_allclose(f.vel[7], (0.0, -0.42), atol=1e-12)
    np.testing.assert_allclose(f.pos[8], p8 + (0.6, 0.0), atol=1e-9)


def test_pushes_are_clipped_to_each_objects_accel_max(contact_path):
    f = Field(QUIET)
    _spread(f)
    accel = np.zeros((23, 2))
    accel[BALL] = (4.0, 3.0)  # |a| 5 > ball_accel_max 2.7 -> (2.16, 1.62), then |v| 2.7 < 3
    accel[7] = (0.0, -2.0)  # |a| 2 > player_accel_max 1 -> (0, -1)
    p7 = f.pos[7].copy()
    f.step(accel, np.random.default_rng(0))
    np.testing.assert_allclose(f.pos[BALL], (2.16, 1.62), atol=1e-9)
    np.testing.assert_allclose(f.pos[7], p7 + (0.0, -1.0), atol=1e-9)


def test_an_unpushed_object_keeps_a_speed_above_its_maximum(contact_path):
    # MPObject::_inc clips the speed only when the object was pushed this cycle
    f = Field(QUIET)
    _spread(f)
    f.vel[BALL] = (3.5, 0.0)
    f.step(np.zeros((23, 2)), np.random.default_rng(0))
    np.testing.assert_allclose(f.pos[BALL], (3.5, 0.0), atol=1e-9)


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
    assert f.player_collided[1] and f.player_collided[2] and not f.ball_collided.any()
    # same step: both from the midpoint 0.65 to 0.3 + EPS on each side
    np.testing.assert_allclose(f.pos[1], (0.35, 10.0), atol=1e-9)
    np.testing.assert_allclose(f.pos[2], (0.95, 10.0), atol=1e-9)
    np.testing.assert_allclose(f.vel[1], (0.5 * 0.4 * -0.1, 0.0), atol=1e-12)
    np.testing.assert_allclose(f.vel[2], (0.0, 0.0), atol=1e-12)


@pytest.mark.parametrize("gap, touching", [(0.385 - 1e-6, True), (0.385 + 1e-9, False)])
def test_contact_distance_is_the_radii_sum(contact_path, gap, touching):
    # ball (0.085) and player (0.3): the server's strict distance < 0.385 after the move
    f = Field(QUIET)
    _spread(f)
    f.place(BALL, 10.0, 0.0)
    f.place(4, 10.0 + gap, 0.0)
    f.vel[BALL] = 0.0
    f.step(np.zeros((23, 2)), np.random.default_rng(0))
    assert bool(f.collided[BALL]) is touching and bool(f.collided[4]) is touching
    assert bool(f.ball_collided[4]) is touching
    assert f.collided.sum() == (2 if touching else 0)


def test_an_overlap_is_resolved_in_the_same_step_from_the_midpoint(contact_path):
    # ball overlapping a player by 0.085 m at rest: in play_on both move from the midpoint 10.15 to
    # (0.085 + 0.3) / 2 + EPS on each side, whatever their masses (rcssserver calcCollisionPos)
    f = Field(QUIET)
    _spread(f)
    f.place(BALL, 10.0, 0.0)
    f.place(4, 10.3, 0.0)
    f.step(np.zeros((23, 2)), np.random.default_rng(0))
    np.testing.assert_allclose(f.pos[BALL], (10.15 - 0.1925, 0.0), atol=1e-9)
    np.testing.assert_allclose(f.pos[4], (10.15 + 0.1925, 0.0), atol=1e-9)
    # outside play_on the ball stays and the player is put off it
    g = Field(QUIET)
    _spread(g)
    g.place(BALL, 10.0, 0.0)
    g.place(4, 10.3, 0.0)
    g.step(np.zeros((23, 2)), np.random.default_rng(0), play_on=False)
    np.testing.assert_allclose(g.pos[BALL], (10.0, 0.0), atol=1e-12)
    np.testing.assert_allclose(g.pos[4], (10.385, 0.0), atol=1e-9)


def test_goal_posts_are_four_small_static_circles():
    f = Field(P)
    posts = [s for s in f.space.static_body.shapes]
    assert len(posts) == 4
    assert all(s.radius == pytest.approx(0.06) for s in posts)
    centres = sorted((round(s.offset[0], 6), round(s.offset[1], 6)) for s in posts)
    # rcssserver nearestPost: (+-(52.5 - 0.06), +-(14.02 / 2 + 0.06))
    assert centres == [(-52.44, -7.07), (-52.44, 7.07), (52.44, -7.07), (52.44, 7.07)]
    assert f.size[BALL] == 0.085 and (f.size[1:] == 0.3).all()


def test_a_ball_shot_at_a_post_bounces_back(contact_path):
    f = Field(QUIET)
    _spread(f)
    # the ball 1 m in front of the post (52.44, 7.07) moving straight at it at 2 m/cycle: it meets the
    # post's circle (radius 0.06 + 0.085) after 0.855 m and the remaining 1.145 m are mirrored back
    f.place(BALL, 51.44, 7.07, vel=(2.0, 0.0))
    f.step(np.zeros((23, 2)), np.random.default_rng(0))
    assert f.post_collided[BALL]
    np.testing.assert_allclose(f.pos[BALL], (52.44 - 0.145 - 1.145, 7.07), atol=1e-6)
    np.testing.assert_allclose(f.vel[BALL], (-2.0 * 0.94, 0.0), atol=1e-9)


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
