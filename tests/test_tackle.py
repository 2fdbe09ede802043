"""Tackles: rcssserver 19's ``Player::tackle`` (protocol >= 12) and the lockout, answers worked out by hand.

Defaults: tackle_dist 2 m, tackle_back_dist 0 m, tackle_width 1.25 m, tackle_exponent 6,
foul_exponent 10, max_tackle_power 100, max_back_tackle_power 0, tackle_power_rate 0.027,
tackle_rand_factor 2, kick_rand 0.1, tackle_cycles 10. The fail probability is
``(|x| / dist)^e + (|y| / tackle_width)^e`` with (x, y) the ball in the body frame; the push is
``(max_back + (max - max_back) * (1 - |angle| / pi)) * tackle_power_rate * (1 - 0.5 * |ball dir| / pi)``
towards ``body + angle``. The server sets ``M_tackle_cycles = tackle_cycles`` and decrements it at
the end of every cycle: body commands are refused for the 9 cycles that follow the tackle.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ss2d_env.core.commands import TACKLE, TURN, tackle_accel, tackle_fail_probability
from ss2d_env.core.match import DecisionHook, Match
from ss2d_env.core.params import ServerParams

P = ServerParams()


class _Draws:
    """An rng stub: ``uniform(low, high)`` returns ``high`` (the largest radius, angle pi) or ``low``."""

    def __init__(self, top: bool) -> None:
        self.top = top

    def uniform(self, low=0.0, high=1.0, size=None):
        """``high`` (or ``low``) of the requested range."""
        return high if self.top else low


NO_NOISE = _Draws(top=False)  # radius U(0, r) -> 0


# ---------------------------------------------------------------- fail probability

def test_fail_probability_by_hand():
    assert tackle_fail_probability(P, (0.0, 0.0), 0.0, (1.0, 0.0)) == pytest.approx(0.5**6)
    assert tackle_fail_probability(P, (0.0, 0.0), 0.0, (1.0, 0.5)) == pytest.approx(0.5**6 + 0.4**6)
    # the body frame: body 90 deg, ball 1 m along +y = straight ahead
    assert tackle_fail_probability(P, (3.0, 4.0), math.pi / 2, (3.0, 5.0)) == pytest.approx(0.5**6)
    assert tackle_fail_probability(P, (0.0, 0.0), 0.0, (2.5, 0.0)) == pytest.approx(1.25**6)  # > 1: fails
    # behind (x <= 0) the distance is tackle_back_dist 0: a sure failure
    assert tackle_fail_probability(P, (0.0, 0.0), 0.0, (-0.5, 0.0)) == 1.0
    assert tackle_fail_probability(P, (0.0, 0.0), 0.0, (0.0, 0.5)) == 1.0  # x = 0 is not in front
    # the foul exponent 10
    assert tackle_fail_probability(P, (0.0, 0.0), 0.0, (1.0, 0.0), foul=True) == pytest.approx(0.5**10)
    assert tackle_fail_probability(P, (0.0, 0.0), 0.0, (1.0, 0.5), foul=True) == pytest.approx(
        0.5**10 + 0.4**10)


# ---------------------------------------------------------------- ball acceleration

def test_accel_straight_ahead_and_the_tackle_angle():
    body = 0.3
    ahead = (math.cos(body), math.sin(body))
    a = tackle_accel(P, (0.0, 0.0), body, ahead, (0.0, 0.0), 0.0, 0.0, NO_NOISE)
    np.testing.assert_allclose(a, 100.0 * 0.027 * np.array(ahead), atol=1e-12)  # 2.7 along the body
    a = tackle_accel(P, (0.0, 0.0), body, ahead, (0.0, 0.0), 90.0, 0.0, NO_NOISE)
    mag = (0.0 + 100.0 * (1.0 - 0.5)) * 0.027  # angle 90 deg: half of max_tackle_power
    np.testing.assert_allclose(a, mag * np.array([math.cos(body + math.pi / 2), math.sin(body + math.pi / 2)]),
                               atol=1e-12)
    a = tackle_accel(P, (0.0, 0.0), body, ahead, (0.0, 0.0), 200.0, 0.0, NO_NOISE)  # clipped to 180: power 0
    np.testing.assert_allclose(a, (0.0, 0.0), atol=1e-12)


def test_accel_with_the_ball_at_90_degrees_from_the_body():
    a = tackle_accel(P, (0.0, 0.0), 0.0, (0.0, 1.0), (0.0, 0.0), 0.0, 0.0, NO_NOISE)
    np.testing.assert_allclose(a, (2.7 * 0.75, 0.0), atol=1e-12)  # 1 - 0.5 * (pi / 2) / pi


def test_noise_magnitude_is_the_bound():
    # fail probability 0.2, ball at 1.41 m/cycle: pos_rate 0.5 + 0.5 * 0.8 = 0.9,
    # speed_rate 0.5 + 0.5 * 1.41 / (3.0 * 0.94) = 0.75; max_rand = kick_rand * 2 * 1.65
    args = (P, (0.0, 0.0), 0.0, (1.0, 0.0), (1.41, 0.0), 0.0, 0.2)
    base = tackle_accel(*args, NO_NOISE)
    top = tackle_accel(*args, _Draws(top=True))
    assert float(np.hypot(*(top - base))) == pytest.approx(0.1 * 2.0 * 1.65)
    top = tackle_accel(*args, _Draws(top=True), kick_rand=0.05)  # the type's kick_rand
    assert float(np.hypot(*(top - base))) == pytest.approx(0.05 * 2.0 * 1.65)


# ---------------------------------------------------------------- Match: the lockout

class _TackleThenTurn(DecisionHook):
    """left_10 tackles on the first cycle, then asks to turn 90 deg every cycle."""

    def __init__(self) -> None:
        self.calls = 0

    def decide(self, match, decide_fn, sign, body, kind, power, direction):
        """Overwrite left_10's command (side 0, index 9)."""
        kind[0, 9], power[0, 9], direction[0, 9] = (TACKLE, 0.0, 0.0) if self.calls == 0 else (TURN, 90.0, 0.0)
        self.calls += 1


def test_match_tackle_locks_body_commands_for_nine_cycles():
    m = Match({"max_cycles": 30}, seed=3, decision_hook=_TackleThenTurn())
    i = 10  # left_10
    assert m.tackle_left[i] == 0
    m.step()
    assert m.tackle_left[i] == P.tackle_cycles - 1 == 9
    body = float(m.field.body[i])
    for k in range(1, 10):  # cycles 1..9 after the tackle: the turn is refused
        m.step()
        assert m.tackle_left[i] == 9 - k
        assert float(m.field.body[i]) == body, f"turned {k} cycles after the tackle"
    m.step()  # the 10th cycle: free again
    assert m.tackle_left[i] == 0
    assert float(m.field.body[i]) != body
    assert m.tackle_left[np.arange(23) != i].max() == 0  # nobody else tackled
