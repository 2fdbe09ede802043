"""The scripted players' neck (``core.teams.looking``, helios-base's Neck_TurnToBallOrScan(0)): known answers.

Each case is worked out by hand from the rule in the module docstring: candidate neck angles
step by (hi - lo) / 36 deg through the window; a player counts when less than half - 5 deg from
the candidate's centre; the score is the players' value times 1 + buffer / 90 (buffer: the
smallest angle to the cone's edges); the first best candidate wins.
"""

from __future__ import annotations

import numpy as np
import pytest

from ss2d_env.core.match import Match, MatchConfig
from ss2d_env.core.teams import looking
from ss2d_env.core.teams.looking import N_SECTORS, DirCounts, best_neck, best_neck_numpy

BOTH = pytest.mark.parametrize("fn", [best_neck, best_neck_numpy], ids=["kernel", "numpy"])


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


def test_kernel_and_numpy_reference_agree_on_random_states():
    rng = np.random.default_rng(7)
    for _ in range(100):
        p, m = 22, 23
        a = dict(players_next=rng.uniform(-50, 50, (p, 2)), self_pos=rng.uniform(-50, 50, (p, 2)),
                 body_next_deg=rng.uniform(-359, 359, p), half_width_deg=rng.choice([30.0, 60.0, 90.0], p),
                 known_next=rng.uniform(-50, 50, (p, m, 2)), known_pos=rng.uniform(-50, 50, (p, m, 2)),
                 seen_count=rng.integers(0, 30, (p, m)).astype(float), known=rng.random((p, m)) < 0.9,
                 all_known=rng.random(p) < 0.5, opp_known=rng.random(p) < 0.5,
                 dir_count=rng.integers(0, 11, (p, N_SECTORS)).astype(float),
                 ball_rel_deg=rng.uniform(-180, 180, p), ball_seen=rng.random(p) < 0.5)
        np.testing.assert_allclose(best_neck(**a), best_neck_numpy(**a))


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
