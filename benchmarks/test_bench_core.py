"""pytest-benchmark suite of the per-cycle hot path: ``pytest benchmarks`` (not part of the tests).

Figures only; no thresholds (speed targets live in docs/benchmarks.md, not in assertions).
"""

from __future__ import annotations

import numpy as np
import pytest

from ss2d_env.core.match import Match, MatchConfig
from ss2d_env.core.params import ServerParams
from ss2d_env.core.see_message import see_full


def _world(seed=0):
    rng = np.random.default_rng(seed)
    return (rng.uniform([-52, -34], [52, 34], (23, 2)), rng.uniform(-1, 1, (23, 2)),
            rng.uniform(-np.pi, np.pi, 23), rng.uniform(-1.5, 1.5, 23))


@pytest.mark.parametrize("landmarks", [False, True], ids=["movables", "with_landmarks"])
def test_see_11_observers(benchmark, landmarks):
    pos, vel, body, neck = _world()
    obs = np.arange(1, 23, 2)
    rng = np.random.default_rng(0)
    p = ServerParams()
    benchmark(lambda: see_full(p, rng, observer_index=obs, pos=pos, vel=vel, body=body, neck=neck,
                               view_width=np.ones(len(obs), int), with_landmarks=landmarks))


def test_match_cycle(benchmark):
    m = Match(MatchConfig(max_cycles=None), seed=0)

    def cycle():
        if m.done:
            m.reset(0)
        m.step()

    benchmark(cycle)
