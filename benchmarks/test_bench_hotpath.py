"""pytest-benchmark of one cycle's hot path, see + track of 11 observers: ``pytest benchmarks``.

Figures only; no thresholds. The state is a real match's after 60 cycles (kernels if numba is
installed, else the numpy reference).
"""

from __future__ import annotations

import numpy as np
import pytest

from ss2d_env.core.match import Match, MatchConfig
from ss2d_env.core.params import ServerParams
from ss2d_env.core.see_message import see_full
from ss2d_env.core.tracker import Tracker


@pytest.fixture(scope="module")
def world():
    m = Match(MatchConfig(max_cycles=None), seed=0)
    for _ in range(60):
        m.step()
    f = m.field
    return f.pos.copy(), f.vel.copy(), f.body.copy(), f.neck.copy()


OBSERVERS = np.arange(1, 23, 2)


def _see(world, rng, params):
    pos, vel, body, neck = world
    k = len(OBSERVERS)
    return see_full(params, rng, observer_index=OBSERVERS, pos=pos, vel=vel, body=body, neck=neck,
                    view_width=np.ones(k, int), focus_dist=np.zeros(k), focus_dir=np.zeros(k),
                    with_landmarks=False)


def test_see_movables_11(benchmark, world):
    p, rng = ServerParams(), np.random.default_rng(0)
    benchmark(lambda: _see(world, rng, p))


def test_track_update_11(benchmark, world):
    p = ServerParams()
    batch = _see(world, np.random.default_rng(0), p)
    tracker = Tracker(p, OBSERVERS)
    pos, vel, body, neck = world
    face = body[OBSERVERS] + neck[OBSERVERS]

    def track():
        tracker.tick()
        tracker.update(batch, pos[OBSERVERS], vel[OBSERVERS], face)

    benchmark(track)


def test_see_and_track_11(benchmark, world):
    p, rng = ServerParams(), np.random.default_rng(0)
    tracker = Tracker(p, OBSERVERS)
    pos, vel, body, neck = world
    face = body[OBSERVERS] + neck[OBSERVERS]

    def cycle():
        tracker.tick()
        tracker.update(_see(world, rng, p), pos[OBSERVERS], vel[OBSERVERS], face)

    benchmark(cycle)
