"""The compiled dash (core/command_kernels.py) against commands.dash_effect, the numpy reference."""

from __future__ import annotations

import numpy as np
import pytest

from ss2d_env.core import kernels
from ss2d_env.core.command_kernels import dash_effect_all
from ss2d_env.core.commands import dash_effect
from ss2d_env.core.match import Match, MatchConfig
from ss2d_env.core.params import ServerParams

# the kernel runs as plain Python without numba (mutation runs): the formula test runs either way
needs_numba = pytest.mark.skipif(not kernels.AVAILABLE, reason="whole games need the compiled kernels")


def _compiled(p, body, power, dirs, effort, dpr, stamina, extra, y, side):
    return dash_effect_all(body, power, dirs, effort, dpr, stamina, extra, y, side, p.min_dash_power,
                           p.max_dash_power, p.min_dash_angle, p.max_dash_angle, p.dash_angle_step,
                           p.back_dash_rate, p.side_dash_rate, p.slowness_on_top_for_left_team,
                           p.slowness_on_top_for_right_team, p.player_accel_max)


@pytest.mark.parametrize("overrides", [
    {}, {"dash_angle_step": 0.0}, {"dash_angle_step": 45.0, "min_dash_power": -100.0},
    {"slowness_on_top_for_left_team": 1.25, "slowness_on_top_for_right_team": 0.8}])
def test_random_dashes_agree_with_the_numpy_formula(overrides):
    p = ServerParams(**overrides)
    rng = np.random.default_rng(1)
    n = 4000
    body = rng.uniform(-np.pi, np.pi, n)
    power = rng.uniform(-150, 150, n)
    power[:50] = 0.0
    dirs = rng.uniform(-200, 200, n)
    dirs[50:100] = rng.choice([-180.0, -90.0, -67.5, 22.5, 90.0, 112.5, 180.0], 50)  # half steps: rint
    effort = rng.uniform(0.6, 1.0, n)
    dpr = rng.uniform(0.005, 0.007, n)
    stamina = rng.uniform(0, 8000, n)
    stamina[100:200] = rng.uniform(0, 30, 100)  # the consumption capped by stamina + extra
    extra = rng.uniform(0, 50, n)
    y = rng.uniform(-34, 34, n)
    side = rng.integers(0, 2, n)
    a, cost = _compiled(p, body, power, dirs, effort, dpr, stamina, extra, y, side)
    b, cost_ref = dash_effect(p, body, power, dirs, effort, dash_power_rate=dpr, stamina=stamina,
                              extra_stamina=extra, y=y, side=side)
    np.testing.assert_array_equal(cost, cost_ref)
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-15)


@needs_numba
def test_a_match_dashes_as_with_the_numpy_formula(monkeypatch):
    """Two short games, the compiled dash and the numpy one: the same game to the last bits."""
    import ss2d_env.core.match as match_module

    def play(compiled):
        monkeypatch.setattr(match_module, "KERNELS", compiled)
        m = Match(MatchConfig(max_cycles=400, communication=False), seed=2)
        while not m.done:
            m.step()
        return m.field.pos.copy(), m.energy.stamina.copy(), tuple(m.referee.score)

    (pa, sa, ga), (pb, sb, gb) = play(True), play(False)
    assert ga == gb
    np.testing.assert_allclose(pa, pb, rtol=0, atol=1e-9)
    np.testing.assert_allclose(sa, sb, rtol=0, atol=1e-9)
