"""The field: 22 players and the ball moved by rcssserver 19's movement and collision rules.

State lives in numpy arrays in the global frame (metres, metres/cycle, radians). One cycle, in
the server's order (``MPObject::_inc`` for every object, then ``Stadium::collisions``):

1. the pushes of the cycle (dashes, the sum of the kicks and tackles on the ball) are clipped
   to the object's ``accel_max`` (``player_accel_max``, ``ball_accel_max``), added to the
   velocity, the velocity is clipped to the object's ``speed_max`` (the player's type's);
2. noise ``polar(U(0, rand * |v|), U(-pi, pi))`` is added;
3. an object starting inside a goal post (radius 0.06 m + its size) is pushed out; a move that
   crosses a post bounces off it (``goal_posts``: the segment query runs on a pymunk space that
   holds the four posts, the reflection is the server's);
4. ``pos += vel`` and ``vel *= decay`` (the type's ``player_decay``, ``ball_decay``);
5. collisions are resolved **in the same step** (:mod:`.collisions`): overlapping pairs are moved
   apart from their midpoint, up to 10 passes; every object that collided gets ``vel *= -0.1``.

Per-object constants come from a :class:`~.player_types.TypeArrays` (type 0 for everyone when
none is given): ``decay``, ``speed_max``, ``size``; the arrays may be changed between steps.
"""

from __future__ import annotations

import math

import numpy as np
import pymunk

from . import collisions
from .field_kernels import move_finish, move_start
from .kernels import AVAILABLE as KERNELS
from .params import ServerParams
from .player_types import TypeArrays

__all__ = ["Field", "N_OBJECTS", "BALL", "GOAL_POST_RADIUS", "goal_post_centres"]

N_OBJECTS = 23  # ball, left_1..11, right_1..11
BALL = 0
GOAL_POST_RADIUS = 0.06  # [m] rcssserver ServerParam::goalPostRadius()
_EPS = 1.0e-10  # rcssserver's EPS


def goal_post_centres(p: ServerParams) -> np.ndarray:
    """(4, 2) post centres [m]: ``(+-(pitch_length/2 - r), +-(goal_width/2 + r))`` (rcssserver nearestPost)."""
    x = p.pitch_length / 2.0 - GOAL_POST_RADIUS
    y = p.goal_width / 2.0 + GOAL_POST_RADIUS
    return np.array([[-x, -y], [-x, y], [x, -y], [x, y]])


class Field:
    """Numpy state for one match. Object order: ball, left_1..11, right_1..11."""

    def __init__(self, params: ServerParams, types: TypeArrays | None = None) -> None:
        self.params = params
        types = types if types is not None else TypeArrays.default(params)
        self.pos = np.zeros((N_OBJECTS, 2))  # [m]
        self.vel = np.zeros((N_OBJECTS, 2))  # [m/cycle], post-decay
        self.body = np.zeros(N_OBJECTS)  # [rad] global body angle (ball: unused)
        self.neck = np.zeros(N_OBJECTS)  # [rad] relative to body
        self.stamina = np.full(N_OBJECTS, params.stamina_max)
        self.collided = np.zeros(N_OBJECTS, dtype=bool)  # any collision this step (vel *= -0.1)
        self.ball_collided = np.zeros(N_OBJECTS, dtype=bool)  # players that touched the ball
        self.player_collided = np.zeros(N_OBJECTS, dtype=bool)  # players that touched a player
        self.post_collided = np.zeros(N_OBJECTS, dtype=bool)
        self.rand = np.full(N_OBJECTS, params.player_rand)
        self.rand[BALL] = params.ball_rand
        self.accel_max = np.full(N_OBJECTS, params.player_accel_max)
        self.accel_max[BALL] = params.ball_accel_max
        self.set_types(types)
        self._posts = goal_post_centres(params)
        self._post_x, self._post_y = float(self._posts[3, 0]), float(self._posts[3, 1])  # |x|, |y| of every post
        self._build_space()

    def set_types(self, types: TypeArrays) -> None:
        """Take the players' decay, top speed and size from ``types`` (the ball's from the params)."""
        p = self.params
        self.decay = types.player_decay.copy()
        self.decay[BALL] = p.ball_decay
        self.speed_max = types.player_speed_max.copy()
        self.speed_max[BALL] = p.ball_speed_max
        self.size = types.player_size.copy()
        self.size[BALL] = p.ball_size

    def _build_space(self) -> None:
        # the goal posts as static circles; a fresh space per field (PettingZoo pistonball, Gymnasium #728)
        space = pymunk.Space(threaded=False)
        for x, y in self._posts:
            space.add(pymunk.Circle(space.static_body, GOAL_POST_RADIUS, (float(x), float(y))))
        self.space = space

    def step(self, accel: np.ndarray, rng: np.random.Generator, *, play_on: bool = True,
             catcher: int = -1) -> None:
        """Advance one cycle with per-object pushes ``accel`` (23, 2) [m/cycle^2].

        ``play_on`` selects the server's ball-player collision rule (outside play_on the ball
        stays and the player is moved off it); ``catcher`` (an object index or -1) is the goalie
        holding the ball, which does not collide with it.
        """
        if KERNELS:
            self._step_compiled(accel, rng, play_on, catcher)
        else:
            self._step_numpy(accel, rng, play_on, catcher)

    def _step_compiled(self, accel, rng, play_on: bool, catcher: int) -> None:
        """:meth:`_step_numpy` with its vector parts in :mod:`.field_kernels` (same draws, same order)."""
        r01 = rng.random(N_OBJECTS)
        th = rng.uniform(-np.pi, np.pi, N_OBJECTS)
        pos, v, near = move_start(self.pos, self.vel, np.ascontiguousarray(accel, dtype=np.float64), self.accel_max,
                                  self.speed_max, self.rand, r01, th, self.size, GOAL_POST_RADIUS, self._post_x,
                                  self._post_y)
        self.post_collided[:] = False
        if near.any():
            for i in np.nonzero(near)[0]:
                pos[i], v[i], self.post_collided[i] = self._post_move(self.pos[i], v[i], float(self.size[i]), rng)
        move_finish(pos, v, self.decay, self.size, bool(play_on), int(catcher), self.collided, self.ball_collided,
                    self.player_collided)
        self.pos = pos
        self.vel = v

    def _step_numpy(self, accel, rng, play_on: bool, catcher: int) -> None:
        """The reference cycle (the module doc's steps 1-5) in numpy."""
        a = np.asarray(accel, dtype=np.float64)
        an = np.hypot(a[:, 0], a[:, 1])
        over = an > self.accel_max
        if over.any():
            a = a.copy()
            a[over] *= (self.accel_max[over] / an[over])[:, None]
        pushed = an > 0.0
        v = np.where(pushed[:, None], self.vel + a, self.vel)
        speed = np.hypot(v[:, 0], v[:, 1])
        over = pushed & (speed > self.speed_max)
        if over.any():
            v[over] *= (self.speed_max[over] / speed[over])[:, None]
        # movement noise: polar(U(0, rand*|v|), U(-pi, pi)), |v| after acceleration and clipping
        speed = np.hypot(v[:, 0], v[:, 1])
        r = rng.random(N_OBJECTS) * self.rand * speed
        th = rng.uniform(-np.pi, np.pi, N_OBJECTS)
        v[:, 0] += r * np.cos(th)
        v[:, 1] += r * np.sin(th)
        self.post_collided[:] = False
        pos = self.pos + v
        near = self._near_posts(self.pos, v)
        for i in np.nonzero(near)[0]:
            pos[i], v[i], self.post_collided[i] = self._post_move(self.pos[i], v[i], float(self.size[i]), rng)
        v *= self.decay[:, None]
        self.collided[:] = False
        self.ball_collided[:] = False
        self.player_collided[:] = False
        collisions.resolve(pos, self.size, play_on, catcher, self.collided, self.ball_collided,
                           self.player_collided)
        v[self.collided] *= -0.1
        self.pos = pos
        self.vel = v

    # ------------------------------------------------------------------ goal posts
    def _near_posts(self, pos: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Objects whose move may touch a post (a cheap box test; the exact rule in :meth:`_post_move`)."""
        reach = GOAL_POST_RADIUS + self.size + np.hypot(v[:, 0], v[:, 1]) + 0.01
        hx, hy = self._posts[3]
        return (np.abs(np.abs(pos[:, 0]) - hx) < reach) & (np.abs(np.abs(pos[:, 1]) - hy) < reach)

    def _nearest_post(self, pos) -> np.ndarray:
        x = self._posts[3, 0] if pos[0] > 0 else -self._posts[3, 0]
        y = self._posts[3, 1] if pos[1] > 0 else -self._posts[3, 1]
        return np.array([x, y])

    def _post_move(self, pos, vel, size: float, rng: np.random.Generator):
        """One object's move with rcssserver's post rule: (end position, velocity, touched a post)."""
        pos, vel = np.array(pos, dtype=np.float64), np.array(vel, dtype=np.float64)
        radius = GOAL_POST_RADIUS + size
        hit = False
        centre = self._nearest_post(pos)
        for _ in range(8):  # start inside a post: out to its surface, velocity mirrored
            diff = pos - centre
            if math.hypot(*diff) >= radius:
                break
            hit = True
            if not diff.any():
                ang = rng.uniform(-np.pi, np.pi)
                diff = radius * np.array([math.cos(ang), math.sin(ang)])
            else:
                diff *= radius / math.hypot(*diff)
            pos = centre + diff
            while math.hypot(*(pos - centre)) < radius:
                diff *= 1.01
                pos = centre + diff
            if vel.any():
                vel = _mirror(vel, centre - pos)
            centre = self._nearest_post(pos)
        new = pos + vel
        for _ in range(8):  # the move crosses a post: bounce, the rest of the move mirrored
            if not (new - pos).any():
                break
            q = self.space.segment_query_first((float(pos[0]), float(pos[1])), (float(new[0]), float(new[1])),
                                               size, pymunk.ShapeFilter())
            if q is None or q.alpha <= 0.0:
                break
            hit = True
            inter = pos + q.alpha * (new - pos)
            centre = np.array([q.shape.offset.x, q.shape.offset.y])
            rem = new - inter
            to_centre = centre - inter
            pos = inter - _EPS * to_centre / math.hypot(*to_centre)
            rem = _mirror(rem, to_centre)
            new = pos + rem
            vel = math.hypot(*vel) * rem / max(math.hypot(*rem), 1e-300)
        return new, vel, hit

    def place(self, index: int, x: float, y: float, *, vel=(0.0, 0.0)) -> None:
        """Move object ``index`` (trainer-style move)."""
        self.pos[index] = (x, y)
        self.vel[index] = vel


def _mirror(vec: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """``vec`` with its component along ``normal`` reversed (rcssserver: rotate, x = -x, rotate back)."""
    n = normal / math.hypot(*normal)
    return vec - 2.0 * float(vec @ n) * n
