"""check_hear: the hear rules against what real players heard (a game0 slice; full games when present)."""

from __future__ import annotations

import gzip
import json
import shutil

import pytest

from ss2d_env.cli import main
from ss2d_env.realgames.check_hear import KINDS, check_hear, read_heard

from .conftest import DATA, shared_file

SLICE = DATA / "hear_game0"  # game0's first 300 frames (a foul stoppage at cycle 167), heard_l_9, heard_r_1
METRICS = ("determined_recall", "determined_precision", "candidate_recall", "presence_agreement")


@pytest.fixture(scope="module")
def sliced():
    return check_hear(SLICE)


def _heard_lines(path):
    with gzip.open(path, "rt", encoding="latin-1") as fh:
        return [line.rstrip("\n").split("\t") for line in fh]


def test_slice_reproduces_who_heard_what(sliced):
    for name in ("l_9", "r_1"):
        m = sliced["observers"][name]
        for k in METRICS:
            assert m[k] >= 0.99, (name, k, m[k])
        assert m["direction_exact"] >= 0.99  # relative to the body, truncated, on the heard frame
        assert m["self_recall"] == 1.0 and m["self_precision"] == 1.0
        assert m["attention_rcg_agreement"] == 1.0  # the rcl's attentionto = the rcg's (f side unum)
        # counted from the file independently: teammate messages on frames >= 0
        lines = _heard_lines(SLICE / f"heard_{name}.txt.gz")
        assert m["heard_messages"] == sum(int(f) >= 0 and " our " in msg for f, _, _, msg in lines)
        assert m["listener_steps"] == 300
        assert abs(sum(m["shares"].values()) - 1.0) < 1e-9
        assert m["decode_rate"] is None
    assert set(sliced["observers"]["l_9"]["shares"]) == set(KINDS)
    # every kind of step occurs in the slice, so each rule is exercised
    assert all(sliced["observers"]["l_9"]["shares"][k] > 0 for k in ("attention", "single", "random"))
    assert sliced["goalie"]["observers"] == 1 and sliced["field"]["observers"] == 1
    assert sliced["field"]["heard_messages"] == sliced["observers"]["l_9"]["heard_messages"]


def _tampered(tmp_path, edit):
    """A copy of the slice whose heard_l_9 has ``edit`` applied to its first teammate message in a stoppage."""
    game = tmp_path / "game"
    shutil.copytree(SLICE, game)
    lines = _heard_lines(game / "heard_l_9.txt.gz")
    k = next(i for i, (f, c, s, msg) in enumerate(lines) if int(s) > 0 and " our " in msg)
    lines[k][3] = edit(lines[k][3])
    with gzip.open(game / "heard_l_9.txt.gz", "wt", encoding="latin-1") as fh:
        fh.write("".join("\t".join(p) + "\n" for p in lines))
    return check_hear(game, observers=["l_9"])["observers"]["l_9"]


def _shift_direction(msg: str, by: int) -> str:
    head, t, direction, rest = msg.split(" ", 3)
    return f"{head} {t} {int(direction) + by} {rest}"


def test_a_wrong_direction_text_or_missing_message_is_caught(tmp_path, sliced):
    base = sliced["observers"]["l_9"]
    off = _tampered(tmp_path / "a", lambda m: _shift_direction(m, 5))
    assert off["direction_exact"] < 1.0
    assert off["determined_precision"] < 1.0 or off["candidate_recall"] < 1.0
    text = _tampered(tmp_path / "b", lambda m: m[:-3] + ("X" if m[-3] != "X" else "Y") + m[-2:])
    assert text["determined_recall"] < 1.0 or text["candidate_recall"] < 1.0
    gone = _tampered(tmp_path / "c", lambda m: m.split(" ", 2)[0] + " " + m.split(" ", 2)[1] + " referee play_on)")
    assert gone["presence_agreement"] < 1.0
    # one direction off by 1 deg still matches (the log rounds positions to 0.1 mm)
    near = _tampered(tmp_path / "d", lambda m: _shift_direction(m, 1))
    assert near["determined_precision"] == base["determined_precision"]
    assert near["direction_exact"] < 1.0


def test_read_heard_parses_each_kind(tmp_path):
    p = tmp_path / "heard_l_9.txt.gz"
    with gzip.open(p, "wt") as fh:
        fh.write('-1\t0\t-1\t(hear 0 referee kick_off_l)\n'
                 '0\t1\t0\t(hear 1 -141 our 4 "R(k<q)Y9 D")\n'
                 '8\t9\t0\t(hear 9 self "R<Km")\n'
                 '9\t9\t1\t(hear 9 online_coach_left (freeform "x"))\n')
    got = read_heard(p)
    assert [(h.kind, h.frame, h.cycle, h.stopped, h.direction, h.unum, h.text, h.line) for h in got] == [
        ("referee", -1, 0, -1, None, 0, "kick_off_l", 1), ("our", 0, 1, 0, -141, 4, "R(k<q)Y9 D", 2),
        ("self", 8, 9, 0, None, 0, "R<Km", 3), ("other", 9, 9, 1, None, 0, 'online_coach_left (freeform "x")', 4)]


@pytest.mark.parametrize("line, why", [
    ("0\t1\t0\t(hear 1 12 our 4 R)\n", "quoted"),
    ("0\t1\t0\t(hear 2 12 our 4 \"R\")\n", "not the line's cycle"),
    ("0\t1\t(hear 1 12 our 4 \"R\")\n", "frame<TAB>cycle"),
    ("0\t1\t0\t(hear 1 12 our 12 \"R\")\n", "teammate number"),
    ("x\t1\t0\t(hear 1 self \"R\")\n", "invalid literal"),
    ("0\t1\t0\t(see 1 self \"R\")\n", "not a .hear"),
])
def test_read_heard_errors_name_file_and_line(tmp_path, line, why):
    p = tmp_path / "heard_l_9.txt.gz"
    with gzip.open(p, "wt") as fh:
        fh.write('0\t1\t0\t(hear 1 self "ok")\n' + line)
    with pytest.raises(ValueError, match=rf"heard_l_9.txt.gz:2: .*{why}"):
        read_heard(p)


def test_missing_and_truncated_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="heard file not found"):
        read_heard(tmp_path / "nope.txt.gz")
    data = (SLICE / "heard_l_9.txt.gz").read_bytes()
    (tmp_path / "cut.txt.gz").write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="corrupt or truncated"):
        read_heard(tmp_path / "cut.txt.gz")


def test_observer_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="available: l_9, r_1"):
        check_hear(SLICE, observers=["l_5"])
    with pytest.raises(ValueError, match="observer must look like"):
        check_hear(SLICE, observers=["x_3"])
    with pytest.raises(FileNotFoundError, match="not a game folder"):
        check_hear(tmp_path / "none")
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="no heard_"):
        check_hear(tmp_path / "empty")


def test_heard_file_of_another_game_is_refused(tmp_path):
    game = tmp_path / "game"
    shutil.copytree(SLICE, game)
    with gzip.open(game / "heard_l_9.txt.gz", "wt") as fh:
        fh.write('0\t1\t0\t(hear 1 self "a")\n5000\t3100\t0\t(hear 3100 self "b")\n')
    with pytest.raises(ValueError, match=r"heard_l_9.txt.gz:2: frame 5000.*another game"):
        check_hear(game, observers=["l_9"])
    with gzip.open(game / "heard_l_9.txt.gz", "wt") as fh:
        fh.write('0\t7\t0\t(hear 7 self "a")\n')
    with pytest.raises(ValueError, match=r"heard_l_9.txt.gz:1: frame 0 is not cycle 7"):
        check_hear(game, observers=["l_9"])


def test_cli_json_and_errors(capsys, tmp_path):
    assert main(["rcg", "check-hear", str(SLICE), "--observers", "l_9", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert list(r["observers"]) == ["l_9"] and r["goalie"] is None
    assert r["observers"]["l_9"]["determined_precision"] >= 0.99
    assert main(["rcg", "check-hear", str(SLICE)]) == 0
    out = capsys.readouterr().out
    assert "det_rec" in out and "[goalie]" in out and "r_1" in out
    assert main(["rcg", "check-hear", str(tmp_path / "none")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("ss2d: error:") and "not a game folder" in err and err.count("\n") == 1


@pytest.mark.parametrize("game", ["game0", "game7"])
def test_full_games_reproduce_hearing(game):
    folder = shared_file("helios_games", game, "raw", "game.rcl.gz").parent.parent
    r = check_hear(folder)
    assert len(r["observers"]) == 6 and r["goalie"]["observers"] == 1
    for name in ("field", "goalie"):
        for k in METRICS:
            assert r[name][k] >= 0.99, (game, name, k, r[name][k])
    for name, m in r["observers"].items():
        assert m["direction_within_2deg"] >= 0.99, name
        for k in METRICS:
            assert m[k] >= 0.99, (game, name, k, m[k])
    assert r["field"]["heard_messages"] > 29000  # five field observers, ~1 message a frame
    assert 0.45 < r["field"]["shares"]["attention"] < 0.65 and 0.1 < r["field"]["shares"]["random"] < 0.25
