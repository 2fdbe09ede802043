"""Shared pieces of the talk tests: a quiet true state, trackers, sightings.

Used by test_talk.py and test_wait_requests.py (the fixture ``talk_path`` in conftest.py runs a
test on the compiled kernels and on the numpy reference).
"""

from __future__ import annotations

import math

import numpy as np

from ss2d_env.core.params import ServerParams
from ss2d_env.core.tracker import Tracker

P = ServerParams()


def state():
    """True state: players on a line at y = 30, far from everything the tests put near the ball."""
    pos = np.zeros((23, 2))
    for i in range(1, 23):
        pos[i] = (-50.0 + 4.5 * i, 30.0)
    return pos, np.zeros((23, 2)), np.where(np.arange(23) > 11, math.pi, 0.0), np.full(23, P.stamina_max)


def tracker(pos, vel, body):
    """The 22 players' trackers knowing only themselves (the exact self pose)."""
    tr = Tracker(P, np.arange(1, 23))
    tr.set_self(pos, vel, body)
    return tr


def seen(tr, observer, j, xy, v=(0.0, 0.0), body_deg=0.0):
    """Observer (object index) saw object j this cycle, its number too, at xy [m] with v [m/cycle]."""
    r = observer - 1
    tr.pos[r, j] = xy
    tr.vel[r, j] = v
    tr.body[r, j] = math.radians(body_deg)
    tr.counts[:, r, j] = 0
    tr.ident[r, j] = True

