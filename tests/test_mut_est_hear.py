"""Known answers for helios' hearing (librcsc's updateByHear, as estimators/helios.py states the rules).

Observer left_9 at the origin; every expected position and error is worked out by hand from the
rules in the module docstring. Frames: global, metres, metres/cycle. Reach per cycle of pos_count:
players 1.05 m (player_speed_max), the ball 0.9 m (ball_speed_max * 0.3); visible_distance 3 m.
"""

from __future__ import annotations

import numpy as np
import pytest

from estimators.base import COUNT_MAX
from estimators.helios import Helios
from ss2d_env.core.params import ServerParams

from .test_mut_est import obs

P = ServerParams()


def heard(o, pos, vel=None, sender=None, pass_=False, with_vel=True, with_from=True):
    """``o`` with heard positions ``{object: (x, y)}``, velocities and speakers added."""
    o.heard_pos = np.full((23, 2), np.nan)
    for j, xy in pos.items():
        o.heard_pos[j] = xy
    if with_vel:
        o.heard_vel = np.full((23, 2), np.nan)
        for j, xy in (vel or {}).items():
            o.heard_vel[j] = xy
    o.heard_count = np.full(23, COUNT_MAX)
    if with_from:
        o.heard_from = np.full(23, -1)
        for j, s in (sender or {}).items():
            o.heard_from[j] = s
    o.heard_pass = pass_
    return o


def _est():
    est = Helios()
    est.reset(params=P)
    return est


# ---------------------------------------------------------------- players
def test_unknown_player_is_created_where_heard():
    est = _est()
    est.update(heard(obs(5), {14: (10.0, 5.0)}))
    w = est.predict()
    assert w.pos[14].tolist() == [10.0, 5.0] and w.vel[14].tolist() == [0.0, 0.0]
    assert w.error[14] == pytest.approx(1.05)  # pos_count 1 after a heard replacement
    est.update(obs(6))  # not heard again: it stays, the count grows
    w = est.predict()
    assert w.pos[14].tolist() == [10.0, 5.0] and w.error[14] == pytest.approx(2 * 1.05)


def test_heard_player_within_20_m_needs_a_sighting_two_cycles_old():
    est = _est()
    est.update(obs(10, seen=[14], pos={14: (10.0, 0.0)}, pos_count={14: 0}))
    est.update(heard(obs(11, pos={14: (10.0, 0.0)}, pos_count={14: 1}), {14: (12.0, 0.0)}))
    assert est.predict().pos[14].tolist() == [10.0, 0.0]  # seen 1 cycle ago, 10 m away: kept
    est.update(heard(obs(12, pos={14: (10.0, 0.0)}, pos_count={14: 2}), {14: (12.0, 0.0)}))
    w = est.predict()
    assert w.pos[14].tolist() == [12.0, 0.0] and w.error[14] == pytest.approx(1.05)


@pytest.mark.parametrize("x, replaced", [(20.0, False), (20.5, True)])
def test_heard_player_beyond_20_m_after_one_cycle(x, replaced):
    est = _est()
    est.update(obs(10, seen=[14], pos={14: (x, 0.0)}, pos_count={14: 0}))
    est.update(heard(obs(11, pos={14: (x, 0.0)}, pos_count={14: 1}), {14: (x + 2.0, 0.0)}))
    assert est.predict().pos[14][0] == (x + 2.0 if replaced else x)


def test_heard_player_distance_is_from_the_observer():
    # observer at (15, 0): a player at (30, 0) is 15 m away, not 30 m: kept one cycle after a sighting
    est = _est()
    est.update(obs(10, seen=[14], pos={14: (30.0, 0.0)}, pos_count={14: 0}, me_pos=(15.0, 0.0)))
    est.update(heard(obs(11, pos={14: (30.0, 0.0)}, pos_count={14: 1}, me_pos=(15.0, 0.0)), {14: (33.0, 0.0)}))
    assert est.predict().pos[14][0] == 30.0


def test_heard_player_seen_this_cycle_keeps_the_sighting():
    est = _est()
    est.update(obs(10, seen=[14], pos={14: (30.0, 0.0)}, pos_count={14: 0}))
    est.update(heard(obs(11, seen=[14], pos={14: (31.0, 0.0)}, pos_count={14: 0}), {14: (40.0, 0.0)}))
    w = est.predict()
    assert w.pos[14].tolist() == [31.0, 0.0] and w.error[14] == 0.0


def test_heard_player_keeps_its_velocity():
    est = _est()
    est.update(obs(10, seen=[14], pos={14: (30.0, 0.0)}, vel={14: (0.5, 0.0)}, pos_count={14: 0},
                   vel_count={14: 0}))
    est.update(heard(obs(11, pos={14: (30.0, 0.0)}, pos_count={14: 1}), {14: (40.0, 0.0)}))
    w = est.predict()
    assert w.pos[14].tolist() == [40.0, 0.0] and w.vel[14].tolist() == [0.5, 0.0]
    est.update(obs(12, pos={14: (30.0, 0.0)}, pos_count={14: 2}))
    assert est.predict().pos[14][0] == pytest.approx(40.5)


def test_heard_player_clears_the_erased_flag_and_restarts_the_count():
    est = _est()
    est.update(obs(1, seen=[14], pos={14: (10.0, 0.0)}, pos_count={14: 0}))
    for c in (9, 10):  # two sees with it in the cone: erased
        est.update(obs(c - 7, pos={14: (10.0, 0.0)}, pos_count={14: c}, saw=True))
    assert est.predict().error[14] == 50.0
    est.update(heard(obs(4, pos={14: (10.0, 0.0)}, pos_count={14: 11}), {14: (11.0, 0.0)}))
    w = est.predict()
    assert w.pos[14].tolist() == [11.0, 0.0] and w.error[14] == pytest.approx(1.05)
    # the ghost count was cleared too: one more see in the cone does not erase it again
    est.update(obs(5, pos={14: (10.0, 0.0)}, pos_count={14: 12}, saw=True))
    assert est.predict().error[14] == pytest.approx(2 * 1.05)


def test_heard_ghost_count_cleared_even_without_a_replacement():
    est = _est()
    est.update(obs(1, seen=[14], pos={14: (10.0, 0.0)}, pos_count={14: 0}))
    # cycle 2: in the cone but not seen (ghost 1), and heard 1 cycle after the sighting, 10 m away:
    # the position is kept, the ghost count cleared
    est.update(heard(obs(2, pos={14: (10.0, 0.0)}, pos_count={14: 9}, saw=True), {14: (10.2, 0.0)}))
    assert est.predict().pos[14].tolist() == [10.0, 0.0]
    est.update(obs(3, pos={14: (10.0, 0.0)}, pos_count={14: 10}, saw=True))
    assert est.predict().error[14] == pytest.approx(10 * 1.05)  # ghost 1 again, not 2: not erased


def test_heard_count_caps_the_forget_rule():
    est = _est()
    est.update(obs(1, seen=[14], pos={14: (10.0, 0.0)}, pos_count={14: 0}))
    est.update(heard(obs(38, pos={14: (10.0, 0.0)}, pos_count={14: 37}), {14: (12.0, 0.0)}))
    est.update(obs(40, pos={14: (10.0, 0.0)}, pos_count={14: 39}))
    # heard at 38: pos_count 3 at cycle 40, not 39: not forgotten
    assert est.predict().error[14] == pytest.approx(3 * 1.05)


def test_own_slot_is_never_replaced_by_hearing():
    est = _est()
    est.update(heard(obs(5, me_pos=(1.0, 2.0)), {9: (30.0, 30.0)}))
    w = est.predict()
    assert w.pos[9].tolist() == [1.0, 2.0] and w.error[9] == 0.0


# ---------------------------------------------------------------- the ball
def test_unknown_ball_is_created_where_heard():
    est = _est()
    est.update(heard(obs(5), {0: (10.0, 5.0)}))
    w = est.predict()
    assert w.pos[0].tolist() == [10.0, 5.0] and w.vel[0].tolist() == [0.0, 0.0]
    assert w.error[0] == pytest.approx(0.9)
    est = _est()
    est.update(heard(obs(5), {0: (10.0, 5.0)}, vel={0: (1.0, 0.5)}))
    assert est.predict().vel[0].tolist() == [1.0, 0.5]
    est.update(obs(6))
    w = est.predict()
    np.testing.assert_allclose(w.pos[0], (11.0, 5.5), rtol=1e-12)
    np.testing.assert_allclose(w.vel[0], (0.94, 0.47), rtol=1e-12)


def test_unknown_ball_without_heard_velocity_arrays():
    est = _est()
    est.update(heard(obs(5), {0: (10.0, 5.0)}, with_vel=False, with_from=False))
    assert est.predict().pos[0].tolist() == [10.0, 5.0] and est.predict().vel[0].tolist() == [0.0, 0.0]


def _ball_seen(sender_at=None, sender=5):
    """Ball seen at (10, 0) at cycle 10 (no velocity), and left_5 at ``sender_at`` the same see."""
    est = _est()
    pos, pc = {0: (10.0, 0.0)}, {0: 0}
    if sender_at is not None:
        pos[sender], pc[sender] = sender_at, 0
    est.update(obs(10, seen=list(pos), pos=pos, pos_count=pc))
    return est


def _hear_ball(est, cycle, hp, sender=5, vel=None, pass_=False, seen=False, ball_vel_count=None):
    k = cycle - 10
    pos = {0: (10.0, 0.0), 5: (0.0, 0.0), 14: (0.0, 0.0)}
    o = obs(cycle, seen=[0] if seen else [], pos=pos, vel={0: (0.3, 0.0)} if ball_vel_count == 0 else None,
            pos_count={0: 0 if seen else k, 5: k, 14: k}, vel_count={0: ball_vel_count} if seen else None)
    est.update(heard(o, {0: hp}, vel={0: vel} if vel else None, sender={0: sender}, pass_=pass_))
    return est.predict()


def test_ball_pos_count_2_sender_nearer_than_the_listener():
    # sender left_5 at (12, 0): 2 m from the ball, listener 10 m: 2 < 0.95 * 10 -> replaced
    w = _hear_ball(_ball_seen((12.0, 0.0)), 12, (10.5, 0.0))
    assert w.pos[0].tolist() == [10.5, 0.0] and w.error[0] == pytest.approx(0.9)


def test_ball_pos_count_2_far_sender_small_difference_is_kept():
    # sender at (25, 0): 15 m from the ball; diff 0.5 < 0.05 * 15 + 1; 15 > 9.5: kept
    w = _hear_ball(_ball_seen((25.0, 0.0)), 12, (10.5, 0.0))
    assert w.pos[0].tolist() == [10.0, 0.0] and w.error[0] == pytest.approx(2 * 0.9)


def test_ball_pos_count_2_large_difference_is_taken():
    # sender at (25, 0): diff 3 > 0.05 * 15 + 1 = 1.75 -> replaced
    w = _hear_ball(_ball_seen((25.0, 0.0)), 12, (13.0, 0.0))
    assert w.pos[0].tolist() == [13.0, 0.0]
    # diff 1.7 < 1.75: kept
    w = _hear_ball(_ball_seen((25.0, 0.0)), 12, (11.7, 0.0))
    assert w.pos[0].tolist() == [10.0, 0.0]


def test_ball_unknown_sender_counts_as_316_m_away():
    # right_3 never seen: sender-to-ball sqrt(1e5) = 316.2 m; diff 15 < 0.05 * 316.2 + 1 = 16.8: kept
    w = _hear_ball(_ball_seen(), 12, (25.0, 0.0), sender=14)
    assert w.pos[0].tolist() == [10.0, 0.0]
    w = _hear_ball(_ball_seen(), 12, (27.0, 0.0), sender=14)  # diff 17 > 16.8: taken
    assert w.pos[0].tolist() == [27.0, 0.0]
    w = _hear_ball(_ball_seen(), 12, (25.0, 0.0), sender=-1)  # no speaker: the same
    assert w.pos[0].tolist() == [10.0, 0.0]


def test_ball_pos_count_5_always_takes_the_heard_position():
    w = _hear_ball(_ball_seen((25.0, 0.0)), 15, (10.5, 0.0), vel=(0.2, 0.1))
    assert w.pos[0].tolist() == [10.5, 0.0] and w.vel[0].tolist() == [0.2, 0.1]
    w = _hear_ball(_ball_seen((25.0, 0.0)), 14, (10.5, 0.0))  # pos_count 4, same geometry: kept
    assert w.pos[0].tolist() == [10.0, 0.0]


@pytest.mark.parametrize("sender_x, replaced", [(10.5, True), (12.0, False)])
def test_ball_pos_count_1_far_ball_near_sender(sender_x, replaced):
    # ball 10 m away (> visible_distance 3), sender 0.5 m from it (< 3 - 1): taken; 2 m: not
    w = _hear_ball(_ball_seen((sender_x, 0.0)), 11, (10.4, 0.0))
    assert w.pos[0][0] == (10.4 if replaced else 10.0)


def test_ball_near_listener_pos_count_1_is_kept():
    # ball 2 m from the listener (within visible_distance): the third rule does not apply
    est = _est()
    est.update(obs(10, seen=[0, 5], pos={0: (2.0, 0.0), 5: (2.5, 0.0)}, pos_count={0: 0, 5: 0}))
    o = obs(11, pos={0: (2.0, 0.0), 5: (2.5, 0.0)}, pos_count={0: 1, 5: 1})
    est.update(heard(o, {0: (2.2, 0.0)}, sender={0: 5}))
    assert est.predict().pos[0].tolist() == [2.0, 0.0]


def test_ball_seen_this_cycle_is_not_replaced_without_a_pass():
    w = _hear_ball(_ball_seen((10.5, 0.0)), 11, (10.4, 0.0), seen=True, ball_vel_count=1)
    assert w.pos[0].tolist() == [10.0, 0.0] and w.error[0] == 0.0


def test_ball_pass_takes_position_and_velocity():
    w = _hear_ball(_ball_seen((25.0, 0.0)), 11, (11.0, 0.0), vel=(1.0, 0.5), pass_=True)
    assert w.pos[0].tolist() == [11.0, 0.0] and w.vel[0].tolist() == [1.0, 0.5]
    assert w.error[0] == pytest.approx(0.9)


def test_ball_pass_without_velocity_is_an_ordinary_heard_ball():
    w = _hear_ball(_ball_seen((25.0, 0.0)), 11, (11.0, 0.0), pass_=True)
    assert w.pos[0].tolist() == [10.0, 0.0]  # pos_count 1, sender 14 m from the ball: kept


def test_ball_pass_while_seen_takes_the_velocity_only():
    w = _hear_ball(_ball_seen((25.0, 0.0)), 11, (11.0, 0.0), vel=(1.0, 0.5), pass_=True, seen=True,
                   ball_vel_count=1)
    assert w.pos[0].tolist() == [10.0, 0.0] and w.vel[0].tolist() == [1.0, 0.5]
    assert w.error[0] == 0.0


def test_ball_pass_with_a_seen_velocity_is_ignored():
    w = _hear_ball(_ball_seen((25.0, 0.0)), 11, (11.0, 0.0), vel=(1.0, 0.5), pass_=True, seen=True,
                   ball_vel_count=0)
    assert w.pos[0].tolist() == [10.0, 0.0] and w.vel[0].tolist() == [0.3, 0.0]


def test_ball_heard_count_restarts_after_a_replacement():
    est = _ball_seen((25.0, 0.0))
    _hear_ball(est, 15, (10.5, 0.0))  # pos_count 5: replaced, count 1
    pos = {0: (10.0, 0.0), 5: (25.0, 0.0)}
    est.update(obs(16, pos=pos, pos_count={0: 6, 5: 6}))
    assert est.predict().error[0] == pytest.approx(2 * 0.9)
    # heard again at cycle 17: its own count is 3 (>= 2), the sender 14.5 m away, diff 0.5: kept
    w = _hear_ball(est, 17, (11.0, 0.0))
    assert w.pos[0].tolist() == [10.5, 0.0] and w.error[0] == pytest.approx(3 * 0.9)


def test_ball_rule_three_edges():
    # sender 1.5 m from the ball (< 3 - 1): taken; ball exactly 3 m from the listener (not beyond 3): kept
    w = _hear_ball(_ball_seen((11.5, 0.0)), 11, (10.4, 0.0))
    assert w.pos[0][0] == 10.4
    est = _est()
    est.update(obs(10, seen=[0, 5], pos={0: (3.0, 0.0), 5: (3.5, 0.0)}, pos_count={0: 0, 5: 0}))
    est.update(heard(obs(11, pos={0: (3.0, 0.0), 5: (3.5, 0.0)}, pos_count={0: 1, 5: 1}), {0: (3.2, 0.0)},
                     sender={0: 5}))
    assert est.predict().pos[0].tolist() == [3.0, 0.0]


def test_ball_sender_as_far_as_the_listener_is_not_nearer():
    # sender 10 m from the ball, listener 10 m: 10 < 0.95 * 10 is false; diff 0.5 < 1.5: kept
    w = _hear_ball(_ball_seen((20.0, 0.0)), 12, (10.5, 0.0))
    assert w.pos[0].tolist() == [10.0, 0.0]


def test_ball_distances_from_an_observer_off_the_origin():
    # listener at (-10, 0): 20 m from the ball at (10, 0); sender at (25, 0) 15 m from it: 15 < 19 -> taken
    est = _est()
    est.update(obs(10, seen=[0, 5], pos={0: (10.0, 0.0), 5: (25.0, 0.0)}, pos_count={0: 0, 5: 0},
                   me_pos=(-10.0, 0.0)))
    est.update(heard(obs(12, pos={0: (10.0, 0.0), 5: (25.0, 0.0)}, pos_count={0: 2, 5: 2}, me_pos=(-10.0, 0.0)),
                     {0: (10.5, 0.0)}, sender={0: 5}))
    assert est.predict().pos[0].tolist() == [10.5, 0.0]


@pytest.mark.parametrize("sender, taken", [(1, True), (-1, False), (None, False)])
def test_ball_speaker_left_1_and_no_speaker(sender, taken):
    # left_1 at (12, 0), 2 m from the ball: as the speaker it is nearer than the listener (10 m);
    # with no speaker (-1, or no heard_from at all) the distance is 316 m: kept
    est = _est()
    est.update(obs(10, seen=[0, 1], pos={0: (10.0, 0.0), 1: (12.0, 0.0)}, pos_count={0: 0, 1: 0}))
    o = obs(12, pos={0: (10.0, 0.0), 1: (12.0, 0.0)}, pos_count={0: 2, 1: 2})
    est.update(heard(o, {0: (10.5, 0.0)}, sender={0: sender if sender else -1}, with_from=sender is not None))
    assert est.predict().pos[0][0] == (10.5 if taken else 10.0)


def test_ball_pass_restarts_the_ball_count():
    w = _hear_ball(_ball_seen((25.0, 0.0)), 13, (11.0, 0.0), vel=(1.0, 0.5), pass_=True)
    assert w.pos[0].tolist() == [11.0, 0.0] and w.error[0] == pytest.approx(0.9)  # pos_count 1, not 3


@pytest.mark.parametrize("case", ["unknown", "pass", "replaced"])
def test_hearing_the_ball_leaves_left_1_alone(case):
    # left_1 seen running (0.5, 0) at cycle 1, stopped after 5 unseen cycles; the ball's hearing must
    # not restart it
    est = _est()
    est.update(obs(1, seen=[1], pos={1: (-20.0, 0.0)}, vel={1: (0.5, 0.0)}, pos_count={1: 0}, vel_count={1: 0}))
    if case != "unknown":
        est.update(obs(2, seen=[0], pos={0: (10.0, 0.0), 1: (-20.0, 0.0)}, pos_count={0: 0, 1: 1}))
    for c in range(3, 9):
        est.update(obs(c, pos={0: (10.0, 0.0), 1: (-20.0, 0.0)}, pos_count={0: c - 2, 1: c - 1}))
    assert est.predict().pos[1][0] == pytest.approx(-17.5)  # 5 moves of 0.5
    o = obs(9, pos={0: (10.0, 0.0), 1: (-20.0, 0.0)}, pos_count={0: 7, 1: 8})
    est.update(heard(o, {0: (11.0, 0.0)}, vel={0: (1.0, 0.0)}, pass_=case == "pass"))
    assert est.predict().pos[0][0] == 11.0
    est.update(obs(10, pos={0: (10.0, 0.0), 1: (-20.0, 0.0)}, pos_count={0: 8, 1: 9}))
    assert est.predict().pos[1][0] == pytest.approx(-17.5)
