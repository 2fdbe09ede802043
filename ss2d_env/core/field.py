"""The pymunk field: 22 players and the ball moved with rcssserver's movement model.

State lives in numpy arrays in the global frame (metres, metres/cycle, radians); pymunk moves
the bodies one cycle (dt = 1) and resolves contacts. Per cycle (SENSOR_NOTES 2.7):
accelerations added and clipped, noise ``polar(U(0, rand*|v|), U(-pi, pi))`` added, ``pos += vel``
(pymunk), colliding objects get ``vel *= -0.1`` (rcssserver's rule), then ``vel *= decay``.

Where it differs from rcssserver: pymunk finds contacts at the start of a step, so an overlap
created by a move is pushed apart during the next cycle's step (rcssserver does it at the end
of the same step); goal posts are static circles of radius 0.06 m as in rcssserver.
"""

from __future__ import annotations

import numpy as np
import pymunk
import pymunk.batch as pmb

from . import kernels
from .params import ServerParams

__all__ = ["Field", "N_OBJECTS", "BALL"]

N_OBJECTS = 23  # ball, left_1..11, right_1..11
BALL = 0
_POST_RADIUS = 0.06  # [m] rcssserver goal post radius
_FIELDS = pmb.BodyFields.POSITION | pmb.BodyFields.VELOCITY


class Field:
    """Numpy state + pymunk space for one match. Object order: ball, left_1..11, right_1..11."""

    def __init__(self, params: ServerParams) -> None:
        self.params = params
        self.pos = np.zeros((N_OBJECTS, 2))  # [m]
        self.vel = np.zeros((N_OBJECTS, 2))  # [m/cycle], post-decay
        self.body = np.zeros(N_OBJECTS)  # [rad] global body angle (ball: unused)
        self.neck = np.zeros(N_OBJECTS)  # [rad] relative to body
        self.stamina = np.full(N_OBJECTS, params.stamina_max)
        self.collided = np.zeros(N_OBJECTS, dtype=bool)
        self.decay = np.full(N_OBJECTS, params.player_decay)
        self.decay[BALL] = params.ball_decay
        self.rand = np.full(N_OBJECTS, params.player_rand)
        self.rand[BALL] = params.ball_rand
        self.speed_max = np.full(N_OBJECTS, params.player_speed_max)
        self.speed_max[BALL] = params.ball_speed_max
        self._build_space()

    def _build_space(self) -> None:
        # threaded=False and a fresh space per match (PettingZoo pistonball, Gymnasium #728)
        space = pymunk.Space(threaded=False)
        space.gravity = (0.0, 0.0)
        space.damping = 1.0
        space.collision_slop = 0.0
        space.iterations = 4
        p = self.params
        self._bodies = []
        for i in range(N_OBJECTS):
            radius = p.ball_size if i == BALL else p.player_size
            mass = 0.2 if i == BALL else 60.0  # ball_weight, player_weight
            body = pymunk.Body(mass, float("inf"))
            shape = pymunk.Circle(body, radius)
            shape.elasticity = 0.0
            shape.friction = 0.0
            space.add(body, shape)
            self._bodies.append(body)
        hx, hw = p.pitch_length / 2.0, p.goal_width / 2.0 + _POST_RADIUS
        for x in (-hx, hx):
            for y in (-hw, hw):
                post = pymunk.Circle(space.static_body, _POST_RADIUS, (x, y))
                post.elasticity = 0.0
                space.add(post)
        self.space = space
        self._buf_out = pmb.Buffer()
        # batch order: the 23 dynamic bodies in insertion order, then the static body (posts)
        self._packed = np.zeros((N_OBJECTS + 1, 4))
        self._buf_in = pmb.Buffer()
        self._buf_in.set_float_buf(self._packed)
        radii = np.full(N_OBJECTS, self.params.player_size)
        radii[BALL] = self.params.ball_size
        self._contact2 = ((radii[:, None] + radii[None, :]) * 1.0001) ** 2

    def __getstate__(self) -> dict:
        # pymunk spaces pickle (contacts included); the cffi batch buffers do not
        state = self.__dict__.copy()
        del state["_buf_out"], state["_buf_in"]
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._buf_out = pmb.Buffer()
        self._buf_in = pmb.Buffer()
        self._buf_in.set_float_buf(self._packed)

    def step(self, accel: np.ndarray, rng: np.random.Generator) -> None:
        """Advance one cycle with per-object accelerations ``accel`` (23, 2) [m/cycle^2]."""
        v = self.vel + accel
        speed = np.hypot(v[:, 0], v[:, 1])
        over = speed > self.speed_max
        if over.any():
            v[over] *= (self.speed_max[over] / speed[over])[:, None]
            speed = np.minimum(speed, self.speed_max)
        # movement noise: polar(U(0, rand*|v|), U(-pi, pi))
        r = rng.random(N_OBJECTS) * self.rand * speed
        th = rng.uniform(-np.pi, np.pi, N_OBJECTS)
        v[:, 0] += r * np.cos(th)
        v[:, 1] += r * np.sin(th)
        packed = self._packed
        packed[:N_OBJECTS, 0:2] = self.pos
        packed[:N_OBJECTS, 2:4] = v
        pmb.set_space_bodies(self.space, _FIELDS, self._buf_in)
        self.space.step(1.0)
        out = self._buf_out
        out.clear()
        pmb.get_space_bodies(self.space, _FIELDS, out)
        data = np.frombuffer(out.float_buf(), dtype=np.float64).reshape(-1, 4)[:N_OBJECTS]
        self.pos = data[:, 0:2].copy()
        self.collided[:] = False
        if self._any_contact():
            self.collided[self._contact_bodies()] = True
            v[self.collided] *= -0.1
        self.vel = v * self.decay[:, None]

    def _any_contact(self) -> bool:
        if kernels.AVAILABLE:
            self._overlap_any = np.zeros(N_OBJECTS, dtype=bool)
            return bool(kernels.overlaps(self.pos, self._contact2, self._overlap_any))
        d = self.pos[:, None, :] - self.pos[None, :, :]
        dist2 = d[..., 0] ** 2 + d[..., 1] ** 2
        np.fill_diagonal(dist2, np.inf)
        # rcssserver's rule applies to objects overlapping after the move
        self._overlap = dist2 < self._contact2
        return bool(self._overlap.any())

    def _contact_bodies(self) -> np.ndarray:
        if kernels.AVAILABLE:
            return self._overlap_any
        return self._overlap.any(axis=1)

    def place(self, index: int, x: float, y: float, *, vel=(0.0, 0.0)) -> None:
        """Move object ``index`` (trainer-style move)."""
        self.pos[index] = (x, y)
        self.vel[index] = vel
