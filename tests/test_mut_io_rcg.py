"""Mutation-driven tests of ``ss2d_env.io.rcg``: the line parser, the show fields, the writer's text.

Expected values come from the rcssserver 19 game-log format (``docs/rcg.md``, the real lines in
``tests/data/game1_first200.rcg.gz``: ``((l 1) 0 0x9 -49.0911 -0.0661 ... (v h 180) (fp 0 0)
(s 8000 1 1 130555) (c 0 1 269 ...))``) and from C++'s ``ostream`` number printing (6 significant
digits, integers in full), worked out by hand for each line below.
"""

from __future__ import annotations

import dataclasses
import gzip
import math

import numpy as np
import pytest

import ss2d_env
from ss2d_env.core.match import MatchConfig
from ss2d_env.core.params import ServerParams
from ss2d_env.core.referee import PLAY_MODES
from ss2d_env.io import rcg
from ss2d_env.io.episodes import record_game
from ss2d_env.io.rcg import COUNT_FIELDS, PLAYER_FIELDS, RcgError, RcgFrame, RcgHeader, read_rcg, write_rcg

C0 = "(c 0 0 0 0 0 0 0 0 0 0 0 0)"
L1 = f"((l 1) 0 0x9 -49.0911 -0.0661 -0.0365 -0.0264 -54.193 -13 (v h 180) (fp 0 0) (s 8000 1 1 130555) {C0})"


def _show(cycle, *players, ball="0 0 0 0"):
    return f"(show {cycle} ((b) {ball}) " + " ".join(players or (L1,)) + ")"


def _log(tmp_path, *lines, name="g.rcg", head="ULG6"):
    path = tmp_path / name
    text = "\n".join((head,) + lines) + "\n"
    if name.endswith(".gz"):
        path.write_bytes(gzip.compress(text.encode()))
    else:
        path.write_text(text)
    return path


def _frames(tmp_path, *lines, head="ULG6", **kw):
    header, frames = read_rcg(_log(tmp_path, *lines, head=head), **kw)
    return header, list(frames)


# ------------------------------------------------------------------------------------- _tree
def test_tree_nests_groups_and_atoms():
    assert rcg._tree("(a (b c) d)\n") == ["a", ["b", "c"], "d"]
    assert rcg._tree("  (show 1 ((b) 0 1))") == ["show", "1", [["b"], "0", "1"]]
    assert rcg._tree("()") == []
    assert rcg._tree("((((((x))))))") == [[[[[["x"]]]]]]  # 6 deep: the limit


@pytest.mark.parametrize("line, message", [
    ("x (a)", "text before the first '(': 'x'"),
    ("(a))", "unbalanced ')'"),
    ("(a (b)", "unbalanced '(' (a line cut short?)"),
    ("(a) (b)", "expected one (...) expression on the line"),
    ("(a) b", "expected one (...) expression on the line"),
    ("", "expected one (...) expression on the line"),
    ("(((((((x)))))))", "parentheses nested deeper than 6"),
])
def test_tree_errors(line, message):
    with pytest.raises(RcgError) as info:
        rcg._tree(line)
    assert str(info.value) == message


# ------------------------------------------------------------------------------------- numbers
def test_numbers_fast_and_slow_paths():
    assert rcg._nums(["1", "-2.5", "1e3"], "w") == [1.0, -2.5, 1000.0]
    assert rcg._nums(["1e308", "1e308"], "w") == [1e308, 1e308]  # the sum overflows, each value is finite
    assert rcg._ints(["7", "-3"], "w") == [7, -3]
    assert rcg._int("0x9", "w", 16) == 9 and rcg._int("0", "w", 16) == 0 and rcg._int("1f", "w", 16) == 31
    assert rcg._num("-0.5", "w") == -0.5


@pytest.mark.parametrize("fn, toks, message", [
    (rcg._nums, ["1", "1_0"], "who: not a number '1_0'"),
    (rcg._nums, ["nan"], "who: non-finite value 'nan'"),
    (rcg._nums, ["1", "1e999"], "who: non-finite value '1e999'"),
    (rcg._nums, ["-inf"], "who: non-finite value '-inf'"),
    (rcg._nums, ["x" * 30], f"who: not a number {'x' * 20!r}"),
    (rcg._nums, [["1"]], "who: expected a number, got a group"),
    (rcg._ints, ["1", "1_0"], "who: expected an integer, got '1_0'"),
    (rcg._ints, ["1.5"], "who: expected an integer, got '1.5'"),
    (rcg._ints, [["1"]], "who: expected an integer, got \"['1']\""),
    (rcg._ints, ["9" * 25 + "x"], f"who: expected an integer, got {'9' * 20!r}"),
])
def test_number_errors_name_what_and_the_token(fn, toks, message):
    with pytest.raises(RcgError) as info:
        fn(toks, "who")
    assert str(info.value) == message


# ------------------------------------------------------------------------------------- header lines
def test_params_values_are_floats_or_strings():
    tree = rcg._tree('(server_param (a 1)(b "x y")(c -2.5)(d ""))')
    assert rcg._params(tree) == {"a": 1.0, "b": "x y", "c": -2.5, "d": ""}
    for bad, message in (("(server_param (a nan))", "(server_param ...): a has a bad value 'nan'"),
                         ("(server_param (a 1_0))", "(server_param ...): a has a bad value '1_0'"),
                         ("(player_param (a (b 1)))", "(player_param ...): expected (name value) pairs, got"),
                         ("(player_param ())", "(player_param ...): expected (name value) pairs, got []"),
                         ("(player_param x)", "(player_param ...): expected (name value) pairs, got x")):
        with pytest.raises(RcgError) as info:
            rcg._params(rcg._tree(bad))
        assert str(info.value).startswith(message)


def test_team_and_playmode_lines():
    assert rcg._team(rcg._tree("(team 1 HELIOS null 2 3)")) == (("HELIOS", ""), (2, 3))
    assert rcg._team(rcg._tree("(team 9 A B 0 1 0 0 0 0)")) == (("A", "B"), (0, 1))  # with penalty counts
    assert rcg._playmode(rcg._tree("(playmode 0 kick_off_l)")) == "kick_off_l"
    with pytest.raises(RcgError, match=r"^\(team T left right score_l score_r \[4 penalty counts\]\) expected, "
                                       r"got 7 fields$"):
        rcg._team(rcg._tree("(team 1 A B 0 1 2)"))
    with pytest.raises(RcgError, match="got 6 fields"):
        rcg._team(rcg._tree("(team 1 A (B) 0 1)"))
    with pytest.raises(RcgError, match="team time: expected an integer"):
        rcg._team(rcg._tree("(team x A B 0 1)"))
    with pytest.raises(RcgError, match="team score: expected an integer, got 'one'"):
        rcg._team(rcg._tree("(team 1 A B 0 one)"))
    with pytest.raises(RcgError, match=r"^\(playmode T mode\) expected, got 2 fields$"):
        rcg._playmode(rcg._tree("(playmode 0)"))
    with pytest.raises(RcgError, match="got 3 fields"):
        rcg._playmode(rcg._tree("(playmode 0 (x))"))
    with pytest.raises(RcgError, match="playmode time: expected an integer"):
        rcg._playmode(rcg._tree("(playmode t play_on)"))


def test_msg_result_stamp():
    h = RcgHeader(version=6)
    rcg._msg(h, '(msg 6000 1 "(result 202401311200 A_1-vs-B_2)")\n')
    assert h.result == "202401311200"
    rcg._msg(h, '(msg 6000 1 "(result soon A_1-vs-B_2)")')
    assert h.result == ""
    rcg._msg(h, '(msg 3 1 "(team_graphic_l (0 0) ...)")')
    assert h.result == ""
    for bad, message in (('(msg 1 1 text")', r'^\(msg T board "text"\) expected$'), ("(msg 1 1)", "expected"),
                         ('(msg x 1 "t")', "msg time: expected an integer"),
                         ('(msg 1 y "t")', "msg board: expected an integer")):
        with pytest.raises(RcgError, match=message):
            rcg._msg(h, bad)


def test_header_lines_before_the_first_show(tmp_path):
    header, frames = _frames(
        tmp_path, '(server_param (half_time 300)(visible_distance 3)(game_log_version 6)(name "x"))',
        "(player_param (pt_max 1))", "(player_type (id 0)(player_decay 0.4))", "(player_type (id 1))", "",
        '(msg 0 1 "(result 2024 A_0-vs-B_0)")', "(team 0 A B 1 2)", "(playmode 0 kick_off_r)",
        _show(1), head="ULG5")
    assert header.version == 5
    assert header.server_param == {"half_time": 300.0, "visible_distance": 3.0, "game_log_version": 6.0, "name": "x"}
    assert header.player_param == {"pt_max": 1.0}
    assert header.player_types == [{"id": 0.0, "player_decay": 0.4}, {"id": 1.0}]
    assert header.teams == ("A", "B") and header.score == (1, 2) and header.play_mode == "kick_off_r"
    assert header.result == "2024"
    fr = frames[0]
    assert (fr.play_mode, fr.score) == ("kick_off_r", (1, 2))
    p = header.params()
    assert p.visible_distance == 3.0 and p.player_decay == 0.4
    assert p.half_time == 300 and isinstance(p.half_time, int)


def test_header_params_ignore_strings_and_unknown_names():
    h = RcgHeader(version=6, server_param={"visible_distance": 5.0, "no_such": 1.0, "ball_decay": "0.5"})
    p = h.params()
    assert p.visible_distance == 5.0
    assert p.ball_decay == type(p)().ball_decay  # a string value is not taken


@pytest.mark.parametrize("first, message", [
    ("", "line 1: empty file"), ("ULG3\n", "got 'ULG3\\n'"), ("ULG7\n", "ULG4/ULG5/ULG6"), ("ULG\n", "ULG4"),
    ("ULG55\n", "ULG4"), ("XLG5\n", "ULG4"), ("(show 1)\n", "expected a text game log header")])
def test_first_line_must_be_the_ulg_header(tmp_path, first, message):
    path = tmp_path / "g.rcg"
    path.write_text(first)
    with pytest.raises(RcgError) as info:
        read_rcg(path)
    assert str(info.value).startswith(f"{path}: line 1: ") and message in str(info.value)


@pytest.mark.parametrize("version", ["4", "5", "6"])
def test_every_text_version_is_read(tmp_path, version):
    header, frames = _frames(tmp_path, _show(1), head=f"ULG{version}")
    assert header.version == int(version) and len(frames) == 1


# ------------------------------------------------------------------------------------- shows
def test_player_fields_from_a_real_line(tmp_path):
    l2 = ("((l 2) 12 0x1 -25 -5 0.5 -0.25 20.122 29 (v l 120) (fp 10.5 -20) (s 7000 0.852481 0.9 130600) (f r 7) "
          "(c 1 2 262 3 4 263 5 6 7 8 9 10))")
    r3 = "((r 3) 3 0x1 25 5 0 0 -3.37 8 3.5 -4.5 (v h 60) (s 8000 1 1) (c 0 0 0 0 0 0 0 0 0 0 0))"
    _, frames = _frames(tmp_path, _show(7, L1, l2, r3, ball="1.5 -2 0.3 -0.4"))
    fr = frames[0]
    assert (fr.frame, fr.cycle, fr.stopped, fr.play_mode, fr.score) == (0, 7, 0, "before_kick_off", (0, 0))
    assert fr.ball.tolist() == [1.5, -2.0, 0.3, -0.4]
    f = {n: k for k, n in enumerate(PLAYER_FIELDS)}
    row = fr.players[1]
    expected = {"x": -25, "y": -5, "vx": 0.5, "vy": -0.25, "body": 20.122, "neck": 29, "view_width": 120,
                "view_high": 0, "focus_dist": 10.5, "focus_dir": -20, "stamina": 7000, "effort": 0.852481,
                "recovery": 0.9, "capacity": 130600, "type": 12, "state": 1}
    assert {n: row[f[n]] for n in PLAYER_FIELDS} == expected
    assert fr.players[0, f["state"]] == 9 and fr.players[0, f["view_high"]] == 1 and fr.players[0, f["type"]] == 0
    assert fr.counts[1].tolist() == [1, 2, 262, 3, 4, 263, 5, 6, 7, 8, 9, 10]
    assert fr.attention[1].tolist() == [1, 7] and fr.attention[0].tolist() == [-1, -1]
    assert np.isnan(fr.point[1]).all()
    r = fr.players[13]  # (r 3) is row 11 + 2
    assert r[f["x"]] == 25 and r[f["view_width"]] == 60 and r[f["focus_dist"]] == 0 and r[f["focus_dir"]] == 0
    assert r[f["stamina"]] == 8000 and np.isnan(r[f["capacity"]])  # (s ...) with 3 values: ULG5
    assert fr.point[13].tolist() == [3.5, -4.5]
    assert fr.counts[13].tolist() == [0] * 11 + [-1]  # ULG5 has no change_focus counter
    absent = [i for i in range(22) if i not in (0, 1, 13)]
    assert np.isnan(fr.players[absent]).all() and (fr.counts[absent] == -1).all()
    assert fr.counts.shape == (22, len(COUNT_FIELDS)) and fr.attention.dtype == np.int16


def _bad_show(tmp_path, player_or_show, message, *, whole=False):
    line = player_or_show if whole else _show(3, player_or_show)
    path = _log(tmp_path, "(playmode 0 play_on)", line)
    with pytest.raises(RcgError) as info:
        list(read_rcg(path)[1])
    text = str(info.value)
    assert text.startswith(f"{path}: line 3: "), text
    assert message in text, text


S = "(v h 90) (s 8000 1 1 130600)"


@pytest.mark.parametrize("player, message", [
    (f"((l) 0 0 1 2 0 0 0 0 {S})", "player id must be (side unum), got ['l']"),
    (f"((l (1)) 0 0 1 2 0 0 0 0 {S})", "player id must be (side unum)"),
    (f"((x 1) 0 0 1 2 0 0 0 0 {S})", "player side must be l or r, got 'x'"),
    (f"((l one) 0 0 1 2 0 0 0 0 {S})", "player (l one) number: expected an integer"),
    (f"((l 0) 0 0 1 2 0 0 0 0 {S})", "player (l 0): number outside 1..11"),
    (f"((r 12) 0 0 1 2 0 0 0 0 {S})", "player (r 12): number outside 1..11"),
    (f"((l 1) 0 0 1 2 0 0 0 {S})", "player (l 1): needs type state x y vx vy body neck [point_x point_y], got 7"),
    (f"((l 1) 0 0 1 2 0 0 0 0 1 {S})", "got 9 fields"),
    (f"((l 1) -1 0 1 2 0 0 0 0 {S})", "player (l 1): player type -1 outside 0..999"),
    (f"((l 1) 1000 0 1 2 0 0 0 0 {S})", "player type 1000 outside 0..999"),
    (f"((l 1) 0 0x100000000 1 2 0 0 0 0 {S})", "player (l 1): state '0x100000000' outside 32 bits"),
    (f"((l 1) 0 -0x1 1 2 0 0 0 0 {S})", "state '-0x1' outside 32 bits"),
    (f"((l 1) 0 0 1 2 0 0 0 nan {S})", "player (l 1): non-finite value 'nan'"),
    (f"((l 1) 0 0 1 2 0 0 0 0 {S} x)", "player (l 1): unexpected text after the player's groups"),
    (f"((l 1) 0 0 1 2 0 0 0 0 {S} ())", "unexpected text after the player's groups"),
    (f"((l 1) 0 0 1 2 0 0 0 0 {S} (zz 1))", "player (l 1): unknown group (zz ...)"),
    ("((l 1) 0 0 1 2 0 0 0 0 (s 8000 1 1 130600) (v h 90))", "player (l 1): group (v ...) out of order or repeated"),
    ("((l 1) 0 0 1 2 0 0 0 0 (v h 90) (v h 90) (s 1 1 1))", "group (v ...) out of order or repeated"),
    ("((l 1) 0 0 1 2 0 0 0 0 (v h) (s 1 1 1))", "player (l 1): (v ...) needs 2 values, got 1"),
    ("((l 1) 0 0 1 2 0 0 0 0 (v h 90) (s 1 1))", "(s ...) needs 3 or 4 values, got 2"),
    ("((l 1) 0 0 1 2 0 0 0 0 (v h 90) (s 1 1 1) (c 1))", "(c ...) needs 11 or 12 values, got 1"),
    ("((l 1) 0 0 1 2 0 0 0 0 (v m 90) (s 1 1 1))", "player (l 1): view quality must be h or l, got 'm'"),
    ("((l 1) 0 0 1 2 0 0 0 0 (v h 90) (s 1 1 1) (f x 1))", "player (l 1): attention side must be l or r, got 'x'"),
    ("((l 1) 0 0 1 2 0 0 0 0 (v h 90) (s 1 1 1) (f l 12))", "player (l 1): attention target number 12 outside 1..11"),
    ("((l 1) 0 0 1 2 0 0 0 0 (v h 90) (s 1 1 1) (f l 0))", "attention target number 0 outside 1..11"),
    ("((l 1) 0 0 1 2 0 0 0 0 (v h 90) (s 1 1 1) (c 0 0 0 0 0 0 0 0 0 0 -1))",
     "player (l 1): command counter outside 0..2^31"),
    ("((l 1) 0 0 1 2 0 0 0 0 (v h 90) (s 1 1 1) (c 0 0 0 0 0 0 0 0 0 0 2147483648))", "outside 0..2^31"),
    ("((l 1) 0 0 1 2 0 0 0 0 (v h 90))", "player (l 1): needs the (v quality width) and (s stamina effort"),
    ("((l 1) 0 0 1 2 0 0 0 0 (s 1 1 1))", "needs the (v quality width)"),
])
def test_bad_player_entries_name_the_player_and_line(tmp_path, player, message):
    _bad_show(tmp_path, player, message)


def test_edge_values_of_a_player_are_accepted(tmp_path):
    p = ("((r 11) 999 0xffffffff 1 2 0 0 0 0 (v l 90) (s 1 1 1) (f l 11) "
         "(c 0 0 0 0 0 0 0 0 0 0 2147483647 0))")
    _, frames = _frames(tmp_path, _show(2147483647, "((l 1) 0 0 1 2 0 0 0 0 (v h 90) (s 1 1 1) (f r 1))", p))
    fr = frames[0]
    assert fr.cycle == 2 ** 31 - 1
    assert fr.players[21, 14] == 999 and fr.players[21, 15] == 2 ** 32 - 1
    assert fr.attention[21].tolist() == [0, 11] and fr.attention[0].tolist() == [1, 1]
    assert fr.counts[21, 10] == 2 ** 31 - 1


@pytest.mark.parametrize("show, message", [
    ("(show 3)", "(show T ((b) ...) ((l 1) ...) ...) expected"),
    ("(show (3) ((b) 0 0 0 0))", "(show T ((b) ...)"),
    (f"(show -1 ((b) 0 0 0 0) {L1})", "show time -1 outside 0..2^31"),
    (f"(show 2147483648 ((b) 0 0 0 0) {L1})", "show time 2147483648 outside 0..2^31"),
    (f"(show 3 ((b) 0 0 0 0) ((b) 0 0 0 0) {L1})", "show 3: two balls"),
    (f"(show 3 ((b) 0 0 0) {L1})", "show 3: ball needs ((b) x y vx vy), got 3 fields"),
    (f"(show 3 ((b) 0 0 0 inf) {L1})", "show 3 ball: non-finite value 'inf'"),
    (f"(show 3 {L1})", "show 3 has no ball '((b) x y vx vy)'"),
    ("(show 3 ((b) 0 0 0 0))", "show 3 has no player entries"),
    (f"(show 3 ((b) 0 0 0 0) {L1} {L1})", "player (l 1) appears twice"),
    (f"(show 3 ((b) 0 0 0 0) x {L1})", "show 3: unexpected field 'x'"),
    (f"(show 3 ((b) 0 0 0 0) () {L1})", "show 3: unexpected field '[]'"),
    (f"(show 3 ((b) 0 0 0 0) (zz 1) {L1})", "show 3: unknown field (zz ...)"),
])
def test_bad_shows_name_the_cycle_and_line(tmp_path, show, message):
    _bad_show(tmp_path, show, message, whole=True)


def test_more_than_22_players_is_refused(tmp_path):
    players = [f"((l {u}) 0 0 1 2 0 0 0 0 {S})" for u in range(1, 12)]
    players += [f"((r {u}) 0 0 1 2 0 0 0 0 {S})" for u in range(1, 12)]
    _, frames = _frames(tmp_path, _show(1, *players))
    assert not np.isnan(frames[0].players[:, 0]).any()
    _bad_show(tmp_path, "(show 3 ((b) 0 0 0 0) " + " ".join(players + [players[0]]) + ")",
              "show 3: more than 22 players", whole=True)


def test_monitor_fields_pm_and_tm_are_skipped(tmp_path):
    _, frames = _frames(tmp_path, f"(show 5 (pm 2) (tm A B 0 0) ((b) 1 2 3 4) {L1})")
    assert frames[0].cycle == 5 and frames[0].ball.tolist() == [1, 2, 3, 4]


# ------------------------------------------------------------------------------------- the stream
def test_stoppage_shows_are_numbered_and_modes_and_scores_follow_their_lines(tmp_path):
    header, frames = _frames(
        tmp_path, "(playmode 0 before_kick_off)", _show(0), _show(0), "(playmode 0 kick_off_l)", _show(0), "",
        _show(1), "(team 1 A B 1 0)", '(msg 1 1 "hello")', _show(2), _show(2), "(server_param (x 1))",
        "(player_param (y 2))", "(player_type (id 0))", _show(5))
    got = [(f.frame, f.cycle, f.stopped, f.play_mode, f.score) for f in frames]
    assert got == [(0, 0, 0, "before_kick_off", (0, 0)), (1, 0, 1, "before_kick_off", (0, 0)),
                   (2, 0, 2, "kick_off_l", (0, 0)), (3, 1, 0, "kick_off_l", (0, 0)), (4, 2, 0, "kick_off_l", (1, 0)),
                   (5, 2, 1, "kick_off_l", (1, 0)), (6, 5, 0, "kick_off_l", (1, 0))]
    assert header.teams == ("A", "B")
    assert header.server_param == {}  # a param line after the first show is checked, not taken


def test_errors_after_the_first_show_name_their_line_and_tolerant_skips_them(tmp_path):
    lines = ("(playmode 0 play_on)", _show(1), "(bogus 1)", "(show 2 ((b) 0 0 0 0)", _show(3), "(team x)",
             "(server_param (a nan))", "(playmode 4)", _show(4))
    path = _log(tmp_path, *lines)
    with pytest.raises(RcgError, match=rf"^{path}: line 4: unknown line '\(bogus 1\)"):
        list(read_rcg(path)[1])
    stats = {}
    _, frames = read_rcg(path, tolerant=True, stats=stats)
    assert [f.cycle for f in frames] == [1, 3, 4]
    assert stats == {"bad_lines": 4}  # bogus, cut show, team, playmode; the param line is only parsed
    lines2 = ("(playmode 0 play_on)", _show(1), "(team 1 A B 0 0", _show(2))
    with pytest.raises(RcgError, match=r"line 4: unbalanced '\('"):
        list(read_rcg(_log(tmp_path, *lines2, name="h.rcg"))[1])


def test_bad_header_lines_name_their_line_and_tolerant_counts_them(tmp_path):
    lines = ("(server_param (a 1))", "(team 0 A B x 0)", "(bogus)", "noise", "(playmode 0 play_on)", _show(1))
    path = _log(tmp_path, *lines)
    with pytest.raises(RcgError, match=rf"^{path}: line 3: team score"):
        read_rcg(path)
    stats = {"bad_lines": 2}
    header, frames = read_rcg(path, tolerant=True, stats=stats)
    assert stats["bad_lines"] == 2 + 3 and header.play_mode == "play_on" and len(list(frames)) == 1
    header, frames = read_rcg(path, tolerant=True)  # without a stats dict: still read
    assert len(list(frames)) == 1


def test_gzip_logs_and_a_log_without_shows(tmp_path):
    lines = ("(playmode 0 play_on)", _show(1), _show(2))
    header, frames = read_rcg(_log(tmp_path, *lines, name="g.rcg.gz"))
    assert [f.cycle for f in frames] == [1, 2]
    header, frames = read_rcg(_log(tmp_path, "(team 0 A B 0 0)", name="e.rcg"))
    assert header.teams == ("A", "B") and list(frames) == []


def test_corrupt_gzip_in_the_header_names_line_1(tmp_path):
    path = tmp_path / "bad.rcg.gz"
    path.write_bytes(b"\x1f\x8b" + b"\x00" * 30)
    with pytest.raises(RcgError, match=rf"^{path}: (line 1: corrupt or truncated file|corrupt or truncated)"):
        read_rcg(path)


# ------------------------------------------------------------------------------------- writing
@pytest.mark.parametrize("value, text", [
    (True, "1"), (np.bool_(False), "0"), (7, "7"), (np.int64(-3), "-3"), (3.0, "3"), (-0.0, "-0"), (0.0, "0"),
    (0.1, "0.1"), (1234567.0, "1234567"), (1234567.5, "1.23457e+06"), (1e15, "1e+15"), (-2.5e-5, "-2.5e-05"),
    (np.float32(0.5), "0.5"), (999999999999999.0, "999999999999999")])
def test_num_text_prints_like_ostream(value, text):
    assert rcg._num_text(value) == text


def test_param_line_and_team_names():
    assert rcg._param_line("server_param", {"a": 1.0, "b": "x", "c": 0.25, "d": True}) == \
        '(server_param (a 1)(b "x")(c 0.25)(d 1))'
    assert rcg._team_name("my team(1)") == "my_team_1_"
    assert rcg._team_name('a"b\tc') == "a_b_c"
    assert rcg._team_name("") == "null"
    assert rcg._team_name("HELIOS2024") == "HELIOS2024"


def test_quantize_and_fmt():
    assert rcg._fmt(rcg._quantize([0.00016, -1.23456789, 52.5], 1e-4)) == ["0.0002", "-1.2346", "52.5"]
    assert rcg._fmt(rcg._quantize([12.34567], 1e-3)) == ["12.346"]
    assert rcg._fmt([123456.7]) == ["123457"]


def _frame(**kw):
    players = np.full((22, len(PLAYER_FIELDS)), np.nan)
    players[0] = [-49.09114, -0.06606, -0.0365, -0.02641, -54.1934, -13.0, 180.0, 1.0, 0.0, 0.0,
                  8000.0, 1.0, 1.0, 130555.0, 0, 9]
    base = dict(frame=0, cycle=1, stopped=0, play_mode="kick_off_l", score=(0, 0),
                ball=np.array([0.0, 0.0, 0.0, 0.0]), players=players)
    return RcgFrame(**{**base, **kw})


def test_show_line_of_the_real_goalie_entry():
    c = np.full((22, 12), -1)
    c[0] = [0, 1, 269, 0, 1, 271, 1, 1, 0, 0, 1, 0]
    real = L1.replace(C0, "(c 0 1 269 0 1 271 1 1 0 0 1 0)")
    assert rcg._show_line(_frame(counts=c)) == f"(show 1 ((b) 0 0 0 0) {real})"


def test_show_line_defaults_arm_attention_and_low_quality():
    players = np.full((22, len(PLAYER_FIELDS)), np.nan)
    players[12, 0:2] = [1.0, -2.0]  # (r 2): only a position; the rest take the logged defaults
    players[20, :] = [3, 4, 0, 0, 190, 0, 60, 0, 5.5, -10, 1, 2, 3, 4, 17, 0]
    point = np.full((22, 2), np.nan)
    point[20] = [10.00004, -3.2]
    att = np.full((22, 2), -1)
    att[20] = [0, 4]
    att[12] = [1, 12]  # out of range: not written
    fr = _frame(players=players, point=point, attention=att, ball=np.array([1.23456, np.nan, 0, -0.5]))
    fr.counts = None
    line = rcg._show_line(fr)
    assert line == ("(show 1 ((b) 1.2346 0 0 -0.5)"
                    f" ((r 2) 0 0x1 1 -2 0 0 0 0 (v h 90) (fp 0 0) (s 8000 1 1 130600) {C0})"
                    " ((r 10) 17 0 3 4 0 0 190 0 10 -3.2 (v l 60) (fp 5.5 -10) (s 1 2 3 4) (f l 4) "
                    f"{C0}))")


def test_show_line_counters_clip_negatives_and_all_negative_rows_are_zeros():
    players = np.full((22, len(PLAYER_FIELDS)), np.nan)
    players[[1, 2], 0:2] = 0.0
    c = np.full((22, 12), -1)
    c[2] = [3] * 11 + [-1]  # a ULG5 row: no change_focus counter
    line = rcg._show_line(_frame(players=players, counts=c))
    assert f"((l 2) 0 0x1 0 0 0 0 0 0 (v h 90) (fp 0 0) (s 8000 1 1 130600) {C0})" in line
    assert "((l 3) 0 0x1 0 0 0 0 0 0 (v h 90) (fp 0 0) (s 8000 1 1 130600) (c 3 3 3 3 3 3 3 3 3 3 3 0))" in line


def test_write_rcg_takes_server_params_as_a_dataclass(tmp_path):
    path = tmp_path / "p.rcg"
    write_rcg(path, [_frame()], server_param=ServerParams(visible_distance=4.5))
    assert "(visible_distance 4.5)" in path.read_text().splitlines()[1]


def test_write_rcg_lines_in_the_servers_order(tmp_path):
    frames = [_frame(cycle=0, play_mode="before_kick_off"), _frame(cycle=1, play_mode="kick_off_l"),
              _frame(cycle=2, play_mode="kick_off_l"), _frame(cycle=3, play_mode="play_on", score=(1, 0)),
              _frame(cycle=4, play_mode="not_a_mode", score=(1, 0)), _frame(cycle=5, play_mode="time_over",
                                                                            score=(1, 2))]
    path = tmp_path / "out.rcg"
    n = write_rcg(path, frames, teams=("My Team", ""), seed=3, result="202601011200")
    assert n == 6
    lines = path.read_text().splitlines()
    assert lines[0] == "ULG6"
    assert lines[1].startswith("(server_param ") and lines[2].startswith("(player_param ")
    assert all(ln.startswith("(player_type (id ") for ln in lines[3:21]) and not lines[21].startswith("(player_type")
    assert "(random_seed 3)" in lines[2]
    events = [ln for ln in lines[21:] if not ln.startswith("(show ")]
    assert events == ["(playmode 0 before_kick_off)", "(team 0 My_Team null 0 0)", "(playmode 1 kick_off_l)",
                      "(playmode 3 play_on)", "(team 3 My_Team null 1 0)", "(playmode 5 time_over)",
                      "(team 5 My_Team null 1 2)",
                      '(msg 5 1 "(result 202601011200 My_Team_1-vs-null_2)")', "(team 5 My_Team null 1 2)"]
    assert [ln.split()[1] for ln in lines if ln.startswith("(show ")] == ["0", "1", "2", "3", "4", "5"]
    header, back = read_rcg(path)
    back = list(back)
    assert header.result == "202601011200" and header.teams == ("My_Team", "")
    assert [f.play_mode for f in back] == ["before_kick_off", "kick_off_l", "kick_off_l", "play_on", "play_on",
                                           "time_over"]
    assert back[-1].score == (1, 2)
    assert back[0].players[0, 0] == -49.0911 and back[0].players[0, 4] == -54.193


def test_write_rcg_closing_lines_only_at_time_over_or_when_asked(tmp_path):
    path = tmp_path / "a.rcg"
    write_rcg(path, [_frame(cycle=1, play_mode="play_on")])
    assert "(msg " not in path.read_text()
    write_rcg(path, [_frame(cycle=1, play_mode="time_over")])
    last = path.read_text().splitlines()[-2:]
    assert last[0].startswith('(msg 1 1 "(result ') and last[0].endswith(' TeamA_0-vs-TeamB_0)")')
    stamp = last[0].split()[4]
    assert stamp.isdigit() and len(stamp) == 12  # %Y%m%d%H%M
    assert last[1] == "(team 1 TeamA TeamB 0 0)"
    write_rcg(path, [_frame(cycle=1, play_mode="time_over")], result=False)
    assert "(msg " not in path.read_text()
    write_rcg(path, [_frame(cycle=4, play_mode="play_on")], result=True)
    assert path.read_text().splitlines()[-2].startswith('(msg 4 1 "(result ')
    assert write_rcg(path, [], result=True) == 0
    assert "(msg " not in path.read_text() and "(show " not in path.read_text()


def test_write_rcg_gzip_is_deterministic_and_readable(tmp_path):
    a, b = tmp_path / "a.rcg.gz", tmp_path / "b.rcg.gz"
    write_rcg(a, [_frame()], seed=1)
    write_rcg(b, [_frame()], seed=1)
    assert a.read_bytes()[:2] == b"\x1f\x8b" and a.read_bytes() == b.read_bytes()  # mtime 0
    plain = gzip.decompress(a.read_bytes()).decode()
    assert plain.startswith("ULG6\n(server_param ") and plain.endswith(")\n")
    assert len(list(read_rcg(a)[1])) == 1


def test_write_rcg_player_param_and_given_types(tmp_path):
    path = tmp_path / "t.rcg"
    types = [{"id": 0, "player_decay": 0.4}, {"player_decay": 0.45, "not_a_field": 1}]
    write_rcg(path, [_frame()], player_param={"pt_max": 3, "not_a_param": 9}, player_types=types,
              server_param={"visible_distance": 4.0})
    header, _ = read_rcg(path)
    assert header.player_param["pt_max"] == 3 and "not_a_param" not in header.player_param
    assert len(header.player_types) == 2
    assert header.player_types[0]["player_decay"] == 0.4 and header.player_types[1]["player_decay"] == 0.45
    assert header.player_types[1]["id"] == 1 and "not_a_field" not in header.player_types[1]
    assert header.server_param["visible_distance"] == 4.0


# ------------------------------------------------------------------------------------- episodes
class _Ep:
    """An episode-like object made by hand: 3 cycles of a still game, then turns and view changes."""

    def __init__(self, meta=None):
        n = 4
        self.arrays = {"pos": np.zeros((n, 23, 2)), "vel": np.zeros((n, 23, 2)), "body": np.zeros((n, 23)),
                       "neck": np.zeros((n, 23)), "view_width": np.ones((n, 23), np.int8),
                       "focus": np.zeros((n, 23, 2)), "play_mode": np.array([0, 2, 1, 1], np.int8),
                       "score": np.array([[0, 0], [0, 0], [0, 0], [1, 0]], np.int16)}
        a = self.arrays
        a["pos"][:, 1:, 0] = np.arange(1, 23)
        a["pos"][:, 0] = [5.0, -6.0]
        a["vel"][:, 0] = [0.5, 0.25]
        a["body"][2:, 3] = 3 * math.pi / 2  # player l3 turns to 270 deg = -90 deg, at cycle 2
        a["vel"][:, 1:, 1] = -0.5
        a["neck"][2:, 4] = math.radians(20)  # l4 turns its neck at cycles 2 and 3
        a["neck"][3:, 4] = math.radians(45)
        a["view_width"][2:, 12] = 2  # r1 goes wide at cycle 2
        a["view_width"][3:, 12] = 0  # then narrow at 3
        a["focus"][2:, 22] = [5.0, 0.0]  # r11 changes its focus at cycles 2 and 3
        a["focus"][3:, 22] = [10.0, math.radians(-20)]
        self.meta = meta or {}


def test_episode_frames_by_hand():
    frames = list(rcg.episode_frames(_Ep({"player_type_ids": list(range(22))})))
    assert [(f.frame, f.cycle, f.stopped, f.play_mode, f.score) for f in frames] == [
        (0, 1, 0, "kick_off_l", (0, 0)), (1, 2, 0, "play_on", (0, 0)), (2, 3, 0, "play_on", (1, 0))]
    f = {n: k for k, n in enumerate(PLAYER_FIELDS)}
    c = {n: k for k, n in enumerate(COUNT_FIELDS)}
    last = frames[-1]
    assert last.ball.tolist() == [5.0, -6.0, 0.5, 0.25]
    assert last.players[:, f["x"]].tolist() == list(range(1, 23))
    assert last.players[2, f["body"]] == pytest.approx(-90.0)
    assert last.players[3, f["neck"]] == pytest.approx(45.0)
    assert last.players[11, f["view_width"]] == 60.0 and frames[1].players[11, f["view_width"]] == 180.0
    assert frames[0].players[11, f["view_width"]] == 120.0
    assert last.players[21, f["focus_dist"]] == 10.0 and last.players[21, f["focus_dir"]] == pytest.approx(-20.0)
    assert (last.players[:, f["view_high"]] == 1).all()
    assert last.players[:, f["type"]].tolist() == list(range(22))
    assert last.players[:, f["state"]].tolist() == [9] + [1] * 10 + [9] + [1] * 10
    assert last.players[0, 10:14].tolist() == [8000.0, 1.0, 1.0, 130600.0]
    assert last.players[:, f["vx"]].tolist() == [0.0] * 22 and last.players[:, f["vy"]].tolist() == [-0.5] * 22
    assert last.players.dtype == np.float64 and np.issubdtype(last.counts.dtype, np.integer)
    assert last.counts[2, c["turn"]] == 1 and last.counts[3, c["turn_neck"]] == 2  # counters add up
    assert last.counts[11, c["change_view"]] == 2 and frames[1].counts[11, c["change_view"]] == 1
    assert last.counts[21, c["change_focus"]] == 2 and frames[1].counts[21, c["change_focus"]] == 1
    assert last.counts.sum() == 7 and frames[0].counts.sum() == 0
    assert frames[0].counts is not frames[1].counts  # each frame keeps its own counters


def test_episode_frames_of_an_object_without_meta():
    class Bare:
        """Only the arrays of an episode."""

        arrays = _Ep().arrays

    frames = list(rcg.episode_frames(Bare()))
    assert len(frames) == 3 and (frames[0].players[:, 14] == 0).all()


def test_episode_frames_types_default_to_zero():
    for meta in ({}, {"player_type_ids": [1, 2]}, {"player_type_ids": None}):
        frames = list(rcg.episode_frames(_Ep(meta)))
        assert (frames[0].players[:, 14] == 0).all()


def test_rcg_episodes_splits_halves_and_parts(tmp_path):
    lines = ['(server_param (half_time 300))', "(player_param (pt_max 2))", "(team 0 HL HR 0 0)",
             "(playmode 0 play_on)"]
    p2 = "((l 2) 4 0x1 -1 2 0.5 0.25 90 -45 (v h 60) (fp 3 10) (s 8000 1 1 130600))"
    p3 = "((l 3) 0 0x1 -1 2 0.5 0.25 90 -45 (v h 120) (s 8000 1 1 130600))"
    for cyc in range(2998, 3004):  # the second half starts after cycle half_time * 10 = 3000
        if cyc == 3002:
            lines.append("(playmode 3002 foul_charge_l)")
        if cyc == 3003:
            lines.append("(team 3003 HL HR 1 2)")
        lines.append(_show(cyc, L1, p2.replace(" 4 0x1", " 5 0x1") if cyc == 2999 else p2, p3,
                           ball=f"{cyc - 2997} 0 0.1 0"))
    path = _log(tmp_path, *lines)
    eps = rcg.rcg_episodes(path, seed=5, halves=True)
    assert [e.meta["frames"] for e in eps] == [[0, 3], [3, 6]]
    assert [e.meta["cycles"] for e in eps] == [2, 2]
    assert [e.meta["sensor_seed"] for e in eps] == [5, 6] and [e.meta["game_index"] for e in eps] == [0, 1]
    a = eps[1].arrays
    assert a["pos"][:, 0, 0].tolist() == [4, 5, 6] and a["vel"][0, 0].tolist() == [0.1, 0]
    assert a["pos"][0, 2].tolist() == [-1, 2] and a["vel"][0, 2].tolist() == [0.5, 0.25]
    assert a["body"][0, 2] == pytest.approx(math.pi / 2) and a["neck"][0, 2] == pytest.approx(-math.pi / 4)
    assert a["view_width"][0, 1] == 2 and a["view_width"][0, 2] == 0 and a["view_width"][0, 3] == 1
    assert a["view_width"][0, 4] == 1  # absent player: normal
    assert a["focus"][0, 2].tolist() == pytest.approx([3, math.radians(10)])
    assert not a["saw"][:, 0].any()
    # the see counters start at 0 in each piece: narrow every cycle, normal every 2nd, wide every 3rd
    assert a["saw"][:, 2].tolist() == [True] * 3 and a["saw"][:, 1].tolist() == [False, False, True]
    assert a["saw"][:, 3].tolist() == [False, True, False] and a["saw"][:, 4].tolist() == [False, True, False]
    assert eps[0].arrays["saw"][:, 1].tolist() == [False, False, True]
    assert [PLAY_MODES[m] for m in a["play_mode"]] == ["play_on", "foul_charge_l", "foul_charge_l"]  # a mode we play
    assert a["score"].tolist() == [[0, 0], [0, 0], [1, 2]]
    m = eps[1].meta
    assert m["final_score"] == [1, 2] and m["team_names"] == ["HL", "HR"] and m["teams"] == ["rcg", "rcg"]
    assert m["sensor_mode"] == "quantize" and m["source"] == str(path) and m["version"] == 1
    assert m["rcg_server_param"] == {"half_time": 300.0} and m["rcg_player_param"] == {"pt_max": 2.0}
    assert m["player_types"] == [] and m["params"]["half_time"] == 300 and m["seed"] == 5
    assert eps[0].meta["player_type_ids"] == [0, 4] + [0] * 20  # the first frame's; absent players 0
    assert eps[0].meta["final_score"] == [0, 0] and m["package_version"] == ss2d_env.__version__
    # the same array kinds as a simulated game without communication (a real log's hearing is not in it)
    simulated = record_game(MatchConfig(max_cycles=2, communication=False), seed=0).arrays
    assert {k: v.dtype for k, v in a.items()} == {k: v.dtype for k, v in simulated.items()}
    assert [e.meta["frames"] for e in rcg.rcg_episodes(path, halves=True, parts=3)] == [[i, i + 1] for i in range(6)]
    one = rcg.rcg_episodes(path)
    assert one[0].meta["seed"] == 0 and one[0].meta["sensor_seed"] == 0 and one[0].meta["frames"] == [0, 6]
    parts = rcg.rcg_episodes(path, parts=3)
    assert [e.meta["frames"] for e in parts] == [[0, 2], [2, 4], [4, 6]]
    with pytest.raises(RcgError, match="no shows"):
        rcg.rcg_episodes(_log(tmp_path, "(playmode 0 play_on)", name="empty.rcg"))


def test_rcg_episodes_half_time_defaults_to_300_s(tmp_path):
    lines = ["(playmode 0 play_on)"] + [_show(c) for c in (2999, 3000, 3001, 3005)]
    eps = rcg.rcg_episodes(_log(tmp_path, *lines), halves=True)
    assert [e.meta["frames"] for e in eps] == [[0, 2], [2, 4]]  # after cycle 3000 (not 3010)


def test_rcg_episodes_halves_at_the_logged_half_time(tmp_path):
    lines = ["(server_param (half_time 200))", "(playmode 0 play_on)"] + [_show(c) for c in (1999, 2000, 2001, 2003)]
    eps = rcg.rcg_episodes(_log(tmp_path, *lines), halves=True)
    assert [e.meta["frames"] for e in eps] == [[0, 2], [2, 4]]  # after cycle 200 * 10 = 2000


def test_rcg_episodes_halves_of_a_first_half_log(tmp_path):
    eps = rcg.rcg_episodes(_log(tmp_path, "(playmode 0 play_on)", _show(1), _show(2)), halves=True)
    assert [e.meta["frames"] for e in eps] == [[0, 2]]


def test_msg_result_stamp_is_the_first_word():
    h = RcgHeader(version=6)
    rcg._msg(h, '(msg 6000 1 "(result 202401311200 A_1-vs-B_2 (extra) words)")')
    assert h.result == "202401311200"


def _episode_file(tmp_path, **meta_changes):
    from ss2d_env.io.episodes import write_episode

    e = record_game(MatchConfig(max_cycles=3), seed=1)
    meta = {**e.meta, **meta_changes}
    meta = {k: v for k, v in meta.items() if v is not _DROP}
    path = tmp_path / "game_00000.npz"
    write_episode(path, type(e)(e.arrays, meta))
    return path


_DROP = object()


@pytest.mark.parametrize("changes, teams, seed", [
    ({"team_names": ["Us", "Them"], "seed": 3}, ("Us", "Them"), 3),
    ({"team_names": _DROP, "seed": _DROP}, ("TeamA", "TeamB"), 0),
    ({"team_names": ["A", "B", "C"], "seed": None}, ("TeamA", "TeamB"), 0),
    ({"team_names": [], "seed": 0}, ("TeamA", "TeamB"), 0),
])
def test_write_episode_rcg_teams_and_seed_from_the_meta(tmp_path, changes, teams, seed):
    path = _episode_file(tmp_path, **changes)
    out = tmp_path / "out.rcg"
    assert rcg.write_episode_rcg(path, out) == 3
    header, frames = read_rcg(out)
    assert header.teams == teams and header.player_param["random_seed"] == seed
    assert [f.cycle for f in frames] == [1, 2, 3]


def test_write_episode_rcg_params_override_the_logged_server_param(tmp_path):
    params = dataclasses.asdict(ServerParams(visible_distance=4.5))
    path = _episode_file(tmp_path, params=params,
                         rcg_server_param={"visible_distance": 9.0, "coach_port": 7001.0})
    rcg.write_episode_rcg(path, tmp_path / "out.rcg")
    header, _ = read_rcg(tmp_path / "out.rcg")
    assert header.server_param["visible_distance"] == 4.5 and header.server_param["coach_port"] == 7001.0
