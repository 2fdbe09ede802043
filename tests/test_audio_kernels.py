"""The compiled communication path (core/audio_kernels.py) against the numpy/Python reference.

Random worlds, says and heard arrays — including the odd ones (NaN positions, stamina out of
range, cut, unknown or foreign items, texts outside the alphabet, recorded choices) — go through
both paths in one process (``audio_kernels.ENABLED`` switched off for the reference); every
output and every piece of state must be exactly equal. The rules themselves are checked by
known answers in test_talk.py, test_audio_channel.py and test_hear.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ss2d_env.core import audio_codec as ac
from ss2d_env.core import audio_kernels as ak
from ss2d_env.core import say_messages as sm
from ss2d_env.core.audio import AudioChannel, ball_velocity_changed
from ss2d_env.core.constants import COUNT_MAX
from ss2d_env.core.params import ServerParams
from ss2d_env.core.teams.talk import Talk
from ss2d_env.core.tracker import Tracker, TrackerState

P = ServerParams()
pytestmark = pytest.mark.skipif(not ak.AVAILABLE, reason="numba not installed or SS2D_KERNELS=numpy")


def _both(monkeypatch, fn):
    """fn() on the compiled path, then on the reference path: the two results."""
    fast = fn()
    monkeypatch.setattr(ak, "ENABLED", False)
    ref = fn()
    monkeypatch.setattr(ak, "ENABLED", True)
    return fast, ref


def _random_state(rng, half=30.0, nan=False, ident_p=0.8, zone=False) -> TrackerState:
    """22 observers' slots: positions in a (2 half)-wide square [m], small counts mostly, some never seen.

    ``zone``: each observer's world lies near the goal it attacks (x in [26, 54], |y| < 22 in its team's frame),
    where the opponent goalie's messages are said.
    """
    pos = rng.uniform(-half, half, (22, 23, 2))
    if zone:
        pos[..., 0] = rng.uniform(26.0, 54.0, (22, 23))
        pos[..., 1] = rng.uniform(-22.0, 22.0, (22, 23))
        pos[11:] *= -1.0  # the right team's observers attack -x
    if nan:
        pos[rng.random((22, 23)) < 0.05] = np.nan
    vel = rng.normal(0.0, 0.8, (22, 23, 2))
    body = rng.uniform(-math.pi, math.pi, (22, 23))
    counts = rng.choice(np.array([0, 0, 0, 1, 1, 2, 3, 4, 6, 12, COUNT_MAX], dtype=np.int32), (4, 22, 23))
    counts[:, np.arange(22), np.arange(1, 23)] = 0  # the self slots are fresh
    ident = rng.random((22, 23)) < ident_p
    if zone:  # the opponent goalie (unum 1) seen now, number and body, by 60 % of the observers
        rows = np.nonzero(rng.random(22) < 0.6)[0]
        goalie = np.where(rows < 11, 12, 1)
        counts[:, rows, goalie] = 0
        ident[rows, goalie] = True
    return TrackerState(pos, vel, body, rng.uniform(0, 2, (22, 23)), counts, np.zeros((22, 23), bool), ident)


def _tracker(state: TrackerState) -> Tracker:
    tr = Tracker(P, np.arange(1, 23))
    tr.state = TrackerState(*(np.array(a, copy=True) for a in state))
    return tr


def _truth(rng, half=30.0):
    pos = rng.uniform(-half, half, (23, 2))
    vel = rng.normal(0.0, 0.6, (23, 2))
    body = rng.uniform(-math.pi, math.pi, 23)
    stamina = rng.choice(np.array([8000.0, 5321.7, 0.0, 8000.00001, 9000.0, -5.0, np.nan]), 23)
    return pos, vel, body, stamina


def _talk_run(seed: int, wait_p: float = 0.0, zone: bool = False):
    """Six cycles of random worlds through one Talk; ``wait_p``: each player's chance of a wait request.

    ``zone``: worlds near the attacked goals (``_random_state``), a random recovery each player (some
    low, some NaN or out of range) and play_on half the time: the goalie and recovery messages.
    """
    rng = np.random.default_rng(seed)
    talk = Talk(P)
    out = []
    for t in range(6):  # consecutive cycles: the team's audio memory and the ball's previous velocity carry over
        st = _random_state(rng, half=rng.choice([8.0, 30.0]), nan=seed % 4 == 0,
                           ident_p=rng.choice([0.02, 0.05, 0.1, 0.8]), zone=zone)
        tr = _tracker(st)
        pos, vel, body, stamina = _truth(rng)
        wait = rng.random(23) < wait_p if wait_p > 0.0 else None
        play_on = bool(rng.random() < (0.5 if zone else 0.7))
        kw = {}
        if zone:
            kw["recovery"] = rng.choice(np.array([1.0, 0.998, 0.9979, 0.75, 0.5, 0.3, np.nan]), 23)
        says, att = talk.decide(100 + 3 * t + seed, play_on, tr, pos, vel, body,
                                bool(rng.random() < 0.3), stamina, wait, **kw)
        out.append((says, att.tolist(), talk.last_said.tolist(), talk._prev_ball_vel.tolist(),
                    talk._prev_vel_valid.tolist()))
    return out


@pytest.mark.parametrize("seed", range(40))
def test_talk_decide_compiled_equals_reference(monkeypatch, seed):
    fast, ref = _both(monkeypatch, lambda: _talk_run(seed))
    assert fast == ref


@pytest.mark.parametrize("seed", range(40))
def test_talk_with_wait_requests_compiled_equals_reference(monkeypatch, seed):
    fast, ref = _both(monkeypatch, lambda: _talk_run(seed, wait_p=0.4))
    assert fast == ref


@pytest.mark.parametrize("seed", range(40))
def test_talk_near_the_goals_with_recovery_compiled_equals_reference(monkeypatch, seed):
    fast, ref = _both(monkeypatch, lambda: _talk_run(seed, wait_p=0.2, zone=True))
    assert fast == ref


def test_talk_near_the_goals_exercise_the_goalie_and_recovery_kinds():
    """Those worlds reach G, e, g (after w and r too) and r with the players, the ball or nothing after it."""
    texts = [text for seed in range(40) for cyc in _talk_run(seed, wait_p=0.2, zone=True) for _, text in cyc[0]]
    heads = {text[0] for text in texts}
    assert {"G", "e", "g", "r", "w"} <= heads
    pats = {"".join(sm._header_of(i) for i in sm.decode_say(t)) for t in texts}
    assert {"G", "es", "gs", "wgs", "we", "re", "wrgs", "rQ", "wrQ", "wrb", "rPs"} <= pats, pats
    assert not {p for p in pats if p[:1] in "wr" and {"B", "G", "R"} & set(p)}  # 10 characters: never after w / r


def test_talk_random_wait_requests_exercise_every_kind():
    """The wait-request worlds reach w + b, w + P, w + Q (never B or R after w), w + s and a bare w."""
    texts = [text for seed in range(40) for cyc in _talk_run(seed, wait_p=0.4) for _, text in cyc[0]]
    heads = {text[:2] for text in texts if text.startswith("w")}
    assert {"wb", "wP", "wQ", "ws", "w"} <= heads and not heads & {"wB", "wR"}


def test_talk_random_worlds_exercise_every_message_kind(monkeypatch):
    """The random worlds above do reach the ball+player, the 1-3 players and the stamina branches."""
    heads = {text[0] for seed in range(40) for cyc in _talk_run(seed) for _, text in cyc[0]}
    staminas = sum(text.endswith(tuple("s" + c for c in ac.CHARSET)) for seed in range(40)
                   for cyc in _talk_run(seed) for _, text in cyc[0])
    assert heads == {"B", "P", "Q", "R"} and staminas > 10


def _random_text(rng) -> str:
    """A say text: mostly what the teams write (P/Q/R/B, stamina), else foreign, cut or broken ones."""
    kind = rng.integers(0, 9)
    xy = lambda: (float(rng.uniform(-60, 60)), float(rng.uniform(-40, 40)))  # noqa: E731
    if kind <= 3:
        n = int(rng.integers(1, 4))
        items = [sm.Players(tuple((int(rng.integers(1, 23)), xy()) for _ in range(n)))]
        if n < 3 and rng.random() < 0.3:
            items = [sm.WaitRequest()] + items  # what a player moving to its set-play spot says
        if n < 3 and rng.random() < 0.7 and len(sm.encode_say(items)) <= 8:
            items.append(sm.Stamina(0.5, float(rng.uniform(0, 8000))))
        return sm.encode_say(items)
    if kind <= 5:
        return sm.encode_say([sm.BallPlayer(xy(), (float(rng.normal(0, 2)), float(rng.normal(0, 2))),
                                            int(rng.integers(1, 23)), xy(), float(rng.uniform(-180, 180)))])
    if kind == 6 and rng.random() < 0.5:  # the goalie items and the recovery, which the kernel reads too
        g = (float(rng.uniform(35, 54)), float(rng.uniform(-21, 21)))
        return str(rng.choice([
            sm.encode_say([sm.BallGoalie(xy(), (float(rng.normal(0, 2)), float(rng.normal(0, 2))),
                                         (max(g[0], 36.5), float(np.clip(g[1], -20, 20))),
                                         float(rng.uniform(-180, 180)))]),
            sm.encode_say([sm.Recovery(0.5, float(rng.uniform(0.5, 1.0))),
                           sm.GoalieAndPlayer((float(np.clip(g[0], 37, 52.9)), float(np.clip(g[1], -19.9, 19.9))),
                                              float(rng.uniform(-180, 180)), int(rng.integers(1, 23)), xy())]),
            sm.encode_say([sm.WaitRequest(), sm.Goalie((float(np.clip(g[0], 37, 52.9)),
                                                        float(np.clip(g[1], -19.9, 19.9))), 45.0),
                           sm.Stamina(0.5, 4000.0)]),
            "r" + ac.CHARSET[int(rng.integers(0, 74))]]))
    if kind == 6:  # items the kernel leaves to the Python decoder (and b, w, which it reads)
        return str(rng.choice(["b" + ac.encode_pos_vel5(xy(), (0.3, -0.2)), "T" + "abcd", "Sabcd", "gaaaa", "ws9",
                           "PabcTabcd", "i" + ac.CHARSET[30] + "b",
                           "wb" + ac.encode_pos_vel5(xy(), (-2.9, 0.1)) + "sL"]))
    if kind == 7:  # cut, too long, empty, unknown header
        text = sm.encode_say([sm.Players(((3, xy()), (14, xy())))])
        return str(rng.choice([text[:int(rng.integers(0, 7))], text + "sa" + "x" * int(rng.integers(1, 4)), "",
                               "Z" + text[1:], text[:4] + "!" + text[5:]]))
    return "".join(rng.choice(list(ac.CHARSET + "!~é"), int(rng.integers(1, 11))))  # noise


def _hear_run(seed: int, choices: bool):
    rng = np.random.default_rng(seed)
    tr = _tracker(_random_state(rng))
    ch = AudioChannel(P, np.random.default_rng(seed + 1000))
    out = []
    for t in range(5):
        speakers = rng.choice(np.arange(1, 23), int(rng.integers(0, 9)), replace=t % 2 == 0)
        ch.pending = [(int(s), _random_text(rng)) for s in speakers]
        ch.pending_pos = rng.uniform(-40, 40, (23, 2))
        ch.attention = np.where(rng.random(23) < 0.5, rng.integers(1, 23, 23), -1)
        pick = np.where(rng.random(23) < 0.8, rng.integers(1, 23, 23), -1) if choices else None
        tr.state = _random_state(rng)._replace(pos=tr.pos.copy())  # fresh counts, the slots heard before kept
        ch.step(tr, 50 + t, True, *_truth(rng), False, choices=pick)
        out.append((ch.heard_speaker.tolist(), ch.delivered, *(a.tobytes() for a in (
            ch.heard_pos, ch.heard_vel, ch.heard_count, ch.heard_from, *tr.state)),
            repr(ch.rng.bit_generator.state)))
    return out


@pytest.mark.parametrize("choices", [False, True])
@pytest.mark.parametrize("seed", range(25))
def test_hearing_compiled_equals_reference(monkeypatch, seed, choices):
    fast, ref = _both(monkeypatch, lambda: _hear_run(seed, choices))
    for t, (a, b) in enumerate(zip(fast, ref, strict=True)):
        assert a == b, f"cycle {t} differs"


def test_random_says_are_heard_and_drawn_for():
    """The runs above do deliver messages, decode objects and draw among speakers."""
    runs = [_hear_run(s, False) for s in range(25)]
    assert sum(r[-1][1] for r in runs) > 200
    assert len({r[-1][-1] for r in runs}) == 25  # every run's rng moved differently
    pos = [np.frombuffer(c[2]) for r in runs for c in r]
    assert sum(np.isfinite(p).sum() for p in pos) > 500


@pytest.mark.parametrize("seed", range(10))
def test_tracker_hear_many_compiled_equals_reference(monkeypatch, seed):
    rng = np.random.default_rng(seed)
    st = _random_state(rng)
    obs = rng.choice(np.arange(1, 23), 7, replace=False)
    hp = np.where(rng.random((7, 23, 1)) < 0.4, rng.uniform(-50, 50, (7, 23, 2)), np.nan)
    hv = np.where(rng.random((7, 23, 1)) < 0.5, rng.normal(0, 1, (7, 23, 2)), np.nan)

    def run(vel):
        tr = _tracker(st)
        ok = tr.hear_many(obs, hp, vel)
        return ok.tolist(), [a.tobytes() for a in tr.state]

    for vel in (hv, None):
        fast, ref = _both(monkeypatch, lambda vel=vel: run(vel))
        assert fast == ref
    assert np.array(run(hv)[0]).sum() > 20


def test_ball_velocity_changed_compiled_equals_reference(monkeypatch):
    rng = np.random.default_rng(5)
    pairs = rng.normal(0, 1.2, (3000, 2, 2))
    pairs[::7, 1] = pairs[::7, 0] * 0.94 * rng.uniform(0.4, 0.6, (len(pairs[::7]), 1))  # near the slow-down rule
    fast, ref = _both(monkeypatch, lambda: [ball_velocity_changed(p, c, P.ball_decay) for p, c in pairs])
    assert fast == ref and 0 < sum(fast) < len(fast)


def test_the_channel_still_decodes_a_say_changed_from_outside():
    """After a step, pending replaced by hand: the compiled path decodes the new texts, not the old tables."""
    rng = np.random.default_rng(3)
    ch = AudioChannel(P, np.random.default_rng(0))
    tr = _tracker(_random_state(rng))
    pos, vel, body, stamina = _truth(rng, half=10.0)
    ch.step(tr, 10, True, pos, vel, body, np.full(23, 8000.0), False)
    assert ch.pending
    ch.pending = [(3, sm.encode_say([sm.Players(((5, (10.0, 5.0)),))]))]
    ch.pending_pos = np.zeros((23, 2))
    ch.attention = np.full(23, 3)
    assert ch._compiled_step(tr, None)
    assert ch.heard_speaker[1:12].tolist() == [3, 3, -1] + [3] * 8
    # by hand: x index rint(62.5 / 0.63) = 99 -> 9.87 m, y index rint(39 / 0.63) = 62 -> 5.06 m
    assert ch.heard_pos[1, 5] == pytest.approx((99 * 0.63 - 52.5, 62 * 0.63 - 34.0))
    assert np.isnan(ch.heard_pos[1, 6]).all() and ch.heard_from[1, 5] == 3


def test_the_compiled_talk_needs_the_22_players_slots():
    """A tracker of fewer observers is refused with the shapes named (the kernel reads rows 0..21 unchecked)."""
    rng = np.random.default_rng(0)
    tr = Tracker(P, np.arange(1, 12))
    with pytest.raises(ValueError, match=r"22 players' tracker slots .* got \(11, 23, 2\)"):
        Talk(P).decide(5, True, tr, *_truth(rng)[:3], False, np.full(23, 8000.0))


def test_pending_position_and_attention_set_from_outside_in_other_dtypes():
    """The kernels get float64/int64 arrays whatever dtype was assigned; the result is the reference's."""
    def run():
        ch = AudioChannel(P, np.random.default_rng(0))
        tr = _tracker(_random_state(np.random.default_rng(1)))
        ch.pending = [(2, sm.encode_say([sm.Players(((7, (1.0, 2.0)),))])), (4, "Pabc")]
        ch.pending_pos = np.zeros((23, 2), dtype=np.int32)
        ch.attention = np.full(23, -1, dtype=np.int8)
        ch._hear_reference(tr, None) if not ak.ENABLED else ch._compiled_step(tr, None)
        return ch.heard_speaker.tolist(), ch.heard_pos.tobytes(), repr(ch.rng.bit_generator.state)

    mp = pytest.MonkeyPatch()
    try:
        fast, ref = _both(mp, run)
    finally:
        mp.undo()
    assert fast == ref and sorted(set(fast[0])) == [-1, 2, 4]


def test_heard_arrays_replaced_from_outside_leave_it_to_the_reference(monkeypatch):
    """A heard array of another dtype is never handed to a kernel (it writes them unchecked): the reference hears."""
    def run(check=False):
        rng = np.random.default_rng(4)
        ch = AudioChannel(P, np.random.default_rng(0))
        tr = _tracker(_random_state(rng))
        ch.step(tr, 10, True, *_truth(rng, half=10.0), False)
        ch.heard_count = ch.heard_count.astype(np.int32)
        if check:
            return ch._compiled_step(_tracker(tr.state), None)
        ch.step(tr, 11, True, *_truth(rng, half=10.0), False)
        return ch.heard_speaker.tolist(), ch.heard_count.tolist(), ch.pending, ch.delivered

    assert run(check=True) is False
    fast, ref = _both(monkeypatch, run)
    assert fast == ref and fast[3] > 0


def test_a_match_hears_the_same_on_both_paths(monkeypatch):
    """End to end: 250 cycles of a default match, the compiled and the reference communication path.

    The says change the world models, the world models the looking and the next says: any
    difference would grow. Everything the channel holds and every tracker slot must be equal.
    """
    from ss2d_env.core.match import Match, MatchConfig

    def run():
        m = Match(MatchConfig(max_cycles=250), seed=3)
        out = []
        while not m.done:
            m.step()
            a = m.audio
            out.append((a.pending, a.attention.tobytes(), a.heard_speaker.tobytes(), a.heard_pos.tobytes(),
                        a.heard_count.tobytes(), *(x.tobytes() for x in m.tracker.state), m.field.pos.tobytes()))
        return out, m.audio.said, m.audio.delivered

    fast, ref = _both(monkeypatch, run)
    assert fast[1:] == ref[1:] and fast[1] > 500 and fast[2] > 2000
    bad = next((t for t, (a, b) in enumerate(zip(fast[0], ref[0], strict=True)) if a != b), None)
    assert bad is None, f"the paths differ from cycle {bad}"


def test_a_tracker_like_object_without_state_still_talks_and_hears():
    """Any object with the Tracker's arrays and hear_many (as before the kernels) takes the reference path."""
    rng = np.random.default_rng(8)
    real = _tracker(_random_state(rng))

    class Slots:  # the arrays the talk reads, and hear_many
        pos, vel, body, counts, ident = real.pos, real.vel, real.body, real.counts, real.ident
        hear_many = real.hear_many

    ch = AudioChannel(P, np.random.default_rng(0))
    truth = _truth(rng, half=10.0)
    ch.step(Slots(), 10, True, *truth, False)
    ch.step(Slots(), 11, True, *truth, False)
    assert ch.said > 2 and ch.delivered > 0
