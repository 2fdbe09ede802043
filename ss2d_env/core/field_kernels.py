"""Compiled twins of :meth:`.field.Field.step`'s two vector parts (the move, then decay + collisions).

``move_start`` is steps 1-2 of the field's cycle and the post box test: each push clipped to
the object's ``accel_max``, added to the velocity, the velocity clipped to ``speed_max`` (pushed
objects only), the movement noise ``polar(r01 * rand * |v|, theta)`` from the pre-drawn uniforms,
the end positions ``pos + v`` and the objects whose move may touch a goal post (those are moved
by the Python post rule, which draws its own random numbers, before ``move_finish``).
``move_finish`` is steps 4-5: ``v *= decay``, the same-step collisions (:mod:`.collisions`,
compiled) and ``v *= -0.1`` for every object that collided.

Same formulas, same order as the numpy path in :mod:`.field` (the reference, and the path with
``SS2D_KERNELS=numpy``); cos/sin are libm's here (numpy may use SIMD versions, equal to the last
bit or two: tested).
"""

from __future__ import annotations

import numpy as np

from .collisions import resolve_kernel
from .kernels import njit

# Each kernel is a plain function ``_name_py`` compiled under its public name: without numba (or with
# SS2D_KERNELS=numpy) the public name is the plain function, which mutation testing can reach.

__all__ = ["move_start", "move_finish"]


def _move_start_py(pos, vel, accel, accel_max, speed_max, rand, r01, theta, size, post_r, post_x,
               post_y):  # pragma: no cover
    """(end positions (N, 2), velocities (N, 2) before decay, near a post (N,) bool)."""
    n = pos.shape[0]
    new = np.empty((n, 2))
    v = np.empty((n, 2))
    near = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        ax, ay = accel[i, 0], accel[i, 1]
        an = np.hypot(ax, ay)
        if an > accel_max[i]:
            k = accel_max[i] / an
            ax *= k
            ay *= k
        vx, vy = vel[i, 0], vel[i, 1]
        if an > 0.0:
            vx += ax
            vy += ay
            s = np.hypot(vx, vy)
            if s > speed_max[i]:
                k = speed_max[i] / s
                vx *= k
                vy *= k
        s = np.hypot(vx, vy)
        r = r01[i] * rand[i] * s
        vx += r * np.cos(theta[i])
        vy += r * np.sin(theta[i])
        v[i, 0], v[i, 1] = vx, vy
        new[i, 0], new[i, 1] = pos[i, 0] + vx, pos[i, 1] + vy
        reach = post_r + size[i] + np.hypot(vx, vy) + 0.01
        near[i] = abs(abs(pos[i, 0]) - post_x) < reach and abs(abs(pos[i, 1]) - post_y) < reach
    return new, v, near


move_start = njit(cache=True, nogil=True, error_model="numpy")(_move_start_py)


def _move_finish_py(pos, v, decay, size, play_on, catcher, collided, ball_collided,
                    player_collided):  # pragma: no cover
    """Decay ``v``, resolve the collisions of ``pos`` and bounce the colliders, all in place."""
    n = pos.shape[0]
    for i in range(n):
        v[i, 0] *= decay[i]
        v[i, 1] *= decay[i]
        collided[i] = False
        ball_collided[i] = False
        player_collided[i] = False
    resolve_kernel(pos, size, play_on, catcher, collided, ball_collided, player_collided)
    for i in range(n):
        if collided[i]:
            v[i, 0] *= -0.1
            v[i, 1] *= -0.1


move_finish = njit(cache=True, nogil=True, error_model="numpy")(_move_finish_py)
