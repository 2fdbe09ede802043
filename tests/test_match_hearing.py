"""Hearing in the simulated match: world models only, near the truth, replayed bit for bit, useful.

Communication on and off give the same game; heard positions are the said ones (pos + vel of the
say's cycle, on the say grids); episodes record whom each listener heard and the replay hears
the same; the ``helios`` estimator is more accurate with hearing.
"""

from __future__ import annotations

import numpy as np
import pytest

from estimators.base import Observation, make_estimator
from ss2d_env.core.constants import COUNT_MAX
from ss2d_env.core.match import Match, MatchConfig
from ss2d_env.io.episodes import read_episode, record_game, replay_observations, write_episode

CYCLES = 300
SEED = 3
_TEAM = np.r_[-1, np.zeros(11, int), np.ones(11, int)]
# the largest position error [m] of a say's own-position item: B's 1 m grid (half-diagonal 0.71),
# P/Q/R's 0.63 m grid (0.45)
SELF_SAY_ERROR = 0.5 * np.sqrt(2.0) + 1e-9


def _play(communication: bool, cycles: int = CYCLES, seed: int = SEED) -> dict:
    """Play a match and keep, per cycle, the true state, the slots' counts and what was heard."""
    m = Match(MatchConfig(max_cycles=cycles, communication=communication), seed=seed)
    out = {"pos": [], "vel": [], "score": [], "counts": [], "tpos": [], "heard_pos": [], "heard_from": [],
           "heard_speaker": [], "obs": []}
    while True:
        out["pos"].append(m.field.pos.copy())
        out["vel"].append(m.field.vel.copy())
        out["score"].append(tuple(m.referee.score))
        out["counts"].append(m.tracker.counts[:2].copy())
        out["tpos"].append(m.tracker.pos.copy())
        out["heard_pos"].append(m.audio.heard_pos.copy())
        out["heard_from"].append(m.audio.heard_from.copy())
        out["heard_speaker"].append(m.audio.heard_speaker.copy())
        if m.cycle in (0, cycles // 2):
            obs = Observation.from_match(m, 9)
            out["obs"].append((obs, None if obs.heard_pos is None else obs.heard_pos.copy()))
        if m.done:
            break
        m.step()
    out["audio"] = m.audio
    return {k: (np.array(v) if k not in ("obs", "audio", "score") else v) for k, v in out.items()}


@pytest.fixture(scope="module")
def talk_on():
    return _play(True)


@pytest.fixture(scope="module")
def talk_off():
    return _play(False)


def test_communication_changes_only_world_models(talk_on, talk_off):
    np.testing.assert_array_equal(talk_on["pos"], talk_off["pos"])  # the same game, cycle by cycle
    np.testing.assert_array_equal(talk_on["vel"], talk_off["vel"])
    assert talk_on["score"] == talk_off["score"]
    # without hearing, pos_count is the sight age everywhere; with it, heard slots differ
    np.testing.assert_array_equal(talk_off["counts"][:, 0], talk_off["counts"][:, 1])
    assert (talk_on["counts"][:, 0] != talk_on["counts"][:, 1]).any()
    assert talk_on["audio"].said > CYCLES and talk_on["audio"].delivered > CYCLES  # 2+ senders a cycle
    assert np.isnan(talk_off["heard_pos"]).all()


def test_heard_slots_hold_the_said_positions(talk_on):
    """Slots heard this cycle (pos_count 1, last seen 2+ cycles ago) hold the heard position.

    A say tells positions expected next cycle (pos + vel of the say's cycle), quantised: the
    speaker's own position within its grid, the others' within its sight error.
    """
    c = talk_on["counts"]  # (T+1, 2, 22, 23)
    heard_now = (c[:, 0] == 1) & (c[:, 1] >= 2)
    heard_now[:, :, 0] = False  # the tracker does not take the heard ball
    assert heard_now.sum() > 1000
    t, r, j = np.nonzero(heard_now)
    np.testing.assert_array_equal(talk_on["tpos"][t, r, j], talk_on["heard_pos"][t, r + 1, j])
    expected = talk_on["pos"][t - 1, j] + talk_on["vel"][t - 1, j]  # truth one cycle earlier + velocity
    err = np.hypot(*(talk_on["heard_pos"][t, r + 1, j] - expected).T)
    own = talk_on["heard_from"][t, r + 1, j] == j  # the speaker's own position
    assert own.sum() > 200 and (~own).sum() > 200
    assert err[own].max() <= SELF_SAY_ERROR
    assert np.median(err) < 1.0 and np.percentile(err, 99) < 3.0
    # a mirrored (wrong-frame) or one-cycle-late item would be off by metres, not by the grid


def test_every_heard_message_is_a_teammates(talk_on):
    spk = talk_on["heard_speaker"]  # (T+1, 23)
    lis = np.broadcast_to(np.arange(23), spk.shape)
    got = spk >= 0
    assert got.sum() > 1000
    assert (_TEAM[spk[got]] == _TEAM[lis[got]]).all()
    assert (spk[got] != lis[got]).all()
    hf = talk_on["heard_from"]  # (T+1, 23, 23): each heard object's speaker is the listener's heard speaker
    told = hf >= 0
    np.testing.assert_array_equal(hf[told], np.broadcast_to(spk[:, :, None], hf.shape)[told])
    assert (np.isfinite(talk_on["heard_pos"][..., 0]) == told).all()


def test_observation_carries_heard_fields_only_with_communication(talk_on, talk_off):
    for obs, _ in talk_off["obs"]:
        assert obs.heard_pos is None and obs.heard_vel is None
        assert obs.heard_count is None and obs.heard_from is None
    for (obs, heard_then), t in zip(talk_on["obs"], (0, CYCLES // 2), strict=True):
        assert obs.heard_pos.shape == (23, 2) and obs.heard_vel.shape == (23, 2)
        assert obs.heard_count.shape == (23,) and obs.heard_from.shape == (23,)
        np.testing.assert_array_equal(heard_then, talk_on["heard_pos"][t, 9])  # this cycle's, when made
    assert np.isfinite(talk_on["obs"][1][1]).any()  # left_9 heard something at cycle 150


def test_observation_heard_fields_are_a_snapshot(talk_on):
    for (obs, heard_then), _ in zip(talk_on["obs"], (0, CYCLES // 2), strict=True):
        np.testing.assert_array_equal(obs.heard_pos, heard_then)


def test_record_and_replay_hear_the_same_bit_for_bit(tmp_path):
    cycles = 200
    cfg = MatchConfig(max_cycles=cycles)
    assert cfg.communication  # the default
    live = Match(cfg, seed=11)
    rows = {"pos": [], "vel": [], "counts": [], "ident": [], "heard_pos": [], "heard_vel": [], "heard_count": [],
            "heard_from": []}
    while True:
        tr, au = live.tracker, live.audio
        for name, value in (("pos", tr.pos), ("vel", tr.vel), ("counts", tr.counts), ("ident", tr.ident),
                            ("heard_pos", au.heard_pos[1:]), ("heard_vel", au.heard_vel[1:]),
                            ("heard_count", au.heard_count[1:]), ("heard_from", au.heard_from[1:])):
            rows[name].append(value.copy())
        if live.done:
            break
        live.step()
    ep = record_game(cfg, 11)
    assert (ep.arrays["heard_speaker"] >= 0).any()
    write_episode(tmp_path / "game_00000.npz", ep)
    rep = replay_observations(read_episode(tmp_path / "game_00000.npz"), np.arange(1, 23))
    for name, value in rows.items():
        np.testing.assert_array_equal(rep[name], np.array(value), err_msg=name)
    assert np.isfinite(rep["heard_pos"]).any()


def test_sidecar_with_communication_needs_heard_speaker(tmp_path):
    ep = record_game(MatchConfig(max_cycles=10), 2)
    assert ep.meta["communication"] is True
    del ep.arrays["heard_speaker"]
    path = tmp_path / "game_00000.npz"
    write_episode(path, ep)
    with pytest.raises(ValueError, match="heard_speaker") as exc:
        read_episode(path)
    assert "\n" not in str(exc.value) and str(path) in str(exc.value)
    # the same file without the claim is a sight-only episode, accepted
    ep.meta["communication"] = False
    write_episode(path, ep)
    assert "heard_speaker" not in read_episode(path).arrays


OBSERVERS = (2, 5, 7, 9, 11, 13, 16, 20)


def _helios_error(seed: int, communication: bool, cycles: int = 600) -> float:
    """Mean error [m] of ``helios`` over players last seen 3..10 cycles ago.

    Rows are bucketed by the sight age (seen_pos_count): nearly the same (observer, object, cycle)
    rows whether or not the team talks, and the pos_count of the run without hearing.
    """
    m = Match(MatchConfig(max_cycles=cycles, communication=communication), seed=seed)
    ests = {a: make_estimator("helios") for a in OBSERVERS}
    for e in ests.values():
        e.reset(params=m.params, seed=0)
    total, n = 0.0, 0
    while True:
        for a in OBSERVERS:
            ests[a].update(Observation.from_match(m, a))
            err = np.hypot(*(ests[a].predict().pos - m.field.pos).T)
            age = m.tracker.counts[1, a - 1]
            rows = (age >= 3) & (age <= 10) & np.isfinite(err)
            rows[0] = rows[a] = False
            total += float(err[rows].sum())
            n += int(rows.sum())
        if m.done:
            break
        m.step()
    return total / n


@pytest.mark.parametrize("seed", [0, 1])
def test_helios_estimator_gains_from_hearing(seed):
    # measured (600 cycles, 8 observers, sight age 3-10) with the helios-base neck (players look at
    # the ball, so the players unseen for 3-10 cycles are the far ones): seed 0: 4.06 m with
    # hearing vs 6.75 m without (0.60), seed 1: 1.78 vs 4.07 (0.44), seed 2: 3.86 vs 7.05 (0.55);
    # with the older scanning neck 1.61 vs 4.90 and 1.68 vs 4.49
    on, off = _helios_error(seed, True), _helios_error(seed, False)
    assert on < 0.7 * off


def test_players_are_forgotten_at_a_kick_off_and_the_replay_forgets_too(tmp_path):
    """librcsc clears its player lists before a kick-off: after a goal the slots restart from sight.

    Seed 36 scores in its first 170 cycles (``scan`` below finds the step): at that step's
    kick-off every player slot is emptied, so afterwards each one was seen in that step's see
    (0), heard (1), or is empty (COUNT_MAX); the recorded game replays the same slots bit for bit.
    """
    cfg = MatchConfig(max_cycles=170)
    live = Match(cfg, seed=36)
    counts, before, after = [], None, None
    while not live.done:
        prev = live.tracker.counts[0].copy()
        live.step()
        counts.append(live.tracker.counts.copy())
        if before is None and sum(live.referee.score):
            before, after = prev, live.tracker.counts[0].copy()
    assert before is not None, "seed 36 no longer scores in 170 cycles: pick another seed"
    obs = np.arange(22)
    assert (before[:, 1:] < COUNT_MAX).sum() > 300  # the 22 world models knew most players before the goal
    assert (after[obs, obs + 1] == 0).all()  # each its own slot
    others = after[:, 1:].copy()
    others[obs, obs] = 0
    assert np.isin(others, (0, 1, COUNT_MAX)).all()  # seen now, heard now, or forgotten
    assert (others == COUNT_MAX).sum() > 150  # most were not in the first see after the kick-off
    ep = record_game(cfg, 36)
    write_episode(tmp_path / "game_00000.npz", ep)
    rep = replay_observations(read_episode(tmp_path / "game_00000.npz"), np.arange(1, 23))
    np.testing.assert_array_equal(rep["counts"][1:], np.array(counts))
