"""Known-answer tests for core/match.py (mutation-driven), a few cycles each.

A :class:`DecisionHook` replaces the scripted commands with chosen ones, and the noise rates are
set to 0 so every move can be worked out by hand with rcssserver's rules (dash = power *
dash_power_rate along the body, turn = moment / (1 + inertia * |v|), kick effective power,
stamina - |power| + stamina_inc_max, neck moment and angle clips).
"""

from __future__ import annotations

import numpy as np
import pytest

from ss2d_env.core.commands import CATCH, DASH, KICK, NONE, TURN
from ss2d_env.core.match import DecisionHook, Match, MatchConfig, object_names
from ss2d_env.core.params import ServerParams

QUIET = ServerParams(player_rand=0.0, ball_rand=0.0, kick_rand=0.0)


class Scripted(DecisionHook):
    """Every player idle except ``orders``: object index -> (kind, power, direction)."""

    def __init__(self, orders=None):
        self.orders = dict(orders or {})
        self.resets = 0
        self.senses = 0

    def reset(self, match):
        self.resets += 1

    def after_sense(self, match):
        self.senses += 1

    def decide(self, match, decide_fn, sign, body, kind, power, direction):
        kind[:] = NONE
        power[:] = 0.0
        direction[:] = 0.0
        for index, (k, pw, di) in self.orders.items():
            s, j = divmod(index - 1, 11)
            kind[s, j], power[s, j], direction[s, j] = k, pw, di


def _match(orders=None, **config):
    hook = Scripted(orders)
    config.setdefault("params", QUIET)
    config.setdefault("player_types", "default")  # the known answers are worked out for type 0
    return Match(MatchConfig(**config), seed=3, decision_hook=hook), hook


def _no_neck():
    return np.zeros(23)  # turn_neck 0 for everyone (no scripted neck moves)


# ---------------------------------------------------------------- config
@pytest.mark.parametrize("kw, msg", [
    ({"left_team": "nope"}, r"^MatchConfig\.left_team: unknown style 'nope'; known possession, pressing, counter "
                            r"or style:PATH$"),
    ({"right_team": "nope"}, r"^MatchConfig\.right_team: unknown style 'nope'; known possession, pressing, counter "
                             r"or style:PATH$"),
    ({"sensor_mode": "exact"}, r"^MatchConfig\.sensor_mode must be one of \('quantize', 'gaussian'\), got 'exact'$"),
    ({"team_names": ("A",)}, r"^MatchConfig\.team_names must be two non-empty strings$"),
    ({"team_names": ("A", "")}, r"^MatchConfig\.team_names must be two non-empty strings$"),
    ({"team_names": ("A", 3)}, r"^MatchConfig\.team_names must be two non-empty strings$"),
    ({"self_localization": True}, r"^MatchConfig\.self_localization needs landmarks=True"),
    ({"max_cycles": 0}, r"^MatchConfig\.max_cycles must be a positive int or None, got 0$"),
    ({"max_cycles": 2.5}, r"^MatchConfig\.max_cycles must be a positive int or None, got 2\.5$"),
])
def test_match_config_errors_name_the_field(kw, msg):
    with pytest.raises(ValueError, match=msg):
        MatchConfig(**kw)


def test_match_config_accepts_mappings_and_edges():
    c = MatchConfig(params={"ball_decay": 0.9}, max_cycles=1, landmarks=True, self_localization=True)
    assert isinstance(c.params, ServerParams) and c.params.ball_decay == 0.9
    c = MatchConfig.coerce({"params": {"ball_rand": 0.0}, "team_names": ["X", "Y"]}, max_cycles=5)
    assert c.params.ball_rand == 0.0 and c.team_names == ("X", "Y") and c.max_cycles == 5
    assert MatchConfig(sensor_mode="gaussian").sensor_mode == "gaussian"


def test_object_names():
    names = object_names()
    assert len(names) == 23 and names[0] == "ball"
    assert names[1] == "left_1" and names[11] == "left_11" and names[12] == "right_1" and names[22] == "right_11"


# ---------------------------------------------------------------- kick-off and lifecycle
def test_kick_off_state_and_hook_calls():
    m, hook = _match()
    f = m.field
    assert m.cycle == 0 and not m.done and m.end_cycle == 6000
    assert m.referee.play_mode == "kick_off_l" and m.referee.restart_side == 0
    np.testing.assert_array_equal(f.pos[0], (0.0, 0.0))
    np.testing.assert_array_equal(f.pos[10], (-0.5, 0.0))  # left_10 next to the ball
    assert (f.pos[1:12, 0] <= 0.0).all() and (f.pos[12:, 0] >= 0.0).all()
    assert (f.body[1:12] == 0.0).all() and np.allclose(f.body[12:], np.pi)
    assert not f.vel.any()
    assert (hook.resets, hook.senses) == (1, 1)
    m.step()
    m.step()
    assert (hook.resets, hook.senses) == (1, 3)
    m.reset(seed=4)
    assert (hook.resets, hook.senses) == (2, 4) and m.cycle == 0


def test_max_cycles_ends_the_match_in_time_over():
    m, _ = _match(max_cycles=3)
    assert m.end_cycle == 3
    for _ in range(3):
        assert not m.done
        m.step()
    assert m.done and m.cycle == 3 and m.referee.play_mode == "time_over"
    with pytest.raises(RuntimeError, match=r"^the match is over; call reset\(\)$"):
        m.step()


@pytest.mark.parametrize("halves, mode", [(2, "kick_off_r"), (1, "kick_off_l")])
def test_second_half_kick_off_to_the_right(halves, mode):
    # half_time 1 s = 10 cycles; idle players: only the half-time whistle changes the mode
    m, _ = _match(params=QUIET.replace(half_time=1, nr_normal_halfs=halves), max_cycles=12)
    for _ in range(10):
        m.step()
    assert m.cycle == 10 and m.referee.play_mode == mode
    if halves == 2:
        np.testing.assert_array_equal(m.field.pos[21], (0.5, 0.0))  # right_10 next to the ball


def test_a_goal_gives_the_kick_off_to_the_other_side():
    m, _ = _match()
    m.referee.restart("play_on", None)
    m.referee.play_mode = "play_on"
    m.field.place(0, 51.0, 1.0, vel=(2.0, 0.0))  # into the right goal at x = 53
    m.step(neck=_no_neck())
    assert m.referee.score == [1, 0] and m.referee.play_mode == "kick_off_r"
    np.testing.assert_array_equal(m.field.pos[0], (0.0, 0.0))
    np.testing.assert_array_equal(m.field.pos[21], (0.5, 0.0))
    assert m.true_state()["score"] == (1, 0)


# ---------------------------------------------------------------- commands by hand
def test_dash_turn_and_stamina_by_hand():
    m, _ = _match({1: (DASH, 100.0, 0.0), 12: (DASH, 50.0, 0.0), 2: (TURN, 90.0, 0.0), 13: (TURN, -60.0, 0.0)})
    f = m.field
    p1, p12 = f.pos[1].copy(), f.pos[12].copy()
    m.step(neck=_no_neck())
    # left_1 faces +x: accel 100 * 0.006 = 0.6; vel after decay 0.24; right_1 faces -x: 50 * 0.006 = 0.3
    np.testing.assert_allclose(f.pos[1], p1 + (0.6, 0.0), atol=1e-9)
    np.testing.assert_allclose(f.vel[1], (0.24, 0.0), atol=1e-12)
    np.testing.assert_allclose(f.pos[12], p12 + (-0.3, 0.0), atol=1e-9)
    # stamina: 8000 - 100 + 45 capped at 8000 = 7945; 8000 - 50 + 45 = 7995; idle players stay at 8000
    assert f.stamina[1] == 7945.0 and f.stamina[12] == 7995.0 and f.stamina[5] == 8000.0
    # turns at rest: left_2 0 -> 90 deg; right_2 180 - 60 = 120 deg
    assert f.body[2] == pytest.approx(np.pi / 2)
    assert f.body[13] == pytest.approx(np.deg2rad(120.0))
    sb = m.sense_body(1)
    assert sb["counters"]["dash"] == 1 and sb["counters"]["turn"] == 0 and sb["speed"] == (0.24, 0)
    assert sb["stamina"][0] == 7945.0
    assert m.sense_body(2)["counters"]["turn"] == 1 and m.sense_body(13)["counters"]["turn"] == 1
    m.step(neck=_no_neck())
    # second dash at speed 0.24: v = 0.24 + 0.6 = 0.84 -> pos + 0.84; stamina 7945 - 100 + 45 = 7890
    np.testing.assert_allclose(f.pos[1], p1 + (0.6 + 0.84, 0.0), atol=1e-9)
    assert f.stamina[1] == 7890.0 and m.sense_body(1)["counters"]["dash"] == 2


def test_turn_slows_with_speed():
    m, _ = _match({2: (TURN, 90.0, 0.0)})
    m.field.vel[2] = (0.2, 0.0)  # |v| = 0.2: 90 / (1 + 5 * 0.2) = 45 deg
    m.step(neck=_no_neck())
    assert m.field.body[2] == pytest.approx(np.pi / 4)


def test_kick_off_kick_by_hand_starts_play():
    m, _ = _match({10: (KICK, 100.0, 0.0)})
    m.step(neck=_no_neck())
    # left_10 at (-0.5, 0) facing +x, ball at the origin: gap 0.5 - 0.385 = 0.115, dir_diff 0
    eff = 100 * 0.027 * (1.0 - 0.25 * 0.115 / 0.7)
    np.testing.assert_allclose(m.field.pos[0], (eff, 0.0), atol=1e-9)
    np.testing.assert_allclose(m.field.vel[0], (eff * 0.94, 0.0), atol=1e-12)
    assert m.referee.play_mode == "play_on" and m.referee.last_touch == 0
    assert m.sense_body(10)["counters"]["kick"] == 1


def test_kick_out_of_reach_does_nothing():
    m, _ = _match({9: (KICK, 100.0, 0.0)})  # left_9 is 22 m from the ball
    m.step(neck=_no_neck())
    np.testing.assert_array_equal(m.field.pos[0], (0.0, 0.0))
    assert m.referee.play_mode == "kick_off_l"
    assert m.sense_body(9)["counters"]["kick"] == 1  # the command is counted even if it fails


@pytest.mark.parametrize("dist, caught", [(1.19, True), (1.25, False)])
def test_goalie_catch_within_reach(dist, caught):
    m, _ = _match({1: (CATCH, 0.0, 0.0)})
    m.referee.play_mode, m.referee.restart_side = "play_on", None
    m.field.place(0, -45.0 + dist, 0.0)  # goalie left_1 at (-45, 0) facing +x: the area is 1.2 m ahead
    m.step(neck=_no_neck())
    if caught:
        assert m.referee.play_mode == "free_kick_l" and m.referee.restart_side == 0
        # the goalie stepped to 0.385 m behind the ball and holds it there: the ball where it was
        np.testing.assert_allclose(m.field.pos[0], (-45.0 + dist, 0.0), atol=1e-9)
    else:
        assert m.referee.play_mode == "play_on"
        np.testing.assert_allclose(m.field.pos[0], (-45.0 + dist, 0.0))
    assert m.sense_body(1)["counters"]["catch"] == 1


# ---------------------------------------------------------------- neck, view, focus
def test_neck_moments_are_clipped_then_the_angle():
    m, _ = _match()
    neck = np.full(23, np.nan)
    neck[3], neck[4], neck[5], neck[6] = 30.0, 200.0, -200.0, 0.0
    m.step(neck=neck)
    f = m.field
    assert f.neck[3] == pytest.approx(np.deg2rad(30.0))
    assert f.neck[4] == pytest.approx(np.pi / 2) and f.neck[5] == pytest.approx(-np.pi / 2)
    assert f.neck[6] == 0.0 and f.neck[0] == 0.0
    assert m.sense_body(3)["counters"]["turn_neck"] == 1 and m.sense_body(6)["counters"]["turn_neck"] == 0
    neck[:] = np.nan
    neck[3] = 80.0  # 30 + 80 = 110 -> 90
    m.step(neck=neck)
    assert f.neck[3] == pytest.approx(np.pi / 2) and m.sense_body(3)["head_angle"] == 90


def test_view_requests_and_change_view_counter():
    m, _ = _match()
    view = np.full(23, -1)
    view[5], view[6] = 2, 1  # 6 asks for the width it has (normal)
    m.step(view=view, neck=_no_neck())
    assert m.view_width[5] == 2 and m.view_width[6] == 1 and m.view_width[0] == 1
    assert m.sense_body(5)["counters"]["change_view"] == 1 and m.sense_body(6)["counters"]["change_view"] == 0
    assert m.sense_body(5)["view_mode"] == ("high", "wide")
    assert m.true_state()["view_width"][5] == 2


def test_focus_is_clamped_to_40_m_and_the_half_cone():
    m, _ = _match()
    focus = np.full((23, 2), np.nan)
    focus[5] = (50.0, 10.0)  # normal view: half cone 60 deg
    focus[6] = (-3.0, 100.0)  # -> (0, 60 deg)
    focus[7] = (5.0, 50.0)  # with a narrow view asked in the same cycle: half cone 30 deg
    view = np.full(23, -1)
    view[7] = 0
    m.step(view=view, neck=_no_neck(), focus=focus)
    assert m.focus_dist[5] == 40.0 and m.focus_dir[5] == pytest.approx(np.deg2rad(10.0))
    assert m.focus_dist[6] == 0.0 and m.focus_dir[6] == pytest.approx(np.deg2rad(60.0))
    assert m.focus_dist[7] == 5.0 and m.focus_dir[7] == pytest.approx(np.deg2rad(30.0))
    assert m.focus_dist[8] == 0.0 and m.focus_dir[8] == 0.0  # NaN rows keep the focus
    assert m.sense_body(5)["focus_point"] == (40.0, 10) or m.sense_body(5)["focus_point"] == (40.0, 9)
    # a later narrow view re-clamps the focus direction of 5 (10 deg stays) and of 6 (60 -> 30 deg)
    view[:] = -1
    view[5], view[6] = 0, 0
    m.step(view=view, neck=_no_neck())
    assert m.focus_dir[5] == pytest.approx(np.deg2rad(10.0)) and m.focus_dir[6] == pytest.approx(np.deg2rad(30.0))


# ---------------------------------------------------------------- senses and views of the state
def test_normal_view_sees_every_second_cycle():
    m, _ = _match()
    seen = np.zeros(23, dtype=int)
    normal = np.ones(23, dtype=int)  # keep every width normal (period 2)
    for _ in range(6):
        m.step(view=normal, neck=_no_neck())
        assert not m.saw[0]
        np.testing.assert_array_equal(m.last_see_cycle[m.saw], m.cycle)
        if m.cycle >= 2:
            assert (m.last_see_cycle[1:] >= m.cycle - 1).all()
        seen += m.saw
    assert (seen[1:] == 3).all() and seen[0] == 0


def test_true_state_is_a_copy():
    m, _ = _match()
    s = m.true_state()
    assert set(s) == {"cycle", "pos", "vel", "body", "neck", "view_width", "play_mode", "score", "stamina",
                      "effort", "player_type_ids"}
    assert s["player_type_ids"][0] == -1 and (s["player_type_ids"][1:] == 0).all()  # player_types "default"
    assert (s["stamina"][1:] == 8000.0).all() and (s["effort"][1:] == 1.0).all()
    assert s["cycle"] == 0 and s["play_mode"] == "kick_off_l" and s["score"] == (0, 0)
    s["pos"][:] = 99.0
    s["view_width"][:] = 0
    assert m.field.pos[0, 0] == 0.0 and m.view_width[1] == 1


def test_collision_shows_in_sense_body():
    m, _ = _match({1: (DASH, 100.0, 0.0)})
    m.field.place(2, -44.0, 0.0)  # left_1 at (-45, 0) dashes 0.6 m into it: 0.4 m apart < 0.6
    m.step(neck=_no_neck())
    assert m.sense_body(1)["collision"] == "player" and m.sense_body(3)["collision"] == "none"


def test_self_localization_estimates_the_observers_positions():
    m, _ = _match(landmarks=True, self_localization=True)
    m.step(neck=_no_neck())
    m.step(neck=_no_neck())
    ok = ~np.isnan(m.self_estimate[:, 0])
    assert ok[1:].sum() >= 15 and not ok[0]
    err = np.hypot(*(m.self_estimate[ok] - m.field.pos[ok]).T)
    assert err.max() < 1.5


# ---------------------------------------------------------------- set plays with the scripted teams
def _kicks(m):
    return m.command_counts[:, 0]  # sense_body counter "kick" per object


def test_kick_off_is_taken_by_the_nearest_forward_after_the_wait():
    from ss2d_env.core.referee import SET_PLAY_WAIT

    m = Match(MatchConfig(max_cycles=120), seed=5)
    wait = SET_PLAY_WAIT["kick_off"]
    for _ in range(wait):  # decided with mode_cycles 0..wait-1: nobody may kick yet
        m.step()
    assert not _kicks(m).any() and m.referee.play_mode == "kick_off_l"
    while m.referee.play_mode == "kick_off_l":
        m.step()
    assert _kicks(m)[10] == 1 and _kicks(m).sum() == 1  # left_10, next to the ball, and only it


def test_free_kick_after_a_catch_is_taken_by_the_goalie():
    from ss2d_env.core.referee import SET_PLAY_WAIT

    m = Match(MatchConfig(max_cycles=120), seed=5)
    m.field.place(1, -45.0, 0.0)
    m.referee.goalie_catch(0, m.field.pos, m.field.vel, 1)  # ball 0.7 m ahead of left_1
    m.referee.clear_opponents(m.field.pos)
    wait = SET_PLAY_WAIT["free_kick"]
    for _ in range(wait):
        m.step()
    assert not _kicks(m).any() and m.referee.play_mode == "free_kick_l"
    for _ in range(10):
        m.step()
        if m.referee.play_mode != "free_kick_l":
            break
    assert m.referee.play_mode == "play_on"
    assert _kicks(m)[1] == 1 and _kicks(m).sum() == 1
