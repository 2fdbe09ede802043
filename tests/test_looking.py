"""The scripted players' neck (``core.teams.looking``, helios-base's Neck_TurnToBallOrScan(0)): known answers.

Each case is worked out by hand from the rule in the module docstring: candidate neck angles
step by (hi - lo) / 36 deg through the window; a player counts when less than half - 5 deg from
the candidate's centre; the score is the players' value times 1 + buffer / 90 (buffer: the
smallest angle to the cone's edges); the first best candidate wins.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ss2d_env.core.match import Match, MatchConfig
from ss2d_env.core.teams import looking
from ss2d_env.core.teams.looking import N_SECTORS, DirCounts, best_neck, best_neck_numpy


def _kernel_body(**kw):
    """:func:`best_neck` through its compiled branch, even under ``SS2D_KERNELS=numpy`` (the kernel's Python body)."""
    saved, looking.AVAILABLE = looking.AVAILABLE, True
    try:
        return best_neck(**kw)
    finally:
        looking.AVAILABLE = saved


BOTH = pytest.mark.parametrize("fn", [best_neck, best_neck_numpy, _kernel_body], ids=["kernel", "numpy", "body"])


def _case(players, *, ball_rel=0.0, ball_seen=True, half=60.0, all_known=True, opp_known=True, dir_count=None):
    """One looking player at the origin, next body 0 deg; ``players``: [(direction deg, distance m, seen_count)]."""
    m = len(players)
    pos = np.array([[d * np.cos(np.deg2rad(a)), d * np.sin(np.deg2rad(a))] for a, d, _ in players])[None]
    return dict(players_next=np.zeros((1, 2)), self_pos=np.zeros((1, 2)), body_next_deg=np.zeros(1),
                half_width_deg=np.array([half]), known_next=pos, known_pos=pos,
                seen_count=np.array([[c for _, _, c in players]], dtype=float), known=np.ones((1, m), dtype=bool),
                all_known=np.array([all_known]), opp_known=np.array([opp_known]),
                dir_count=np.zeros((1, N_SECTORS)) if dir_count is None else dir_count[None],
                ball_rel_deg=np.array([ball_rel]), ball_seen=np.array([ball_seen]))


@BOTH
def test_scan_centres_the_cone_on_a_lone_player(fn):
    # candidates -90, -85, ..., 90; the buffer (60 - |40 - c|) is largest at c = 40, a candidate
    assert fn(**_case([(40.0, 10.0, 0)]))[0] == pytest.approx(40.0)


@BOTH
def test_scan_prefers_the_stale_player(fn):
    # value (count + 1)^2 * exp(-d^2 / 800): 1 at +60 deg against 36 at -60 deg (both 10 m: same rate)
    assert fn(**_case([(60.0, 10.0, 0), (-60.0, 10.0, 5)]))[0] == pytest.approx(-60.0)


@BOTH
def test_distance_discounts_a_player(fn):
    # equal counts; exp(-100/800) = 0.88 at 10 m against exp(-1600/800) = 0.14 at 40 m
    assert fn(**_case([(60.0, 40.0, 3), (-60.0, 10.0, 3)]))[0] == pytest.approx(-60.0)


@BOTH
def test_turning_to_the_ball_keeps_the_ball_in_the_cone(fn):
    # ball at +20 deg, half 60: window [20 - 50, 20 + 50] = [-30, 70]; a player at +80 deg is best
    # served by the window's end (buffer grows toward 80): 70
    neck = fn(**_case([(80.0, 10.0, 4), (-80.0, 10.0, 4)], ball_rel=20.0, ball_seen=False))[0]
    assert neck == pytest.approx(70.0)


@BOTH
def test_the_window_is_clipped_to_the_neck_range(fn):
    # ball at 170 deg (behind): window [120, 220] clipped to [90, 90] -> 90
    assert fn(**_case([(-30.0, 10.0, 4)], ball_rel=170.0, ball_seen=False))[0] == pytest.approx(90.0)


@BOTH
def test_unknown_players_scan_the_oldest_directions(fn):
    # not all 21 known: the sectors. Sectors centred at -47.5 and -42.5 deg have count 10, the
    # rest 0; narrow cone (half 30): both inside from c = -70 (|-47.5 + 70| = 22.5, |-42.5 + 70| = 27.5)
    dc = np.zeros(N_SECTORS)
    centres = -180.0 + 5.0 * (np.arange(N_SECTORS) + 0.5)
    dc[(centres > -50.0) & (centres < -40.0)] = 10.0
    neck = fn(**_case([(60.0, 10.0, 9)], half=30.0, all_known=False, dir_count=dc))[0]
    assert neck == pytest.approx(-70.0)


@BOTH
def test_unknown_opponents_pick_the_windows_older_end(fn):
    # ball at 0, half 60: window [-50, 50]; the sectors on the left (-110..-60 deg) are older ->
    # the cone centred on -50 sees them, the one on +50 does not
    dc = np.zeros(N_SECTORS)
    centres = -180.0 + 5.0 * (np.arange(N_SECTORS) + 0.5)
    dc[(centres > -110.0) & (centres < -60.0)] = 10.0
    neck = fn(**_case([(30.0, 10.0, 5)], ball_seen=False, opp_known=False, dir_count=dc))[0]
    assert neck == pytest.approx(-50.0)
    dc = dc[::-1].copy()  # mirrored: the right end
    neck = fn(**_case([(30.0, 10.0, 5)], ball_seen=False, opp_known=False, dir_count=dc))[0]
    assert neck == pytest.approx(50.0)


@pytest.mark.parametrize("neck_range, halves", [
    ((-90.0, 90.0), (30.0, 60.0, 90.0)),  # the server's range: the kernel's run-skipping count
    ((-60.0, 60.0), (22.5, 45.0)),
    ((-120.0, 120.0), (30.0, 60.0, 90.0)),  # wider neck range: the general count
    ((-90.0, 90.0), (95.0, 120.0)),  # cones wider than the fast count's condition
])
def test_kernel_and_numpy_reference_agree_on_random_states(neck_range, halves):
    rng = np.random.default_rng(7)
    lo, hi = neck_range
    for _ in range(60):
        p, m = 22, 23
        a = dict(players_next=rng.uniform(-50, 50, (p, 2)), self_pos=rng.uniform(-50, 50, (p, 2)),
                 body_next_deg=rng.uniform(-359, 359, p), half_width_deg=rng.choice(halves, p),
                 known_next=rng.uniform(-50, 50, (p, m, 2)), known_pos=rng.uniform(-50, 50, (p, m, 2)),
                 seen_count=rng.integers(0, 30, (p, m)).astype(float), known=rng.random((p, m)) < 0.9,
                 all_known=rng.random(p) < 0.5, opp_known=rng.random(p) < 0.5,
                 dir_count=rng.integers(0, 11, (p, N_SECTORS)).astype(float),
                 ball_rel_deg=rng.uniform(-180, 180, p), ball_seen=rng.random(p) < 0.5)
        a["known_next"][:, :4] = a["players_next"][:, None, :] + rng.normal(0, 1e-3, (p, 4, 2))  # at +-180 deg too
        np.testing.assert_allclose(best_neck(**a, neck_min=lo, neck_max=hi), best_neck_numpy(**a, neck_min=lo,
                                                                                              neck_max=hi))


def test_dir_counts_reset_inside_the_cone_and_age_elsewhere():
    dc = DirCounts(2)
    assert (dc.count == looking.SECTOR_CAP).all()  # never looked: capped
    dc.update(np.array([0.0, 90.0]), np.array([30.0, 30.0]), np.array([True, False]))
    centres = -180.0 + 5.0 * (np.arange(N_SECTORS) + 0.5)
    inside = np.abs(centres) < 30.0
    assert inside.sum() == 12  # -27.5 .. 27.5
    assert (dc.count[0, inside] == 0).all() and (dc.count[0, ~inside] == looking.SECTOR_CAP).all()
    assert (dc.count[1] == looking.SECTOR_CAP).all()  # no see: nothing reset
    dc.update(np.array([180.0, 90.0]), np.array([30.0, 30.0]), np.array([False, False]))
    assert (dc.count[0, inside] == 1).all()


def test_players_watch_the_ball_in_a_game():
    """helios-base field players see the ball in 77-86 % of their sees (real game0/game1 see files).

    The neck rule keeps it in view: in a short game our field players see it in more than 60 %
    of their sees (the scanning neck before this rule: 41 %).
    """
    m = Match(MatchConfig(max_cycles=500), seed=3)
    sees = ball = 0
    field = np.array([i for i in range(1, 23) if i not in (1, 12)])
    while not m.done:
        m.step()
        if m.referee.play_mode != "play_on":
            continue
        saw = m.saw[field]
        sees += saw.sum()
        ball += (saw & (m.tracker.pos_count[field - 1, 0] == 0)).sum()
    assert sees > 2000
    assert ball / sees > 0.6


def test_neck_targets_kernel_equals_the_numpy_path():
    """The match's entry point: look_inputs + best_neck_numpy against the one compiled kernel."""
    rng = np.random.default_rng(11)
    for _ in range(50):
        pc = rng.integers(0, 40, (22, 23))
        pc[rng.random((22, 23)) < 0.1] = 1000  # never seen (the tracker's COUNT_MAX)
        pc[rng.random(22) < 0.5, 0] = 0  # some saw the ball now
        arrays = dict(pos=rng.uniform(-50, 50, (23, 2)), vel=rng.uniform(-1, 1, (23, 2)),
                      body_rad=rng.uniform(-np.pi, np.pi, 23),
                      turn_moment=rng.uniform(-180, 180, 22) * (rng.random(22) < 0.3),
                      inertia_moment=rng.uniform(4, 6, 22), tr_pos=rng.uniform(-50, 50, (22, 23, 2)),
                      tr_vel=rng.uniform(-1, 1, (22, 23, 2)), tr_pos_count=pc,
                      tr_seen_count=np.minimum(pc + rng.integers(0, 3, (22, 23)), 1000),
                      dir_count=rng.integers(0, 11, (22, N_SECTORS)).astype(float), count_max=1000)
        half = rng.choice([30.0, 60.0, 90.0], 22)
        look = looking.look_inputs(**arrays)
        want = best_neck_numpy(half_width_deg=half, **look)
        np.testing.assert_allclose(looking.neck_targets(half_width_deg=half, **arrays), want)
        assert (look["known"][:, 0] == 0).all() and not look["known"][np.arange(22), np.arange(1, 23)].any()


def test_dir_counts_compiled_update_equals_numpy():
    rng = np.random.default_rng(5)
    a, b = DirCounts(22), DirCounts(22)
    for _ in range(30):
        face, half, saw = rng.uniform(-400, 400, 22), rng.choice([30.0, 60.0, 90.0], 22), rng.random(22) < 0.5
        a.update(face, half, saw)
        b.update_numpy(face, half, saw)
        np.testing.assert_array_equal(a.count, b.count)


def _forced_kernels(monkeypatch):
    """Take the compiled branches (the kernels' Python bodies under ``SS2D_KERNELS=numpy``)."""
    monkeypatch.setattr(looking, "AVAILABLE", True)


def test_wrap_deg_one_correction_each_way():
    got = looking._wrap_deg(np.array([190.0, -190.0, 180.0, -180.0, 539.0, -539.0, 0.0, 180.5, -180.5]))
    np.testing.assert_allclose(got, [-170.0, 170.0, 180.0, -180.0, 179.0, -179.0, 0.0, -179.5, 179.5])


def test_window_of_the_candidates():
    # turning to the ball at 20 (half 60): 20 -/+ (60 - 10); at 170: [120, 220] clipped to [90, 90];
    # half 5: no margin left (max(0, 5 - 10) = 0), the ball itself; scanning: the whole neck range
    lo, hi = looking._window(np.array([20.0, 170.0, 30.0, 20.0]), np.array([60.0, 60.0, 5.0, 60.0]),
                             np.array([False, False, False, True]), -90.0, 90.0)
    np.testing.assert_allclose(lo, [-30.0, 90.0, 30.0, -90.0])
    np.testing.assert_allclose(hi, [70.0, 90.0, 30.0, 90.0])


@BOTH
def test_the_cone_is_narrowed_by_five_degrees(fn):
    # half 60: a player counts within 55 deg of the candidate. At 144.5 deg the last candidate (90)
    # holds it (54.5); at 145.5 none does (55.5): nothing scored, the scan falls back to the sectors
    # (all 0: the first candidate, -90)
    assert fn(**_case([(144.5, 10.0, 0)]))[0] == pytest.approx(90.0)
    assert fn(**_case([(145.5, 10.0, 0)]))[0] == pytest.approx(-90.0)


@BOTH
def test_the_buffer_counts_at_most_ninety_degrees(fn):
    # half 120 (wider than any real cone): a lone player at 0 is 120 - |c| from the edges, capped at
    # 90 for |c| <= 30: those candidates tie at 1 + 90 / 90 and the first (-30) wins
    assert fn(**_case([(0.0, 10.0, 0)], half=120.0))[0] == pytest.approx(-30.0)


@BOTH
def test_ties_between_players_keep_the_first_candidate(fn):
    # two equal players at +-100 deg: the cones at -90 and +90 score the same; -90 comes first
    assert fn(**_case([(100.0, 10.0, 2), (-100.0, 10.0, 2)]))[0] == pytest.approx(-90.0)


@BOTH
def test_a_narrow_cone_turns_to_the_ball_itself(fn):
    # half 5: no room inside the 10 deg margin; the window is the ball's direction (30)
    assert fn(**_case([(30.0, 10.0, 3)], ball_rel=30.0, ball_seen=False, half=5.0))[0] == pytest.approx(30.0)


def _arrays(count_max=1000):
    """Match arrays worked by hand (see test_look_inputs_by_hand); everything unknown but what is set."""
    pos, vel = np.zeros((23, 2)), np.zeros((23, 2))
    body = np.zeros(23)
    pos[0], vel[0] = (10.0, 5.0), (0.0, 5.0)  # the true ball next cycle: (10, 10)
    vel[1] = (3.0, 4.0)  # player 1: speed 5, next at (3, 4)
    body[2] = np.pi / 2  # player 2 faces 90 deg
    turn = np.zeros(22)
    turn[0] = 60.0
    inertia = np.full(22, 1.0)
    tr_pos, tr_vel = np.zeros((22, 23, 2)), np.zeros((22, 23, 2))
    tr_pos[0, 0], tr_vel[0, 0] = (13.0, 4.0), (0.0, 10.0)  # player 1 believes the ball at (13, 14) next
    tr_pos[1, 0] = (-10.0, 0.0)  # player 2's stale belief, never seen (count_max): not used
    pc = np.full((22, 23), count_max)
    pc[0, 0], pc[1, 0], pc[2, 0], pc[3, 0] = 5, count_max, 0, 1
    pc[0, 2:] = 29
    pc[0, 13] = 30  # forgotten: player 1 knows 20 others, 10 opponents
    pc[1, 1], pc[1, 3:] = 3, 0  # player 2 knows all 21 others, the 11 opponents among them
    pc[11, 1:12] = 10  # player 12 (right) knows the 11 left players only
    return dict(pos=pos, vel=vel, body_rad=body, turn_moment=turn, inertia_moment=inertia, tr_pos=tr_pos,
                tr_vel=tr_vel, tr_pos_count=pc, tr_seen_count=pc + 1, dir_count=np.zeros((22, N_SECTORS)),
                count_max=count_max)


def test_look_inputs_by_hand():
    look = looking.look_inputs(**_arrays())
    # player 1: next at (0, 0) + (3, 4); body 0 + 60 / (1 + 1 * 5) = 10 deg; the ball from its world
    # model, (13, 4) + (0, 10) = (13, 14): (10, 10) from it = 45 deg, 35 from the body
    np.testing.assert_allclose(look["players_next"][0], [3.0, 4.0])
    np.testing.assert_allclose(look["body_next_deg"][:3], [10.0, 90.0, 0.0])
    np.testing.assert_allclose(look["known_next"][0, 0], [13.0, 14.0])
    # player 2 never saw the ball: the true one, (10, 10) from (0, 0) = 45 deg, -45 from its body (90)
    np.testing.assert_allclose(look["ball_rel_deg"][:2], [35.0, -45.0])
    assert list(look["ball_seen"][:4]) == [False, False, True, False]  # pos_count 5, never, 0, 1
    known = look["known"]
    assert not known[:, 0].any() and not known[np.arange(22), np.arange(1, 23)].any()
    assert known[0, 12] and not known[0, 13] and known[0].sum() == 20  # 30 = forgotten
    assert known[1].sum() == 21 and known[11].sum() == 11
    assert list(look["all_known"][[0, 1, 11]]) == [False, True, False]  # 21 needed
    assert list(look["opp_known"][[0, 1, 2, 11]]) == [False, True, False, True]  # 11 of the other team
    assert not look["all_known"][2:11].any() and not look["opp_known"][12:].any()
    np.testing.assert_array_equal(look["self_pos"], _arrays()["pos"][1:])


def _neck_range_arrays():
    """Nothing known, the ball unseen at 80 deg from every player at the origin; player 2 faces -110."""
    a = _arrays()
    a["pos"][:] = 0.0
    a["vel"][:] = 0.0
    a["pos"][0] = (10.0 * np.cos(np.deg2rad(80.0)), 10.0 * np.sin(np.deg2rad(80.0)))
    a["body_rad"][:] = 0.0
    a["body_rad"][2] = np.deg2rad(-110.0)
    a["turn_moment"][:] = 0.0
    a["tr_pos_count"][:] = a["count_max"]
    return a


@pytest.mark.parametrize("forced", [False, True], ids=["dispatch", "kernel body"])
def test_neck_targets_keep_the_neck_range(forced, monkeypatch):
    # turning to the ball, half 60, range [-60, 60]: ball at 80 -> window [30, 130] clipped to [30, 60],
    # the sectors all 0 -> the window's far end, 60; ball at 80 - (-110) = 190 = -170 -> [-220, -120]
    # clipped to [-60, -60]
    if forced:
        _forced_kernels(monkeypatch)
    neck = looking.neck_targets(half_width_deg=np.full(22, 60.0), neck_min=-60.0, neck_max=60.0,
                                **_neck_range_arrays())
    want = np.full(22, 60.0)
    want[1] = -60.0
    np.testing.assert_allclose(neck, want)


def test_neck_targets_kernel_body_equals_the_numpy_path(monkeypatch):
    rng = np.random.default_rng(12)
    for _ in range(3):
        pc = rng.integers(0, 40, (22, 23))
        pc[rng.random(22) < 0.5, 0] = 0
        arrays = dict(pos=rng.uniform(-50, 50, (23, 2)), vel=rng.uniform(-1, 1, (23, 2)),
                      body_rad=rng.uniform(-np.pi, np.pi, 23), turn_moment=rng.uniform(-180, 180, 22),
                      inertia_moment=rng.uniform(4, 6, 22), tr_pos=rng.uniform(-50, 50, (22, 23, 2)),
                      tr_vel=rng.uniform(-1, 1, (22, 23, 2)), tr_pos_count=pc, tr_seen_count=pc,
                      dir_count=rng.integers(0, 11, (22, N_SECTORS)).astype(float), count_max=1000)
        half = rng.choice([30.0, 60.0, 90.0], 22)
        want = best_neck_numpy(half_width_deg=half, **looking.look_inputs(**arrays))
        _forced_kernels(monkeypatch)
        got = looking.neck_targets(half_width_deg=half, **arrays)
        monkeypatch.undo()
        np.testing.assert_allclose(got, want)


@pytest.mark.parametrize("forced", [False, True], ids=["dispatch", "kernel body"])
def test_dir_counts_off_centre_and_at_the_edge(forced, monkeypatch):
    if forced:
        _forced_kernels(monkeypatch)
    dc = DirCounts()
    assert dc.count.shape == (22, N_SECTORS)
    face = np.zeros(22)
    face[0], face[1] = 90.0, 450.0  # 450 = 90
    half = np.full(22, 30.0)
    half[2] = 27.5  # the sectors centred at +-27.5 are on the edge: not inside
    saw = np.zeros(22, dtype=int)
    saw[:3] = 1  # 0/1 works as the bool
    dc.update(face, half, saw)
    centres = -180.0 + 5.0 * (np.arange(N_SECTORS) + 0.5)
    around_90 = np.abs(centres - 90.0) < 30.0  # 62.5 .. 117.5
    assert around_90.sum() == 12
    for i in (0, 1):
        assert (dc.count[i, around_90] == 0).all() and (dc.count[i, ~around_90] == looking.SECTOR_CAP).all()
    inside = np.abs(centres) < 27.5  # -22.5 .. 22.5
    assert inside.sum() == 10 and (dc.count[2, inside] == 0).all() and (dc.count[2, ~inside] == 10).all()
    assert (dc.count[3:] == looking.SECTOR_CAP).all()  # no see


@BOTH
@pytest.mark.parametrize(("counts", "dists", "want"), [((1, 2), (10.0, 26.0), -60.0), ((2, 3), (10.0, 25.0), 60.0)])
@pytest.mark.parametrize(("at", "body"), [((0.0, 0.0), 0.0), ((20.0, 10.0), 30.0)])
def test_the_value_of_a_player(fn, counts, dists, want, at, body):
    # A at +60 deg, B at -60 (relative to the next body), each alone in its cone (the same rate):
    # (count + 1)^2 * exp(-d^2 / 800): A 4 * 0.8825 = 3.53 < B 9 * 0.4296 = 3.87 -> B (-60);
    # A 9 * 0.8825 = 7.94 > B 16 * 0.4578 = 7.32 -> A (+60). The same seen from (20, 10) facing 30 deg.
    a = _case([(60.0 + body, dists[0], counts[0]), (-60.0 + body, dists[1], counts[1])])
    shift = np.array(at)
    a.update(players_next=a["players_next"] + shift, self_pos=a["self_pos"] + shift,
             known_next=a["known_next"] + shift, known_pos=a["known_pos"] + shift, body_next_deg=np.array([body]))
    assert fn(**a)[0] == pytest.approx(want)


@BOTH
def test_players_the_world_model_does_not_know_have_no_value(fn):
    # a known player at +40 (value 0.88) and an unknown one at -60: the cone centres on +40
    a = _case([(40.0, 10.0, 0), (-60.0, 10.0, 9)])
    a["known"] = np.array([[True, False]])
    assert fn(**a)[0] == pytest.approx(40.0)


def _pair_with_ratio(k):
    """Players at +40 deg (10 m) and -40 deg, the second's value k times the first's (same count, farther)."""
    far = math.sqrt(10.0 ** 2 + 800.0 * math.log(1.0 / k))  # exp(-d^2 / 800) ratio k against 10 m
    return [(40.0, 10.0, 0), (-40.0, far, 0)]


@BOTH
@pytest.mark.parametrize(("k", "want"), [(1.0, 0.0), (0.362, 40.0), (0.3, 40.0), (0.365, 0.0)])
def test_the_buffer_rate_decides_between_two_cones(fn, k, want):
    """Normal cone (half 60): at c = 0 both count (buffer 60 - 40 = 20), at c = 40 only the first (buffer 60).

    Value at 0: (1 + k)(1 + 20/90); at 40: 1 + 60/90. The first wins when 1 + k < 150/110, i.e.
    k < 0.3636: k = 0.362 picks 40 (a rate of 1 + b/91 would flip it), k = 0.3 picks 40 (2 + b/90
    would pick 0), k = 1 picks 0 (1 + 90 b would pick 40), k = 0.365 picks 0.
    """
    assert fn(**_case(_pair_with_ratio(k)))[0] == pytest.approx(want, abs=1e-9)


@pytest.mark.skipif(not looking.AVAILABLE, reason="look_all needs numba (the match takes view_and_neck then)")
@pytest.mark.parametrize("seed", [0, 1])
def test_the_fused_look_equals_view_and_neck_with_look(seed):
    """TeamPair.look_compiled (the match's hot path) against view_and_neck(look=Match._look_inputs(...))."""
    from ss2d_env.core.commands import DASH, TURN
    from ss2d_env.core.constants import COUNT_MAX

    m = Match(MatchConfig(max_cycles=400), seed=seed)
    rng = np.random.default_rng(seed)
    checked = 0
    while not m.done:
        m.step()
        if m.cycle % 37:
            continue
        f, tr = m.field, m.tracker
        kind = rng.choice([DASH, TURN, 0], 23).astype(np.int8)
        power = rng.uniform(-250.0, 250.0, 23)  # beyond the moment range: clipped
        ball_dist = np.hypot(*(f.pos[1:] - f.pos[0]).T)
        ball_dist[:4] = [m.pair.view_far[0], m.pair.view_near[0], 0.0, 200.0]  # at the thresholds
        neck_deg = np.rad2deg(f.neck[1:])
        want = m.pair.view_and_neck(ball_dist, neck_deg, m.view_width[1:], m.saw[1:],
                                    look=m._look_inputs(kind, power))
        got = m.pair.look_compiled(ball_dist, neck_deg, kind, power, f.pos, f.vel, f.body,
                                   m.types.inertia_moment[1:], tr.pos, tr.vel, tr.pos_count, tr.seen_pos_count,
                                   m.dir_counts.count, COUNT_MAX)
        np.testing.assert_array_equal(got[0], want[0])
        np.testing.assert_allclose(got[1], want[1], rtol=0, atol=1e-9)
        checked += 1
    assert checked >= 10
