"""Regression golden of the communication path (``AudioChannel.step``: delivery, decoding, hearing, talk).

What this guards: the speed work on ``core/audio.py``, ``core/teams/talk.py``, ``core/say_messages.py``,
``core/heard_items.py`` and ``Tracker.hear_many`` is a refactor that must not change behaviour.
The golden digests in ``tests/data/hearing_golden.json`` were produced by the code **as it was
before that work** (commit 7c9ce7d) — legitimate as a regression golden for a refactor, not as a
known answer: the known answers of the rules are in test_audio_channel.py, test_talk.py and
test_hear.py.

The inputs are independent of the match's looking (who turns the neck where changes what the
trackers see): ``tests/data/hearing_inputs.npz`` holds, per cycle, exactly what
``AudioChannel.step`` received in two recorded matches (the tracker's state before the call, the
cycle, play_on, the true pos/vel/body/stamina and ball_changed). The test replays them through a
fresh ``AudioChannel`` (its own seeded rng) and compares, cycle by cycle, a digest of the says
(speakers, texts), attention, who heard whom, the heard arrays, the tracker's state after hearing
and the rng's state (the same draws).

Regenerate (only when behaviour is meant to change, and say so in the commit):
``python -m tests.test_hearing_speed_golden record`` (inputs, from the current match) then
``python -m tests.test_hearing_speed_golden golden`` (digests, from the current channel).
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from ss2d_env.core.audio import AudioChannel
from ss2d_env.core.params import ServerParams
from ss2d_env.core.tracker import Tracker, TrackerState

DATA = Path(__file__).parent / "data"
INPUTS = DATA / "hearing_inputs.npz"
GOLDEN = DATA / "hearing_golden.json"
SEEDS = (1, 2)  # the recorded matches
CYCLES = 200  # recorded cycles per match
AUDIO_SEED = 12345  # the replayed channel's rng
_STATE = TrackerState._fields
_SCALARS = ("cycle", "play_on", "ball_changed")
_TRUE = ("true_pos", "true_vel", "true_body", "stamina")  # the true state (23, ...)


def record_inputs(seed: int, cycles: int = CYCLES) -> dict[str, np.ndarray]:
    """Play ``cycles`` cycles of a default match and keep what each ``AudioChannel.step`` call received."""
    from ss2d_env.core.match import Match, MatchConfig

    m = Match(MatchConfig(max_cycles=cycles), seed=seed)
    rec: dict[str, list] = {k: [] for k in (*_STATE, *_SCALARS, *_TRUE)}
    orig = m.audio.step

    def spy(tracker, cycle, play_on, pos, vel, body, stamina, ball_changed, choices=None, wait=None):
        # the wait requests (set plays) are passed on but not recorded: the replay below hears without them
        for k, v in zip(_STATE, tracker.state, strict=True):
            rec[k].append(np.array(v, copy=True))
        rec["cycle"].append(cycle)
        rec["play_on"].append(play_on)
        rec["ball_changed"].append(ball_changed)
        for k, v in zip(_TRUE, (pos, vel, body, stamina), strict=True):
            rec[k].append(np.array(v, dtype=np.float64, copy=True))
        return orig(tracker, cycle, play_on, pos, vel, body, stamina, ball_changed, choices, wait=wait)

    m.audio.step = spy
    while not m.done:
        m.step()
    # floats kept as float32 (half the file): the replay's inputs are these values, read back as float64
    return {k: np.array(v, dtype=np.float32 if np.asarray(v[0]).dtype.kind == "f" else None) for k, v in rec.items()}


def _digest(ch: AudioChannel, tracker: Tracker) -> str:
    h = hashlib.sha256()
    h.update(repr(ch.pending).encode())
    h.update(repr((ch.said, ch.delivered)).encode())
    for a in (ch.attention, ch.heard_speaker, ch.heard_pos, ch.heard_vel, ch.heard_count, ch.heard_from,
              ch.pending_pos, *tracker.state):
        a = np.ascontiguousarray(a)
        h.update(str((a.dtype.str, a.shape)).encode())
        h.update(a.tobytes())
    h.update(repr(ch.rng.bit_generator.state["state"]).encode())
    return h.hexdigest()[:20]


def replay(inputs, prefix: str) -> list[str]:
    """Feed one recorded match's inputs to a fresh channel; the per-cycle digests after each step."""
    p = ServerParams()
    tracker = Tracker(p, np.arange(1, 23))
    ch = AudioChannel(p, np.random.default_rng(AUDIO_SEED))
    n = len(inputs[f"{prefix}cycle"])
    out = []
    for t in range(n):
        tracker.state = _state(inputs, prefix, t)
        ch.step(tracker, int(inputs[f"{prefix}cycle"][t]), bool(inputs[f"{prefix}play_on"][t]),
                *(_f64(inputs[f"{prefix}{k}"][t]) for k in _TRUE), bool(inputs[f"{prefix}ball_changed"][t]))
        out.append(_digest(ch, tracker))
    return out


def _f64(a: np.ndarray) -> np.ndarray:
    return np.array(a, dtype=np.float64 if a.dtype.kind == "f" else a.dtype, copy=True)


def _state(inputs, prefix: str, t: int) -> TrackerState:
    """The recorded tracker state of replayed cycle ``t`` (fresh arrays, floats as float64)."""
    return TrackerState(*(_f64(inputs[f"{prefix}{k}"][t]) for k in _STATE))


@pytest.fixture(scope="module")
def inputs():
    with np.load(INPUTS) as z:
        return {k: z[k] for k in z.files}


@pytest.mark.parametrize("seed", SEEDS)
def test_communication_path_reproduces_the_golden(inputs, seed, talk_path):  # both paths (conftest)
    golden = json.loads(GOLDEN.read_text())[str(seed)]
    got = replay(inputs, f"s{seed}_")
    assert len(got) == len(golden)
    bad = next((t for t, (a, b) in enumerate(zip(got, golden, strict=True)) if a != b), None)
    assert bad is None, f"seed {seed}, {talk_path} path: differs from the golden from replayed cycle {bad}"


def test_recorded_inputs_make_the_channel_talk_and_hear(inputs):
    """The golden is only worth something if the replay exercises the path: says, hearing, draws."""
    p = ServerParams()
    tracker = Tracker(p, np.arange(1, 23))
    ch = AudioChannel(p, np.random.default_rng(AUDIO_SEED))
    rng_states = set()
    for t in range(len(inputs["s1_cycle"])):
        tracker.state = _state(inputs, "s1_", t)
        ch.step(tracker, int(inputs["s1_cycle"][t]), bool(inputs["s1_play_on"][t]),
                *(_f64(inputs[f"s1_{k}"][t]) for k in _TRUE), bool(inputs["s1_ball_changed"][t]))
        rng_states.add(repr(ch.rng.bit_generator.state["state"]))
    assert ch.said > 2 * len(inputs["s1_cycle"])  # the two current senders at least, most cycles
    assert ch.delivered > 10 * len(inputs["s1_cycle"])
    assert len(rng_states) > 10  # the uniform pick among several speakers was drawn


def _main(argv: list[str]) -> None:
    if argv == ["record"]:
        arrays = {}
        for s in SEEDS:
            arrays.update({f"s{s}_{k}": v for k, v in record_inputs(s).items()})
        tmp = INPUTS.with_suffix(".tmp.npz")
        np.savez_compressed(tmp, **arrays)
        tmp.replace(INPUTS)
    elif argv == ["golden"]:
        with np.load(INPUTS) as z:
            inp = {k: z[k] for k in z.files}
        tmp = GOLDEN.with_suffix(".tmp")
        tmp.write_text(json.dumps({str(s): replay(inp, f"s{s}_") for s in SEEDS}, indent=0) + "\n")
        tmp.replace(GOLDEN)
    else:
        raise SystemExit("usage: python -m tests.test_hearing_speed_golden record|golden")


if __name__ == "__main__":
    _main(sys.argv[1:])
