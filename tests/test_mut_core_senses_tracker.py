"""Known answers for ss2d_env/core/tracker.py (ESTIMATION_NOTES.md, librcsc's rules), both paths.

Every update test runs on the numpy reference and, where numba is present, the compiled kernel.
Hand values: the notes' distance-table rows and the gate
``player_speed_max * (1 + player_rand) * pos_count + 3 + 2 * dist_error`` with rcssserver's
defaults 1.05 m/cycle and 0.1.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ss2d_env.core import kernels
from ss2d_env.core.constants import COUNT_MAX
from ss2d_env.core.params import ServerParams
from ss2d_env.core.see_message import SeeBatch
from ss2d_env.core.sensor import CLOSE, SEEN, Sightings
from ss2d_env.core.tracker import Tracker, unquantize_distance

PATHS = [False] + ([True] if kernels.AVAILABLE else [])
GATE_SPEED = 1.05 * (1 + 0.1)  # [m/cycle]


@pytest.fixture(params=PATHS, ids=lambda c: "compiled" if c else "numpy")
def path(request, monkeypatch):
    monkeypatch.setattr(kernels, "AVAILABLE", request.param)
    return request.param


def blank(k=1):
    nan = np.full((k, 23), np.nan)
    return dict(kind=np.zeros((k, 23), np.int8), dist=nan.copy(), dir=nan.copy(), dist_chg=nan.copy(),
                dir_chg=nan.copy(), ident=np.zeros((k, 23), bool), chg=np.zeros((k, 23), bool),
                body_dir=nan.copy(), head_dir=nan.copy(), team=np.ones((k, 23), bool))


def see(a, j, dist, dirdeg, *, kind=SEEN, ident=True, chg=None, body=None, team=True, r=0):
    a["kind"][r, j] = kind
    a["dist"][r, j] = dist
    a["dir"][r, j] = dirdeg
    a["ident"][r, j] = ident
    a["team"][r, j] = team
    if chg is not None:
        a["chg"][r, j] = True
        a["dist_chg"][r, j], a["dir_chg"][r, j] = chg
    if body is not None:
        a["body_dir"][r, j] = body


def batch(a, observers=(1,)):
    return SeeBatch(None, Sightings(**a), None, np.asarray(observers, np.int64))


def tracker(observers=(1,), association="sequential"):
    return Tracker(ServerParams(), np.asarray(observers), association=association)


def test_defaults_are_the_ones_the_gate_is_worked_out_with():
    p = ServerParams()
    assert (p.player_speed_max, p.player_rand, p.quantize_step) == (1.05, 0.1, 0.1)


# ------------------------------------------------------------------ the distance table
def test_unquantize_rows_of_the_notes():
    mid, half = unquantize_distance(np.array([10.0, 20.1, 30.0, 49.4]), 0.1)
    assert mid == pytest.approx([9.9867, 20.1106, 30.0016, 49.4642], abs=1e-4)
    assert half == pytest.approx([0.4989, 1.0047, 1.4988, 2.4712], abs=1e-4)


def test_unquantize_near_zero_starts_at_zero():
    # seen 0.0: min 0; max = exp((rint(ln 0.049999 / 0.1) + 0.49999) 0.1) = exp(-2.950001)
    hi = math.exp(-2.950001)
    mid, half = unquantize_distance(np.array([0.0, 0.05]), 0.1)
    assert mid[0] == pytest.approx(hi / 2, rel=1e-9) and half[0] == pytest.approx(hi / 2, rel=1e-9)
    assert mid[0] - half[0] == 0.0  # the interval starts at 0 exactly
    assert mid[1] > mid[0]
    # landmark step: seen 10.0 -> [exp(2.295), exp(2.3149999)]
    mid, half = unquantize_distance(10.0, 0.01)
    lo, hi = math.exp(2.295), math.exp(2.3149999)
    assert float(mid) == pytest.approx((lo + hi) / 2, rel=1e-12) and float(half) == pytest.approx((hi - lo) / 2)


# ------------------------------------------------------------------ bookkeeping
def test_bad_association_and_unknown_observer():
    with pytest.raises(ValueError, match="association"):
        tracker(association="nearest")
    t = tracker((1, 5))
    assert t.rows(np.array([5, 1])).tolist() == [1, 0]
    with pytest.raises(ValueError, match=r"observers: \[3\]$"):
        t.rows(np.array([1, 3]))  # only the untracked one is named


def test_initial_state_tick_and_cap():
    t = tracker((1, 12))
    assert t.pos.shape == (2, 23, 2) and t.counts.shape == (4, 2, 23)
    assert (t.counts == COUNT_MAX).all() and not t.known().any() and not t.seen.any()
    t.counts[:, 0, 5] = 7
    t.seen[0, 5] = True
    t.tick()
    assert (t.counts[:, 0, 5] == 8).all() and (t.counts[:, 0, 6] == COUNT_MAX).all() and not t.seen.any()
    assert t.pos_count[0, 5] == 8 and t.seen_pos_count[0, 5] == 8 and t.vel_count[0, 5] == 8
    assert t.body_count[0, 5] == 8
    assert t.known()[0].tolist() == [j == 5 for j in range(23)]


def test_set_self_fills_only_own_slots():
    t = tracker((1, 12))
    pos = np.arange(46, dtype=float).reshape(23, 2)
    vel = pos / 10
    body = np.arange(23) / 10
    t.set_self(pos, vel, body)
    assert t.pos[0, 1].tolist() == [2.0, 3.0] and t.pos[1, 12].tolist() == [24.0, 25.0]
    assert t.vel[1, 12].tolist() == [2.4, 2.5] and t.body[0, 1] == pytest.approx(0.1)
    assert (t.counts[:, 0, 1] == 0).all() and (t.counts[:, 1, 12] == 0).all()
    assert t.ident[0, 1] and t.ident[1, 12] and not t.ident[0, 12]
    assert (t.counts[:, 0, 12] == COUNT_MAX).all() and t.pos[0, 12].tolist() == [0.0, 0.0]


# ------------------------------------------------------------------ one see, by hand
def test_seen_ball_and_player_globalised(path):
    t = tracker()
    a = blank()
    see(a, 0, 10.0, 0)  # the ball: 9.9867 m straight ahead
    see(a, 3, 20.1, 90, chg=(0.5, 2.0), body=30.0)  # left_3 at 90 deg with changes and body
    face = np.array([math.radians(30.0)])
    own = np.array([[1.0, -2.0]])
    own_v = np.array([[0.1, 0.2]])
    t.tick()
    t.update(batch(a), own, own_v, face)
    g = math.radians(30.0)
    assert t.pos[0, 0] == pytest.approx([1 + 9.9867 * math.cos(g), -2 + 9.9867 * math.sin(g)], abs=1e-3)
    g3 = math.radians(120.0)
    assert t.pos[0, 3] == pytest.approx([1 + 20.1106 * math.cos(g3), -2 + 20.1106 * math.sin(g3)], abs=1e-3)
    assert t.dist_error[0, 0] == pytest.approx(0.4989, abs=1e-4)
    assert t.dist_error[0, 3] == pytest.approx(1.0047, abs=1e-4)
    # librcsc: vel = rotate((dist_chg, rad(dir_chg) * dist), global dir) + own velocity
    vr, vt = 0.5, math.radians(2.0) * 20.1106
    want = [vr * math.cos(g3) - vt * math.sin(g3) + 0.1, vr * math.sin(g3) + vt * math.cos(g3) + 0.2]
    assert t.vel[0, 3] == pytest.approx(want, abs=1e-4)
    assert t.body[0, 3] == pytest.approx(math.radians(60.0))
    assert t.counts[:, 0, 3].tolist() == [0, 0, 0, 0]
    assert t.counts[:, 0, 0].tolist() == [0, 0, COUNT_MAX, COUNT_MAX]  # no changes, no body for the ball
    assert t.seen[0].tolist() == [j in (0, 3) for j in range(23)]
    assert t.ident[0, 0] and t.ident[0, 3]
    assert t.vel[0, 0].tolist() == [0.0, 0.0]


def test_close_ball_is_still_the_ball(path):
    t = tracker()
    a = blank()
    see(a, 0, 1.5, 170, kind=CLOSE, ident=False)
    t.tick()
    t.update(batch(a), np.zeros((1, 2)), np.zeros((1, 2)), np.zeros(1))
    assert t.seen[0, 0] and t.ident[0, 0] and t.pos_count[0, 0] == 0
    assert t.pos[0, 0, 0] < 0  # behind
    _, slot, anon = t.last_assignment
    assert slot[0, 0] == 0 and not anon[0].any()  # the ball is never an anonymous sighting


def _remember(t, slot, xy, count, r=0, dist_error=0.0):
    t.pos[r, slot] = xy
    t.counts[0:2, r, slot] = count
    t.dist_error[r, slot] = dist_error


@pytest.mark.parametrize("association", ["sequential", "global"])
def test_numberless_sighting_gate_by_hand(path, association):
    # right_2 (slot 13) last seen 3 cycles ago with a 0.5 m distance error:
    # gate = 1.155 * 3 + 3 + 2 * 0.5 = 7.465 m around it; the sighting (token 30.0) lands at 30.0016
    for gap, inside in ((7.3, True), (7.6, False)):
        t = tracker(association=association)
        _remember(t, 13, (30.0016 - gap, 0.0), 3, dist_error=0.5)
        a = blank()
        see(a, 13, 30.0, 0, ident=False)
        t.update(batch(a), np.zeros((1, 2)), np.zeros((1, 2)), np.zeros(1))
        if inside:
            assert t.seen[0, 13] and t.pos_count[0, 13] == 0 and not t.ident[0, 13]
            assert t.pos[0, 13, 0] == pytest.approx(30.0016, abs=1e-4)
            assert t.dist_error[0, 13] == pytest.approx(1.4988, abs=1e-4)
        else:  # outside: the first never-seen right slot (12) takes it
            assert not t.seen[0, 13] and t.seen[0, 12] and t.seen.sum() == 1


@pytest.mark.parametrize("association", ["sequential", "global"])
def test_gate_grows_with_pos_count(path, association):
    # 9.0 m away: outside the gate at count 1 (1.155 + 3 = 4.155), inside at count 6 (9.93)
    for count, inside in ((1, False), (6, True)):
        t = tracker(association=association)
        _remember(t, 13, (21.0, 0.0), count)
        a = blank()
        see(a, 13, 30.0, 0, ident=False)  # midpoint 30.0016
        t.update(batch(a), np.zeros((1, 2)), np.zeros((1, 2)), np.zeros(1))
        assert t.seen[0, 13] == inside and t.seen[0, 12] == (not inside)


@pytest.mark.parametrize("association", ["sequential", "global"])
def test_team_matters_except_for_close_players(path, association):
    t = tracker(association=association)
    _remember(t, 5, (10.0, 0.0), 1)  # left_5 remembered where a numberless right player is seen
    a = blank()
    see(a, 14, 10.0, 0, ident=False)  # a "p TeamB" sighting at ~10 m
    t.update(batch(a), np.zeros((1, 2)), np.zeros((1, 2)), np.zeros(1))
    assert not t.seen[0, 5] and t.seen[0, 12]  # not the left slot: the first never-seen right one
    t = tracker(association=association)
    _remember(t, 5, (10.0, 0.0), 1)
    a = blank()
    see(a, 14, 10.0, 0, kind=CLOSE, ident=False)  # (P): any team
    t.update(batch(a), np.zeros((1, 2)), np.zeros((1, 2)), np.zeros(1))
    assert t.seen[0, 5] and t.seen.sum() == 1
    t = tracker(association=association)
    _remember(t, 5, (10.0, 0.0), 1)
    a = blank()
    see(a, 14, 10.0, 0, ident=False, team=False)  # "p" without a team: any team
    t.update(batch(a), np.zeros((1, 2)), np.zeros((1, 2)), np.zeros(1))
    assert t.seen[0, 5] and t.seen.sum() == 1


def _mid(seen, q=0.1):
    """The notes' table midpoint, written here again."""
    lo = math.exp((round(math.log(seen - 0.05) / q) - 0.5) * q)
    hi = math.exp((round(math.log(seen + 0.049999) / q) + 0.49999) * q)
    return (lo + hi) / 2


def test_sequential_takes_message_order_global_takes_nearest_pairs(path):
    # tokens 20.0 (col 14) and 22.0 (col 15) land at m1 ~ 20.1 and m2 ~ 22.2 (different buckets);
    # right_3 (14) remembered at m1 - 1.5, right_4 (15) at m1 + 1.2, both seen last cycle
    # (gate 1.155 + 3 = 4.155 m). Sequential: the first sighting takes its nearest (15, 1.2 m),
    # the second what is left (14, 3.6 m). Global: the nearest pair (m2, 15: 0.9 m) goes first.
    m1, m2 = _mid(20.0), _mid(22.0)
    assert 19.9 < m1 < 20.3 and 22.0 < m2 < 22.4
    want = {"sequential": (m2, m1), "global": (m1, m2)}  # (x of slot 14, x of slot 15)
    for association in ("sequential", "global"):
        t = tracker(association=association)
        _remember(t, 14, (m1 - 1.5, 0.0), 1)
        _remember(t, 15, (m1 + 1.2, 0.0), 1)
        a = blank()
        see(a, 14, 20.0, 0, ident=False)
        see(a, 15, 22.0, 0, ident=False)
        t.update(batch(a), np.zeros((1, 2)), np.zeros((1, 2)), np.zeros(1))
        assert (t.pos[0, 14, 0], t.pos[0, 15, 0]) == pytest.approx(want[association], abs=1e-9)
        assert t.seen[0].sum() == 2 and not t.ident[0, 14] and not t.ident[0, 15]
        _, slot, anon = t.last_assignment
        assert anon[0].tolist() == [j in (14, 15) for j in range(23)]
        assert slot[0, 14] == (15 if association == "sequential" else 14)


@pytest.mark.parametrize("association", ["sequential", "global"])
def test_identified_and_own_slots_are_not_taken(path, association):
    t = tracker((13,), association=association)  # the observer is right_2 (slot 13)
    _remember(t, 13, (10.0, 0.0), 1)
    _remember(t, 14, (10.0, 0.5), 1)
    a = blank()
    see(a, 14, 10.0, 0, ident=True)    # right_3 identified
    see(a, 15, 10.0, 1, ident=False)   # a numberless right player right there
    t.update(batch(a, (13,)), np.zeros((1, 2)), np.zeros((1, 2)), np.zeros(1))
    assert t.seen[0, 14] and t.ident[0, 14]
    assert not t.seen[0, 13]  # never the observer's own slot
    assert t.seen[0, 12] and not t.ident[0, 12]  # the first free never-seen right slot
    _, slot, _ = t.last_assignment
    assert slot[0, 14] == 14 and slot[0, 15] == 12


@pytest.mark.parametrize("association", ["sequential", "global"])
def test_nothing_free_drops_the_sighting(path, association):
    t = tracker(association=association)
    for j in range(12, 23):
        _remember(t, j, (-40.0, 30.0), 1)  # every right slot known, all far away
    a = blank()
    see(a, 16, 10.0, 0, ident=False)
    before = t.pos.copy()
    t.update(batch(a), np.zeros((1, 2)), np.zeros((1, 2)), np.zeros(1))
    assert not t.seen.any() and (t.pos == before).all()
    _, slot, _ = t.last_assignment
    assert (slot[0] == -1).all()


@pytest.mark.parametrize("association", ["sequential", "global"])
def test_two_observers_keep_their_own_slots(path, association):
    t = tracker((1, 12), association=association)
    _remember(t, 14, (10.0, 0.0), 1, r=1)
    a = blank(2)
    see(a, 14, 10.0, 0, ident=False, r=0)
    see(a, 14, 10.0, 0, ident=False, r=1)
    t.update(batch(a, (1, 12)), np.array([[0.0, 0.0], [0.0, 0.0]]), np.zeros((2, 2)), np.zeros(2))
    assert t.seen[0, 12] and not t.seen[0, 14]  # row 0 remembers nobody: first never-seen right slot
    assert t.seen[1, 14]  # row 1 has right_3 near: it is associated


def test_empty_update_changes_nothing(path):
    t = tracker()
    a = blank(0)
    t.update(SeeBatch(None, Sightings(**a), None, np.zeros(0, np.int64)), np.zeros((0, 2)), np.zeros((0, 2)),
             np.zeros(0))
    assert not t.known().any()


def test_state_is_assignable():
    t = tracker()
    st = t.state
    t.pos = np.ones((1, 23, 2))
    assert t.state.pos is t.pos and t.state.vel is st.vel and (t.pos == 1).all()
    assert t.last_assignment is None


def test_sightings_without_optional_fields(path):
    # no body_dir / head_dir / team arrays: the team reads as shown, no body is taken
    a = blank()
    see(a, 3, 10.0, 0, chg=(0.0, 0.0))
    see(a, 14, 10.0, 5, ident=False)
    for key in ("body_dir", "head_dir", "team"):
        a[key] = None
    t = tracker()
    _remember(t, 5, (9.9, 0.5), 1)  # a left slot near the numberless right sighting: not taken
    t.update(batch(a), np.zeros((1, 2)), np.zeros((1, 2)), np.zeros(1))
    assert t.seen[0, 3] and t.body_count[0, 3] == COUNT_MAX and t.vel_count[0, 3] == 0
    assert t.vel[0, 3] == pytest.approx([0.0, 0.0])
    assert t.seen[0, 12] and not t.seen[0, 5]


@pytest.mark.parametrize("association", ["sequential", "global"])
def test_gate_and_known_use_pos_count_not_seen_pos_count(path, association):
    # a heard update sets pos_count = 1 while seen_pos_count keeps growing (ESTIMATION_NOTES):
    # the gate is pos_count's, 1.155 * 1 + 3 = 4.155 m; 5 m away is outside
    t = tracker(association=association)
    t.pos[0, 13] = (30.0016 - 5.0, 0.0)
    t.counts[0, 0, 13] = 1
    t.counts[1, 0, 13] = 50  # seen 50 cycles ago: that gate would be 60 m
    a = blank()
    see(a, 13, 30.0, 0, ident=False)
    t.update(batch(a), np.zeros((1, 2)), np.zeros((1, 2)), np.zeros(1))
    assert not t.seen[0, 13] and t.seen[0, 12]
    t = tracker()
    t.counts[0, 0, 4] = 3  # known by pos_count alone
    assert t.known()[0, 4] and t.known()[0].sum() == 1
    t = tracker()
    t.counts[1, 0, 4] = 3
    assert not t.known().any()


def test_forget_players_keeps_the_ball_and_each_own_slot():
    tr = Tracker(ServerParams(), np.array([3, 15]))
    tr.counts[:] = 4
    tr.ident[:] = True
    tr.seen[:] = True
    tr.counts[:, 0, 3] = 0  # observer 3's own slot
    tr.counts[:, 1, 15] = 0
    tr.forget_players()
    assert (tr.counts[:, :, 0] == 4).all() and tr.ident[:, 0].all()  # the ball is kept
    assert (tr.counts[:, 0, 3] == 0).all() and (tr.counts[:, 1, 15] == 0).all() and tr.ident[0, 3] and tr.ident[1, 15]
    others = np.ones((2, 23), dtype=bool)
    others[:, 0] = False
    others[0, 3] = others[1, 15] = False
    assert (tr.counts[:, others] == COUNT_MAX).all() and not tr.ident[others].any()
    assert not tr.seen[:, 1:].any()
    assert not tr.known()[others].any() and tr.known()[:, 0].all()
