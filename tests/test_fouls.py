"""Fouls as rcssserver 19 calls them (Player::tackle with the foul flag, Referee::checkFoul, FoulRef).

Known answers worked out from the server's rules: an intentional foul tackle (``(tackle DIR on)``)
on a ball holder has no tackle lockout, charges the holder for ``foul_cycles`` (5: 4 more cycles
without body commands) and is called with ``foul_detect_probability`` (0.5 for type 0): then
``foul_charge_<side>`` for 30 cycles and the fouled side's free kick, taken by its player nearest
the ball (not its goalie).
"""

from __future__ import annotations

import numpy as np
import pytest

from ss2d_env.core.commands import DASH, TACKLE, TURN
from ss2d_env.core.match import DecisionHook, Match
from ss2d_env.core.params import ServerParams
from ss2d_env.core.referee import AFTER_FOUL_WAIT, PLAY_MODES, Referee

P = ServerParams()


def test_referee_foul_charge_then_the_fouled_sides_free_kick():
    r = Referee(P)
    r.play_mode, r.restart_side = "play_on", None
    pos, vel = np.zeros((23, 2)), np.ones((23, 2))
    r.foul_charge(0, pos, vel, where=(60.0, -40.0))  # left fouled; the tackler stood off the pitch
    assert r.play_mode == "foul_charge_l" and r.restart_side == 1 and r.fouls == [1, 0]
    assert pos[0].tolist() == [52.5, -34.0] and vel[0].tolist() == [0.0, 0.0]  # the ball within the pitch
    assert not r.may_take() and r.set_play()  # nobody kicks during foul_charge
    for _ in range(AFTER_FOUL_WAIT):
        assert r.judge(pos, vel) is None and r.play_mode == "foul_charge_l"
    r.judge(pos, vel)  # the 31st cycle: the free kick of the fouled (right) side
    assert r.play_mode == "free_kick_r" and r.restart_side == 1 and not r.goalie_free_kick
    assert AFTER_FOUL_WAIT == 30 and PLAY_MODES[-2:] == ("foul_charge_l", "foul_charge_r")


def test_a_goalie_catch_free_kick_is_the_goalies_and_a_restart_clears_it():
    r = Referee(P)
    pos, vel = np.zeros((23, 2)), np.zeros((23, 2))
    r.goalie_catch(1, pos, vel, 12)
    assert r.play_mode == "free_kick_r" and r.goalie_free_kick
    r.restart("kick_in_l", 0)
    assert not r.goalie_free_kick


class _FoulTackle(DecisionHook):
    """left_10 tackles (foul flag on/off) in the first cycle; right_5, holding the ball, dashes and then turns."""

    def __init__(self, foul: bool) -> None:
        self.foul, self.calls = foul, 0

    def reset(self, match):
        """left_10 at (0, 0) facing +x, the ball 1 m ahead, right_5 0.5 m beyond it facing the tackler."""
        f = match.field
        f.pos[10], f.body[10] = (0.0, 0.0), 0.0
        f.pos[0], f.vel[0] = (1.0, 0.0), (0.0, 0.0)
        f.pos[16], f.body[16] = (1.5, 0.0), np.pi
        match.referee.play_mode, match.referee.restart_side = "play_on", None

    def decide(self, match, decide_fn, sign, body, kind, power, direction):
        """Overwrite left_10's and right_5's commands."""
        if self.calls == 0:
            kind[0, 9], power[0, 9], direction[0, 9] = TACKLE, 0.0, 1.0 if self.foul else 0.0
            kind[1, 4], power[1, 4], direction[1, 4] = DASH, 50.0, 0.0
        else:
            kind[1, 4], power[1, 4], direction[1, 4] = TURN, 90.0, 0.0
            kind[0, 9], power[0, 9], direction[0, 9] = TURN, 90.0, 0.0
        self.calls += 1


def _first_cycle(foul: bool, seed: int) -> Match:
    m = Match({"max_cycles": 60, "player_types": "default", "communication": False}, seed=seed,
              decision_hook=_FoulTackle(foul))
    m.step()
    return m


def test_an_intentional_foul_tackle_charges_the_holder_and_has_no_lockout():
    # the fail probability with the foul exponent 10: (1 / 2)^10 ~ 0.001 -> the tackle succeeds
    called = 0
    for seed in range(16):
        m = _first_cycle(True, seed)
        assert m.tackle_left[10] == 0  # no tackle lockout after a foul tackle
        assert m.tackle_left[16] == P.foul_cycles - 1 == 4  # the holder: 4 more cycles without commands
        body = float(m.field.body[16])
        for _ in range(4):
            m.step()
            assert float(m.field.body[16]) == body  # its turns are refused
        m.step()
        assert float(m.field.body[16]) != body  # free again
        called += m.referee.fouls[0]
    assert 3 <= called <= 13  # called with foul_detect_probability 0.5 (16 tries)


def test_a_called_foul_gives_foul_charge_then_the_free_kick_to_the_nearest_player():
    for seed in range(40):
        m = _first_cycle(True, seed)
        if m.referee.fouls[0]:
            break
    else:
        pytest.fail("no foul called in 40 tries at probability 0.5")
    assert m.referee.play_mode == "foul_charge_l" and m.referee.restart_side == 1
    np.testing.assert_allclose(m.field.pos[0], (0.0, 0.0), atol=1e-9)  # where the tackler stood
    for _ in range(AFTER_FOUL_WAIT):
        m.step()
    assert m.referee.play_mode == "free_kick_r" and not m.referee.goalie_free_kick


def test_a_tackle_without_the_flag_locks_the_tackler_and_the_holder_facing_the_ball_is_fouled_through():
    # right_5 faces the tackler (body pi): its body is 180 deg from the line tackler -> ball, so the
    # accidental-foul geometry fails (body within 90 deg needed): no foul, and the normal lockout
    for seed in range(8):
        m = _first_cycle(False, seed)
        assert m.tackle_left[10] == P.tackle_cycles - 1 and m.tackle_left[16] == 0
        assert m.referee.fouls == [0, 0] and m.referee.play_mode == "play_on"


def test_a_holder_dashing_through_the_line_to_the_ball_is_an_accidental_foul():
    class Through(_FoulTackle):
        def reset(self, match):
            super().reset(match)
            f = match.field
            f.pos[16], f.body[16] = (0.6, 0.0), 0.0  # between the tackler and the ball, facing the ball's side

    called = 0
    for seed in range(16):
        m = Match({"max_cycles": 5, "player_types": "default", "communication": False}, seed=seed,
                  decision_hook=Through(False))
        m.step()
        called += m.referee.fouls[0]
    assert 3 <= called <= 13  # detected with probability 0.5


# ---------------------------------------------------------------- the goalie's catch (Player::goalieCatch)

def test_catch_probability_by_hand():
    from ss2d_env.core.commands import catch_probability

    # type 0 (stretch 1): the 1.2 m x 1 m rectangle ahead along the catch direction, probability 1 inside
    assert catch_probability(P, (0.0, 0.0), 0.0, 0.0, (1.0, 0.4)) == 1.0
    assert catch_probability(P, (0.0, 0.0), 0.0, 0.0, (1.25, 0.0)) == 0.0  # beyond 1.2 m
    assert catch_probability(P, (0.0, 0.0), 0.0, 0.0, (0.5, 0.6)) == 0.0  # wider than 0.5 m
    assert catch_probability(P, (0.0, 0.0), 0.0, 0.0, (-0.1, 0.0)) == 0.0  # behind
    # catching to the side: direction 90 deg turns the rectangle to +y
    assert catch_probability(P, (0.0, 0.0), 0.0, 90.0, (0.0, 1.0)) == 1.0
    assert catch_probability(P, (0.0, 0.0), 0.0, 120.0, (0.0, 1.0)) == 1.0  # clipped to max_catch_angle 90
    # stretch 1.2: l_max = 1.44, l_min = 0.96; at x = 1.2 the chance is 1 - (1.2 - 0.96) / 0.48 = 0.5
    assert catch_probability(P, (0.0, 0.0), 0.0, 0.0, (1.2, 0.0), stretch=1.2) == pytest.approx(0.5)
    assert catch_probability(P, (0.0, 0.0), 0.0, 0.0, (0.9, 0.0), stretch=1.2) == 1.0
    assert catch_probability(P, (0.0, 0.0), 0.0, 0.0, (1.45, 0.0), stretch=1.2) == 0.0


class _Catch(DecisionHook):
    """The left goalie (object 1) tries to catch toward ``direction`` every cycle; nobody else acts."""

    def __init__(self, ball, direction=0.0):
        self.ball, self.direction = ball, direction

    def reset(self, match):
        """The goalie at (-50, 0) facing +x, the ball where asked, at rest, play_on."""
        f = match.field
        f.pos[1], f.body[1] = (-50.0, 0.0), 0.0
        f.pos[0], f.vel[0] = self.ball, (0.0, 0.0)
        match.referee.play_mode, match.referee.restart_side = "play_on", None

    def decide(self, match, decide_fn, sign, body, kind, power, direction):
        """Only the catch."""
        from ss2d_env.core.commands import CATCH, NONE

        kind[:] = NONE
        kind[0, 0], direction[0, 0] = CATCH, self.direction


def test_a_caught_ball_moves_the_goalie_to_it_and_gives_the_free_kick():
    m = Match({"max_cycles": 20, "player_types": "default", "communication": False}, seed=0,
              decision_hook=_Catch((-49.0, 0.3)))
    m.step()
    assert m.referee.play_mode == "free_kick_l" and m.referee.goalie_free_kick
    rel = np.array([-49.0, 0.3]) - np.array([-50.0, 0.0])
    d = float(np.hypot(*rel))
    # the goalie stepped to 0.085 + 0.3 from where the ball was, facing it, and stopped (before the move)
    expect = np.array([-50.0, 0.0]) + rel * (d - 0.385) / d
    np.testing.assert_allclose(m.field.pos[1], expect, atol=1e-9)
    assert m.field.body[1] == pytest.approx(np.arctan2(0.3, 1.0))


def test_a_catch_outside_the_area_does_nothing_and_the_ban_waits_five_cycles():
    m = Match({"max_cycles": 20, "player_types": "default", "communication": False}, seed=0,
              decision_hook=_Catch((-48.0, 0.0)))  # 2 m ahead: beyond the 1.2 m area
    m.step()
    assert m.referee.play_mode == "play_on" and m.catch_ban[1] == P.catch_ban_cycle - 1
    np.testing.assert_allclose(m.field.pos[0], (-48.0, 0.0), atol=1e-9)
