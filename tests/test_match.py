"""The match core: physics limits, referee, tracker counters, determinism."""

from __future__ import annotations

import numpy as np

from ss2d_env.core.match import Match, MatchConfig


def test_game_plays_and_obeys_limits():
    m = Match(MatchConfig(max_cycles=1500), seed=7)
    prev = m.field.pos.copy()
    max_player, max_ball, ball_path = 0.0, 0.0, 0.0
    modes = set()
    while not m.done:
        m.step()
        disp = np.hypot(*(m.field.pos - prev).T)
        if m.referee.play_mode == "play_on":
            max_player = max(max_player, disp[1:].max())
            max_ball = max(max_ball, disp[0])
            ball_path += disp[0]
        prev = m.field.pos.copy()
        modes.add(m.referee.play_mode)
        # each type's speed cap plus 10 % noise, times its decay (heterogeneous types)
        cap = m.types.player_speed_max[1:] * 1.1 * m.types.player_decay[1:]
        assert (np.hypot(*m.field.vel[1:].T) <= cap + 1e-9).all()
    # speed cap 1.05 plus at most 10% noise; ball cap 3.0 plus 5%
    assert max_player <= 1.05 * 1.1 + 1e-6 and max_ball <= 3.0 * 1.05 + 0.35
    assert "play_on" in modes and len(modes) >= 2
    assert m.referee.play_mode == "time_over"
    # it is football, not a still life: the ball travels (helios-base games: ~1 km per 1500 cycles)
    # and both teams kick it
    assert ball_path > 300.0
    kicks = m.command_counts[1:, 0]  # sense_body counter "kick" per player
    assert kicks[:11].sum() > 10 and kicks[11:].sum() > 10


def test_same_seed_same_game():
    def run(seed):
        m = Match(MatchConfig(max_cycles=300), seed=seed)
        while not m.done:
            m.step()
        return m.field.pos.copy(), m.tracker.pos_count.copy()

    a, b, c = run(1), run(1), run(2)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert not np.array_equal(a[0], c[0])


def test_pos_count_grows_when_unseen_and_resets_when_seen():
    m = Match(MatchConfig(max_cycles=200, communication=False), seed=0)  # sight only (hearing: test_match_hearing)
    for _ in range(50):
        before = m.tracker.pos_count.copy()
        m.step()
        after = m.tracker.pos_count
        seen = m.tracker.seen
        assert (after[seen] == 0).all()
        unseen = ~seen & (before < 1000)
        r = np.arange(22)
        unseen[r, r + 1] = False  # own slot: exact self pose
        assert (after[unseen] == before[unseen] + 1).all()
    assert (m.tracker.pos_count < 1000).mean() > 0.5


def test_gaussian_and_landmark_modes_change_what_is_seen():
    # the same kick-off state (cycle 0, before any step), sensed in both modes
    q = Match(MatchConfig(max_cycles=20), seed=0)
    g = Match(MatchConfig(max_cycles=20, sensor_mode="gaussian", landmarks=True), seed=0)
    np.testing.assert_array_equal(q.field.pos, g.field.pos)
    for _ in range(3):  # every player sees at least once in 3 cycles
        if q.last_see is not None and g.last_see is not None:
            break
        q.step()
        g.step()
    assert q.last_see.landmarks is None and g.last_see.landmarks is not None
    assert (g.last_see.landmarks.kind > 0).any()  # flags in view
    qd, gd = q.last_see.movables.dist, g.last_see.movables.dist
    both = np.isfinite(qd) & np.isfinite(gd)
    assert both.sum() > 50 and not np.array_equal(qd[both], gd[both])  # gaussian noise, not quantisation
