"""The rcl reader: every client command and referee message, linear-time, errors with file:line."""

from __future__ import annotations

import gzip
import time
from collections import Counter
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ss2d_env.io.rcl import RclCommand, RclError, RclReferee, read_rcl, split_commands

DATA = Path(__file__).parent / "data"
SLICE = DATA / "game0_first200.rcl.gz"  # the real game0 rcl, cycles 0..199


def _write(tmp_path, text: str, name="g.rcl") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_commands_and_referee_of_hand_written_lines(tmp_path):
    p = _write(tmp_path, '0,188\tRecv HELIOS_L_1: (dash 45 -60)(turn_neck 90)(attentionto off)(done)(say "PajQs9")\n'
                         '0,188\t(referee kick_off_l)\n'
                         '4,0\tRecv MY_TEAM_X_5: (say "RE8I(3-/oT")(attentionto our 7)\n'
                         '5,0\tRecv HELIOS_R_Coach: (eye on)\n')
    got = list(read_rcl(p))
    assert got[0] == RclCommand(0, 188, "HELIOS_L", 1, "dash", "45 -60", 1)
    assert [(c.name, c.args) for c in got[1:5]] == [("turn_neck", "90"), ("attentionto", "off"), ("done", ""),
                                                     ("say", "PajQs9")]
    assert got[5] == RclReferee(0, 188, "kick_off_l", 2)
    assert (got[6].team, got[6].unum, got[6].name, got[6].args) == ("MY_TEAM_X", 5, "say", "RE8I(3-/oT")
    assert (got[7].name, got[7].args, got[7].cycle, got[7].stopped) == ("attentionto", "our 7", 4, 0)
    assert (got[8].unum, got[8].name) == (0, "eye")


def test_nested_groups_and_quotes():
    assert split_commands("(ear (off opp))(clang (ver 7 8))") == [("ear", "(off opp)"), ("clang", "(ver 7 8)")]
    assert split_commands('(say "a)b(c")') == [("say", "a)b(c")]
    assert split_commands("") == []


@pytest.mark.parametrize("line, why", [
    ("0,1\tRecv HELIOS_L_1: (dash 100", "unbalanced '\\('"),
    ('0,1\tRecv HELIOS_L_1: (say "abc)', "unclosed"),
    ("0,1\tRecv HELIOS_L_1: (dash 100))", "unbalanced '\\)'"),
    ("0,1\tRecv HELIOS_L_1: dash 100", "outside a command"),
    ("0,1\tRecv HELIOS_L_12: (dash 100)", "player number"),
    ("0,1\tRecv HELIOS: (dash 100)", "client name"),
    ("x,1\tRecv HELIOS_L_1: (dash 100)", "time stamp"),
    ("0;1\tRecv HELIOS_L_1: (dash 100)", "time stamp"),
    ("0,1 Recv HELIOS_L_1: (dash 100)", "no tab"),
    ("0,1\tSend HELIOS_L_1: (see 0)", "neither"),
    ("0,1\tRecv HELIOS_L_1: ()", "empty command"),
    ("0,1\t(referee)", "referee"),
])
def test_bad_lines_name_file_and_line(tmp_path, line, why):
    p = _write(tmp_path, "0,0\t(referee play_on)\n" + line + "\n")
    with pytest.raises(RclError, match=rf"g\.rcl:2: .*{why}"):
        list(read_rcl(p))
    stats: dict = {}
    got = list(read_rcl(p, tolerant=True, stats=stats))
    assert len(got) == 1 and stats["bad_lines"] == 1 and stats["first_bad"][0].startswith("line 2:")


def test_missing_and_truncated_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="nothing.rcl"):
        list(read_rcl(tmp_path / "nothing.rcl"))
    data = SLICE.read_bytes()
    cut = tmp_path / "cut.rcl.gz"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(RclError, match="corrupt or truncated"):
        list(read_rcl(cut))


def test_real_slice_counts():
    stats: dict = {}
    names = Counter(e.name for e in read_rcl(SLICE, stats=stats) if isinstance(e, RclCommand))
    assert stats["bad_lines"] == 0 and stats["referee"] >= 2
    # players' says carry at most say_msg_size = 10 characters; the coach says "(freeform ...)" groups
    says = [e for e in read_rcl(SLICE) if isinstance(e, RclCommand) and e.name == "say"]
    assert len(says) == names["say"] > 100
    players = [e for e in says if e.unum > 0]
    assert len(players) > 1000 and all(0 < len(e.args) <= 10 for e in players)
    assert all(e.args.startswith("(freeform ") for e in says if e.unum == 0)
    assert names["done"] > 0 and names["attentionto"] > 0


@settings(max_examples=60, deadline=None)
@given(cut=st.integers(min_value=0, max_value=4000), junk=st.binary(min_size=0, max_size=8))
def test_truncated_or_mutated_text_never_hangs(tmp_path_factory, cut, junk):
    text = gzip.decompress(SLICE.read_bytes())[:4000]
    data = text[:cut] + junk + text[cut:]
    p = tmp_path_factory.mktemp("fuzz") / "f.rcl"
    p.write_bytes(data)
    t0 = time.perf_counter()
    try:
        list(read_rcl(p))
    except RclError as exc:
        assert "f.rcl:" in str(exc)
    assert time.perf_counter() - t0 < 5.0
