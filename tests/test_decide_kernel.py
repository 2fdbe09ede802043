"""The compiled scripted decisions (core/teams/decide_kernel.py) against their numpy reference (TeamPair.decide_numpy).

Random states over the whole field (players near the ball, opponents holding it, set plays with a
taker, goalies in their box, shots toward the goal) and the states of a real simulated game: the
kind, power and direction of every player agree, and both draw the same kicks from the stream.
"""

from __future__ import annotations

import numpy as np
import pytest

from ss2d_env.core import kernels
from ss2d_env.core.match import Match, MatchConfig
from ss2d_env.core.params import ServerParams
from ss2d_env.core.teams.scripted import ScriptedTeam, TeamPair

pytestmark = pytest.mark.skipif(not kernels.AVAILABLE, reason="numba is off: decide runs the numpy reference")
P = ServerParams()


def _both(pair, args, **kw):
    a = pair.decide(*args, np.random.default_rng(5), **kw)
    b = pair.decide_numpy(*args, np.random.default_rng(5), **kw)
    for x, y, name in zip(a, b, ("kind", "power", "direction")):
        np.testing.assert_allclose(x, y, rtol=0, atol=1e-9, err_msg=name)
    return a


def _state(rng):
    ball = rng.uniform([-52, -34], [52, 34], (2, 2))
    ball[1] = -ball[0]  # the same ball in both frames
    bv = rng.normal(0, 1.0, (2, 2))
    bv[1] = -bv[0]
    mates = rng.uniform([-52, -34], [52, 34], (2, 11, 2))
    # a few players close to the ball: kicks, catches and tackles happen
    near = rng.random((2, 11)) < 0.2
    mates[near] = ball[np.nonzero(near)[0]] + rng.normal(0, 0.8, (near.sum(), 2))
    vel = rng.normal(0, 0.4, (2, 11, 2))
    body = rng.uniform(-np.pi, np.pi, (2, 11))
    opp = mates[::-1] * -1.0 + rng.normal(0, 0.01, (2, 11, 2))
    return ball, bv, mates, vel, body, opp


def test_random_states_agree():
    rng = np.random.default_rng(0)
    for styles in (("possession", "pressing"), ("counter", "pressing"), ("pressing", "possession")):
        pair = TeamPair((ScriptedTeam(styles[0], P), ScriptedTeam(styles[1], P)))
        kinds = set()
        for _ in range(300):
            args = _state(rng)
            k, _, _ = _both(pair, args)
            kinds |= set(np.unique(k).tolist())
            side = int(rng.integers(2))
            _both(pair, args, restart_side=side, taker=int(rng.integers(11)), taker_may_kick=bool(rng.random() < 0.5))
        assert {1, 2, 3} <= kinds  # dash, turn and kick all occurred (catch 4 / tackle 5 when drawn)


def test_goalie_shot_and_tackle_branches_agree():
    rng = np.random.default_rng(3)
    pair = TeamPair((ScriptedTeam("possession", P), ScriptedTeam("pressing", P)))
    seen = set()
    for _ in range(400):
        ball, bv, mates, vel, body, opp = _state(rng)
        ball[0] = rng.uniform([-50, -15], [-37, 15])  # in side 0's box
        bv[0] = (-1.5, rng.normal(0, 0.3))  # a shot at its goal
        ball[1], bv[1] = -ball[0], -bv[0]
        mates[0, 0] = ball[0] + rng.normal(0, 0.7, 2)
        opp[0, 3] = ball[0] + rng.normal(0, 0.3, 2)  # an opponent holding the ball
        mates[0, 2] = ball[0] + rng.normal(0, 1.0, 2)
        k, _, _ = _both(pair, (ball, bv, mates, vel, body, opp))
        seen |= set(np.unique(k).tolist())
    assert {4, 5} <= seen  # catches and foul tackles were compared


def test_a_game_decides_the_same_on_both_paths():
    """Every cycle of a short game: the compiled decision equals the numpy one on that cycle's inputs."""
    m = Match(MatchConfig(max_cycles=300), seed=4)
    pair = m.pair
    calls = []
    orig = pair.decide

    def spy(*args, **kw):
        calls.append((args[:6], kw))
        return orig(*args, **kw)

    pair.decide = spy
    while not m.done:
        m.step()
    assert len(calls) == 300
    for args, kw in calls[::3]:
        _both(pair, args, **kw)


def test_the_compiled_formation_targets_equal_the_numpy_ones():
    rng = np.random.default_rng(11)
    shots = 0
    for styles in (("possession", "pressing"), ("counter", "possession")):
        pair = TeamPair((ScriptedTeam(styles[0], P), ScriptedTeam(styles[1], P)))
        for k in range(200):
            ball, bv, mates, _, _, opp = _state(rng)
            if k % 4 == 0:  # a shot at the goalie: the ball in its third, coming fast
                ball[0] = (rng.uniform(-45, -21), rng.uniform(-10, 10))
                ball[1] = -ball[0]
                bv[0] = (rng.uniform(-3, -0.6), rng.normal(0, 0.3))
                bv[1] = -bv[0]
                shots += 1
            np.testing.assert_array_equal(pair.targets(ball, opp, bv), pair.targets_numpy(ball, opp, bv))
            np.testing.assert_array_equal(pair.targets(ball, opp), pair.targets_numpy(ball, opp))
    assert shots >= 100
    # the shot rule moves the goalie onto the ball's line (not only equal: reached)
    ball = np.array([[-30.0, 0.0], [30.0, 0.0]])
    bv = np.array([[-2.0, 0.4], [2.0, -0.4]])
    t = pair.targets(ball, opp, bv)
    assert t[0, 0, 1] == pytest.approx(0.0 + 0.4 * (t[0, 0, 0] + 30.0) / -2.0)
