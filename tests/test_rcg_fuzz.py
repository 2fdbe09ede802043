"""The rcg reader on broken input: never hangs, either parses or raises RcgError naming the line.

Also the writer's refusals and atomicity.
"""

from __future__ import annotations

import gzip
import re
import tempfile
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ss2d_env.core.match import MatchConfig
from ss2d_env.io import rcg as rcg_module
from ss2d_env.io.episodes import record_game, write_episode
from ss2d_env.io.rcg import RcgError, episode_frames, read_rcg, write_episode_rcg, write_rcg

from .conftest import DATA

SLICE_GZ = (DATA / "game1_first200.rcg.gz").read_bytes()
TEXT = gzip.decompress(SLICE_GZ)
LINES = TEXT.decode().splitlines(keepends=True)
LIMIT_S = 5.0  # generous: the 200-frame slice parses in ~0.1 s; the old regex reader hung on a cut line
_LINE = re.compile(r"line \d+")


def _parse(data: bytes, name: str = "x.rcg", tolerant: bool = False):
    """(frames or None, error or None, seconds)."""
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / name
        path.write_bytes(data)
        t0 = time.perf_counter()
        try:
            header, frames = read_rcg(path, tolerant=tolerant)
            out = list(frames)
            return out, None, time.perf_counter() - t0
        except RcgError as exc:
            return None, exc, time.perf_counter() - t0


def _check(data: bytes, name: str = "x.rcg"):
    frames, err, dt = _parse(data, name)
    assert dt < LIMIT_S, f"parse took {dt:.1f} s"
    if err is not None:
        assert _LINE.search(str(err)), f"error does not name the line: {err}"
    return frames, err


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(min_value=0, max_value=len(TEXT)))
def test_truncated_plain_text_never_hangs(cut):
    frames, err = _check(TEXT[:cut])
    complete = TEXT[:cut].count(b"\n(show ")
    if err is None:
        assert len(frames) >= complete - 1


def test_cut_mid_show_line_is_an_error_with_its_line_number():
    k = TEXT.index(b"(show 50 ")
    data = TEXT[:k + 1500]  # as a crashed server leaves the file
    frames, err, dt = _parse(data)
    assert dt < 1.0 and err is not None
    lineno = data.count(b"\n") + 1
    assert f"line {lineno}:" in str(err) and "cut short" in str(err)
    frames, err, _ = _parse(data, tolerant=True)
    assert err is None and len(frames) == 49


_mutation = st.tuples(st.sampled_from(["replace", "delete", "insert"]), st.integers(0, len(TEXT) - 1),
                      st.sampled_from(list(b"()0123456789.-+eE xlrbnaif\n\"_\x00\xff")))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(_mutation, min_size=1, max_size=12))
def test_mutated_bytes_parse_or_raise_naming_the_line(mutations):
    data = bytearray(TEXT)
    for kind, pos, byte in mutations:
        pos = min(pos, len(data) - 1)
        if kind == "replace":
            data[pos] = byte
        elif kind == "delete":
            del data[pos]
        else:
            data.insert(pos, byte)
    _check(bytes(data))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(min_value=0, max_value=len(SLICE_GZ)), st.integers(0, 255), st.booleans())
def test_gzip_truncated_or_corrupted_raises_naming_the_line(cut, byte, corrupt):
    data = bytearray(SLICE_GZ)
    if corrupt:
        data[min(cut, len(data) - 1)] = byte
    else:
        data = data[:cut]
    frames, err = _check(bytes(data), "x.rcg.gz")
    if not corrupt and cut < len(SLICE_GZ):
        assert err is not None


def test_gzip_cut_mid_stream():
    for cut in (30, 1000, 20000, 40000, len(SLICE_GZ) - 9):
        frames, err, _ = _parse(SLICE_GZ[:cut], "x.rcg.gz")
        assert err is not None and "corrupt or truncated" in str(err) and _LINE.search(str(err)), cut


def _with_line(k: int, old: str, new: str) -> tuple[bytes, int]:
    lines = list(LINES)
    assert old in lines[k], (old, lines[k][:80])
    lines[k] = lines[k].replace(old, new, 1)
    return "".join(lines).encode(), k + 1


SHOW = next(i for i, ln in enumerate(LINES) if ln.startswith("(show 5 "))


@pytest.mark.parametrize("old,new,message", [
    ("((l 2) ", "((l 12) ", "outside 1..11"),
    ("((r 3) ", "((x 3) ", "side must be l or r"),
    ("((l 4) ", "((l 0) ", "outside 1..11"),
    ("((b) 0 0 0 0)", "((b) 1e999 0 0 0)", "non-finite"),
    ("((b) 0 0 0 0)", "((b) nan 0 0 0)", "non-finite"),
    ("((b) 0 0 0 0)", "((b) 0 0 inf 0)", "non-finite"),
    ("((b) 0 0 0 0)", "((b) 0 0 0)", "ball needs"),
    ("((b) 0 0 0 0)", "((b) 0 0 0 0 0)", "ball needs"),
    ("((b) 0 0 0 0)", "((b) 0 1_0 0 0)", "not a number"),
    (" (v h 180)", " 5 (v h 180)", "needs type state x y vx vy body neck"),
    (" (v h 180)", " (v q 180)", "view quality"),
    ("(s 8000 1 1 130510)", "(s 8000 1 1 130510 7)", "(s ...) needs"),
    ("(c 0 2 272 0 1 275 1 1 0 0 5 0)", "(c 0 2 272 0 1 275 1 1 0 0)", "(c ...) needs"),
    ("(c 0 2 272 0 1 275 1 1 0 0 5 0)", "(c 0 2 272 0 1 275 1 1 0 0 5 99999999999999999999999)", "counter"),
    (" (fp 0 0)", " (fp 0 0) (fp 0 0)", "out of order or repeated"),
    (" (fp 0 0)", " (zz 0 0)", "unknown group"),
    ("((l 1) 0 0x9 ", "((l 1) 0 0xZZ ", "state"),
    ("((l 1) 0 0x9 ", "((l 1) 99999999999999999999 0x9 ", "player type"),
    ("((r 1) ", "((l 1) ", "appears twice"),
])
def test_bad_values_raise_with_the_line(old, new, message):
    data, lineno = _with_line(SHOW, old, new)
    frames, err, _ = _parse(data)
    assert err is not None, (old, new)
    assert f"line {lineno}:" in str(err) and message in str(err), str(err)
    frames, err, _ = _parse(data, tolerant=True)
    assert err is None and len(frames) == 199


def test_bad_header_and_event_lines():
    data, lineno = _with_line(1, "(ball_decay 0.94)", "(ball_decay nan)")
    _, err, _ = _parse(data)
    assert err is not None and f"line {lineno}:" in str(err) and "ball_decay" in str(err)
    k = next(i for i, ln in enumerate(LINES) if ln.startswith("(playmode ") and i > SHOW)
    data, lineno = _with_line(k, "(playmode ", "(playmode 5 x ")
    _, err, _ = _parse(data)
    assert err is not None and f"line {lineno}:" in str(err)
    data = TEXT.replace(b"(team 1 HELIOS_L HELIOS_R 0 0)", b"(team 1 HELIOS_L HELIOS_R 0)")
    _, err, _ = _parse(data)
    assert err is not None and "line 23:" in str(err)
    _, err, _ = _parse(b"ULG6\n" + b"(" * 100000 + b"\n")
    assert err is not None and "line 2:" in str(err) and "deeper" in str(err)
    _, err, _ = _parse(b"")
    assert err is not None and "line 1:" in str(err) and "empty" in str(err)


def _episode(tmp_path, cycles=20):
    ep = record_game(MatchConfig(max_cycles=cycles), seed=2)
    src = tmp_path / "game.npz"
    write_episode(src, ep)
    return ep, src


def test_write_episode_rcg_refuses_to_overwrite_its_input(tmp_path):
    _, src = _episode(tmp_path)
    before = src.read_bytes(), src.with_suffix(".json").read_bytes()
    for out in (src, src.with_suffix(".json"), tmp_path / "." / "game.npz"):
        with pytest.raises(ValueError, match="is the input file"):
            write_episode_rcg(src, out)
    link = tmp_path / "link.rcg"
    link.symlink_to(src)
    with pytest.raises(ValueError, match="is the input file"):
        write_episode_rcg(src, link)
    assert (src.read_bytes(), src.with_suffix(".json").read_bytes()) == before
    assert write_episode_rcg(src, tmp_path / "game.rcg") == 20


def test_a_failing_write_leaves_the_old_file_untouched(tmp_path, monkeypatch):
    ep, src = _episode(tmp_path)
    out = tmp_path / "match.rcg"
    out.write_text("OLD CONTENT\n")
    real = rcg_module._show_line
    calls = []

    def failing(fr, *args, **kw):
        calls.append(1)
        if len(calls) == 10:
            raise RuntimeError("disk full (injected)")
        return real(fr, *args, **kw)

    monkeypatch.setattr(rcg_module, "_show_line", failing)
    with pytest.raises(RuntimeError, match="injected"):
        write_rcg(out, episode_frames(ep))
    with pytest.raises(RuntimeError, match="injected"):
        calls.clear()
        write_episode_rcg(src, out)
    assert out.read_text() == "OLD CONTENT\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["game.json", "game.npz", "match.rcg"]  # no temp left
    monkeypatch.setattr(rcg_module, "_show_line", real)
    assert write_episode_rcg(src, out) == 20 and out.read_text().startswith("ULG6\n")
