"""Tests aimed at the one-line bugs that survived the suite (see docs/testing.md).

Each test names the bug it catches: the see counter reset by a width change inside a match, focus
distance/direction swapped in the rcg reader, an atomic write turned into an in-place write, the
env's neck-bin checks dropped, a benchmark bucket edge moved, the benchmark distance measured from
the ball. Expected values are worked out by hand from the rule, not produced by the code.
"""

from __future__ import annotations

import gzip
import os

import numpy as np
import pytest

from ss2d_env.core.constants import COUNT_MAX
from ss2d_env.core.match import Match, MatchConfig
from ss2d_env.io import atomic
from ss2d_env.io.atomic import atomic_write, atomic_write_bytes, atomic_write_text
from ss2d_env.io.rcg import PLAYER_FIELDS, read_rcg
from ss2d_env.study.accuracy import DIST_BUCKETS, POS_BUCKETS, bucket_table

from .conftest import DATA


# ---------------------------------------------------------------- see counter inside a match
def _sees(match, widths):
    """Step once per entry of ``widths`` (the width every player requests); who saw, per cycle."""
    out = []
    for w in widths:
        match.step(view=np.full(23, w))
        out.append(match.saw[1:].copy())
    return np.array(out)


def test_match_width_change_keeps_the_see_phase():
    m = Match(MatchConfig(max_cycles=20), seed=3)
    m.view_width[:] = 1
    m.see_counter[:] = 0
    # normal: counter 1 (no see), then switch to wide: counter 2 (no see), 3 -> see (SENSOR_NOTES 2.1:
    # the counter is not reset, so the phase carries over); a reset would delay the see to cycle 4
    saw = _sees(m, [1, 2, 2, 2, 2, 2, 2])
    assert saw[:, 0].tolist() == [False, False, True, False, False, True, False]
    assert (saw == saw[:, :1]).all()  # every player alike (same phase)


def test_match_wide_to_normal_sees_on_the_carried_phase():
    m = Match(MatchConfig(max_cycles=20), seed=4)
    m.view_width[:] = 2
    m.see_counter[:] = 0
    # wide: counter 1, then normal: counter 2 >= 2 -> see at once; then every 2nd cycle
    saw = _sees(m, [2, 1, 1, 1])
    assert saw.all(axis=1).tolist() == [False, True, False, True]
    assert not saw.any(axis=1)[[0, 2]].any()


# ---------------------------------------------------------------- rcg focus point
def test_rcg_reader_puts_focus_distance_and_direction_in_their_fields(tmp_path):
    lines = gzip.open(DATA / "game1_first200.rcg.gz", "rt").read().splitlines(keepends=True)
    shows = [i for i, ln in enumerate(lines) if ln.startswith("(show ")]
    i = shows[3]
    head, tail = lines[i].split("((l 3) ", 1)
    assert tail.count("(fp 0 0)") >= 1
    lines[i] = head + "((l 3) " + tail.replace("(fp 0 0)", "(fp 12.5 -30)", 1)  # (fp dist dir) of l3 only
    path = tmp_path / "focus.rcg"
    path.write_text("".join(lines[:i + 1]))
    _, frames = read_rcg(path)
    last = list(frames)[-1]
    d, a = PLAYER_FIELDS.index("focus_dist"), PLAYER_FIELDS.index("focus_dir")
    assert last.players[2, d] == 12.5
    assert last.players[2, a] == -30.0
    others = np.delete(last.players, 2, axis=0)
    assert (others[:, d] == 0).all() and (others[:, a] == 0).all()


# ---------------------------------------------------------------- atomic writes
def test_failed_write_keeps_the_old_file_and_leaves_no_temp(tmp_path):
    target = tmp_path / "out.bin"
    target.write_bytes(b"old content")

    def write(fh):
        fh.write(b"new, half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        atomic_write(target, write)
    assert target.read_bytes() == b"old content"
    assert sorted(os.listdir(tmp_path)) == ["out.bin"]


def test_new_content_appears_only_at_the_rename(tmp_path, monkeypatch):
    target = tmp_path / "out.txt"
    target.write_text("old")
    seen = []
    real = os.replace

    def spy(src, dst):
        # right before the rename: the target still has the old bytes, the temp file the new ones
        seen.append((os.fspath(dst), target.read_bytes(), open(src, "rb").read(), os.path.dirname(src)))
        return real(src, dst)

    monkeypatch.setattr(atomic.os, "replace", spy)
    atomic_write_text(target, "new text")
    assert seen == [(str(target), b"old", b"new text", str(tmp_path))]
    assert target.read_text() == "new text"
    assert sorted(os.listdir(tmp_path)) == ["out.txt"]


def test_atomic_write_gives_the_usual_permissions_and_creates_the_folder(tmp_path):
    umask = os.umask(0o022)
    os.umask(umask)
    target = tmp_path / "sub" / "f.bin"
    atomic_write_bytes(target, b"x")
    assert target.read_bytes() == b"x"
    assert target.stat().st_mode & 0o777 == 0o666 & ~umask  # not mkstemp's 0600


def test_failed_rename_removes_the_temp_file(tmp_path, monkeypatch):
    target = tmp_path / "out.txt"
    target.write_text("old")

    def broken(src, dst):
        raise OSError("rename failed")

    monkeypatch.setattr(atomic.os, "replace", broken)
    with pytest.raises(OSError, match="rename failed"):
        atomic_write_text(target, "new")
    assert target.read_text() == "old"
    assert sorted(os.listdir(tmp_path)) == ["out.txt"]


# ---------------------------------------------------------------- env action checks
@pytest.fixture(scope="module")
def neck_env():
    from ss2d_env.envs.vision_env import SS2DVisionEnv

    env = SS2DVisionEnv(neck_bins=7)
    env.reset(seed=0)
    yield env
    env.close()


@pytest.mark.parametrize("action", [[1, 7], [1, -1], [1, 100], [3, 0], [-1, 0]])
def test_env_rejects_out_of_range_and_negative_bins(neck_env, action):
    with pytest.raises(ValueError, match="outside|view width"):
        neck_env.step(np.array(action))


def test_env_accepts_the_edge_bins(neck_env):
    for action in ([0, 0], [2, 6]):
        neck_env.step(np.array(action))


# ---------------------------------------------------------------- benchmark buckets and distances
def test_pos_count_buckets_edges():
    values = np.array([0, 5, 6, 10, 11, 999])
    errs = {"e": np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])}
    t = bucket_table(values, errs, POS_BUCKETS)
    assert [b[0] for b in POS_BUCKETS] == ["0", "1", "2", "3", "4", "5", "6-10", ">10"]
    assert {k: v["e"]["n"] for k, v in t.items()} == {"0": 1, "1": 0, "2": 0, "3": 0, "4": 0, "5": 1,
                                                      "6-10": 2, ">10": 2}
    assert t["6-10"]["e"]["mean"] == 3.5
    assert t[">10"]["e"]["mean"] == 5.5
    assert t["1"]["e"]["mean"] is None


def test_distance_buckets_are_half_open():
    values = np.array([0.0, 9.99, 10.0, 19.99, 20.0, 39.99, 40.0, 80.0])
    errs = {"e": np.arange(8.0)}
    t = bucket_table(values, errs, DIST_BUCKETS)
    assert {k: v["e"]["n"] for k, v in t.items()} == {"0-10": 2, "10-20": 2, "20-40": 2, ">40": 2}
    assert t["10-20"]["e"]["mean"] == 2.5
    assert t[">40"]["e"]["median"] == 6.5


def test_benchmark_distance_is_from_the_observer(tmp_path):
    from estimators.last_seen import LastSeen
    from ss2d_env.core.referee import PLAY_MODES
    from ss2d_env.io.episodes import record_game
    from ss2d_env.study.evaluate import evaluate_episode

    ep = record_game(MatchConfig(max_cycles=12), seed=5)
    a = ep.arrays
    a["pos"][:] = a["pos"][0]  # a frozen field: every row's true distance is known from one frame
    a["vel"][:] = 0.0
    a["play_mode"][:] = PLAY_MODES.index("play_on")
    rows = evaluate_episode(ep, {"last_seen": LastSeen()}, [9]).arrays()
    assert len(rows["target"]) > 0 and (rows["observer"] == 9).all()
    p = a["pos"][0]
    expect = np.hypot(p[rows["target"], 0] - p[9, 0], p[rows["target"], 1] - p[9, 1])
    np.testing.assert_allclose(rows["distance"], expect, atol=1e-12)
    assert (rows["target"] != 9).all() and (rows["pos_count"] < COUNT_MAX).all()
