"""Our written game logs have the structure of a real rcssserver 19 log (checked with a tokenizer of this file).

The real logs are parsed here by ``_sexp`` below, not by ``ss2d_env.io.rcg``: a round trip through
our own reader would pass even where our writer and reader agree on something the server never
writes.
"""

from __future__ import annotations

import gzip
import re

import numpy as np
import pytest

from ss2d_env.core.match import MatchConfig
from ss2d_env.core.params import RCSSSERVER_SERVER_PARAM, ServerParams
from ss2d_env.core.player_types import PlayerParams, generate_player_types
from ss2d_env.io.episodes import record_game, write_episode
from ss2d_env.io.rcg import episode_frames, rcg_episodes, read_rcg, write_episode_rcg, write_rcg

from .conftest import DATA, shared_file

SLICE = DATA / "game1_first200.rcg.gz"
_TOKEN = re.compile(r'\(|\)|"[^"]*"|[^\s()"]+')


def _sexp(line: str):
    """An independent small s-expression tokenizer/parser: nested lists of atoms."""
    stack = [[]]
    for tok in _TOKEN.findall(line):
        if tok == "(":
            stack.append([])
        elif tok == ")":
            done = stack.pop()
            stack[-1].append(done)
        else:
            stack[-1].append(tok)
    assert len(stack) == 1 and len(stack[0]) == 1, f"unbalanced line {line[:60]!r}"
    return stack[0][0]


def _lines(path):
    opener = gzip.open if str(path).endswith(".gz") else open
    with opener(path, "rt") as fh:
        return fh.read().splitlines()


def _kind(line: str) -> str:
    return line if line.startswith("ULG") else line[1:].split(" ", 1)[0]


def _names(line: str) -> list[str]:
    return [item[0] for item in _sexp(line)[1:]]


def _entry_shape(entry) -> tuple:
    """((side unum) atoms... (group ...)...) -> (len(id), number of atoms, ((group, n values), ...))."""
    atoms = [t for t in entry[1:] if isinstance(t, str)]
    groups = tuple((g[0], len(g) - 1) for g in entry[1:] if isinstance(g, list))
    # atoms come before every group
    assert all(isinstance(t, str) for t in entry[1:1 + len(atoms)])
    return len(entry[0]), len(atoms), groups


def _structure(lines: list[str], show_step: int = 1) -> dict:
    kinds = [_kind(ln) for ln in lines]
    shapes, sizes = set(), set()
    shows = [ln for ln in lines if ln.startswith("(show ")][::show_step]
    for ln in shows:
        tree = _sexp(ln)
        assert tree[0] == "show" and tree[1].isdigit()
        assert tree[2][0] == ["b"] and len(tree[2]) == 5
        entries = tree[3:]
        sizes.add(len(entries))
        for e in entries:
            assert e[0][0] in ("l", "r") and 1 <= int(e[0][1]) <= 11
            shapes.add(_entry_shape(e))
    compressed = [k for i, k in enumerate(kinds) if i == 0 or k != kinds[i - 1]]
    return {"kinds": kinds, "compressed": compressed, "shapes": shapes, "sizes": sizes,
            "server_param": _names(lines[1]), "player_param": _names(lines[2]),
            "player_types": [_names(ln) for ln in lines if ln.startswith("(player_type ")]}


def _our_log(tmp_path, cycles=60, seed=3, **kw):
    ep = record_game(MatchConfig(max_cycles=cycles), seed=seed)
    path = tmp_path / "ours.rcg"
    kw.setdefault("player_types", ep.meta["player_types"])  # as write_episode_rcg passes them
    n = write_rcg(path, episode_frames(ep), teams=("A", "B"), server_param=ep.meta["params"], **kw)
    assert n == cycles
    return ep, path


def _check_same_structure(ours: dict, real: dict) -> None:
    assert ours["kinds"][:21] == real["kinds"][:21] == ["ULG6", "server_param", "player_param"] + ["player_type"] * 18
    assert ours["server_param"] == real["server_param"] and len(real["server_param"]) == 202
    assert ours["player_param"] == real["player_param"] and len(real["player_param"]) == 29
    assert len(ours["player_types"]) == len(real["player_types"]) == 18
    assert all(t == real["player_types"][0] for t in ours["player_types"] + real["player_types"])
    assert real["player_types"][0][0] == "id" and len(real["player_types"][0]) == 30
    # after the header: a play mode and the teams, then shows (play mode / team lines between them)
    assert ours["compressed"][4:7] == real["compressed"][4:7] == ["playmode", "team", "show"]
    assert set(ours["kinds"][21:]) <= set(real["kinds"][21:])
    assert ours["sizes"] == real["sizes"] == {22}
    assert ours["shapes"] <= real["shapes"], ours["shapes"] - real["shapes"]
    for _, _atoms, groups in ours["shapes"]:
        assert [g for g, _ in groups if g != "f"] == ["v", "fp", "s", "c"] and dict(groups)["c"] == 12


def test_written_log_has_the_real_slice_structure(tmp_path):
    real = _structure(_lines(SLICE))
    # the real slice itself: every player entry has (v 2) (fp 2) (s 4) [(f 2)] (c 12)
    assert real["shapes"] == {(2, 8, (("v", 2), ("fp", 2), ("s", 4), ("c", 12))),
                              (2, 8, (("v", 2), ("fp", 2), ("s", 4), ("f", 2), ("c", 12)))}
    _, path = _our_log(tmp_path, result=False)  # the slice stops before time over: no closing lines
    ours = _structure(_lines(path))
    _check_same_structure(ours, real)
    assert set(ours["kinds"]) == set(real["kinds"]) == {"ULG6", "server_param", "player_param", "player_type",
                                                         "playmode", "team", "show"}


def test_written_log_has_the_full_real_game_structure(tmp_path):
    path = shared_file("helios_games", "game1", "raw", "game.rcg.gz")
    real = _structure(_lines(path), show_step=7)
    assert real["compressed"][-4:] == ["playmode", "show", "msg", "team"]
    ep, _ = _our_log(tmp_path)
    frames = list(episode_frames(ep))
    assert frames[-1].play_mode == "time_over"  # our games end as the server's: time_over, last show, result
    out = tmp_path / "full.rcg"
    write_rcg(out, frames, teams=("A", "B"), server_param=ep.meta["params"])
    lines = _lines(out)
    ours = _structure(lines)
    _check_same_structure(ours, real)
    assert ours["compressed"][-4:] == real["compressed"][-4:]
    assert set(ours["kinds"]) == set(real["kinds"])
    real_lines = _lines(path)
    shape = re.compile(r'\(msg \d+ 1 "\(result \d{12} \S+_\d+-vs-\S+_\d+\)"\)$')
    assert shape.match(real_lines[-2]) and shape.match(lines[-2]), (real_lines[-2], lines[-2])
    assert _sexp(lines[-1])[:2] == ["team", str(frames[-1].cycle)] and len(_sexp(lines[-1])) == len(
        _sexp(real_lines[-1]))


def test_values_match_the_server_defaults_and_our_params(tmp_path):
    ep, path = _our_log(tmp_path)
    lines = _lines(path)
    sp = {item[0]: item[1] for item in _sexp(lines[1])[1:]}
    real_sp = {item[0]: item[1] for item in _sexp(_lines(SLICE)[1])[1:]}
    params = ServerParams(**ep.meta["params"])
    assert float(sp["ball_decay"]) == params.ball_decay and float(sp["visible_angle"]) == params.visible_angle
    assert sp["half_time"] == "300" and sp["game_log_version"] == "6"
    same = [k for k in sp if k not in ("game_log_dir", "text_log_dir")]
    assert all(sp[k] == real_sp[k] for k in same), [k for k in same if sp[k] != real_sp[k]]
    assert set(RCSSSERVER_SERVER_PARAM) == set(sp)
    types = [{item[0]: float(item[1]) for item in _sexp(ln)[1:]} for ln in lines if ln.startswith("(player_type")]
    assert [t["id"] for t in types] == list(range(18))
    assert types[0]["player_speed_max"] == 1.05 and types[0]["kickable_margin"] == 0.7
    assert len({t["player_decay"] for t in types}) == 18  # drawn types differ
    # the episode's own heterogeneous types: the player_type lines and each player's type in every show
    assert [t["player_decay"] for t in types] == pytest.approx([t["player_decay"] for t in ep.meta["player_types"]],
                                                              rel=1e-5)  # the log prints 6 digits
    ids = [str(i) for i in ep.meta["player_type_ids"]]
    assert ids[0] == ids[11] == "0" and len(set(ids[1:11])) == 10  # goalies type 0, field players distinct
    shows = [_sexp(ln) for ln in lines if ln.startswith("(show ")]
    assert all([e[1] for e in s[3:]] == ids for s in shows)
    assert {e[2] for s in shows for e in s[3:]} == {"0x1", "0x9"}


def _trade_offs(t: dict) -> None:
    """rcssserver's heterogeneous-type relations (player_param defaults of v19)."""
    assert t["player_speed_max"] == pytest.approx(1.05)
    d = t["dash_power_rate"] - 0.006
    assert -0.0012 - 1e-7 <= d <= 0.0008 + 1e-7
    assert t["stamina_inc_max"] == pytest.approx(45 - 6000 * d, abs=2e-3)
    d = t["player_decay"] - 0.4
    assert abs(d) <= 0.1 + 1e-6 and t["inertia_moment"] == pytest.approx(5 + 25 * d, abs=1e-4)
    d = t["kickable_margin"] - 0.7
    assert abs(d) <= 0.1 + 1e-6 and t["kick_rand"] == pytest.approx(0.1 + d, abs=1e-5)
    d = t["extra_stamina"] - 50
    assert -1e-4 <= d <= 50 + 1e-4
    assert t["effort_max"] == pytest.approx(1 - 0.004 * d, abs=1e-5)
    assert t["effort_min"] == pytest.approx(0.6 - 0.004 * d, abs=1e-5)
    assert 1.0 <= t["catchable_area_l_stretch"] <= 1.3 + 1e-6
    real_speed = 100 * t["dash_power_rate"] * t["effort_max"] / (1 - t["player_decay"])
    assert 0.75 - 1e-4 < real_speed < t["player_speed_max"] + 1e-4


def test_generated_player_types_follow_the_rule_of_the_real_types():
    real = [{item[0]: float(item[1]) for item in _sexp(ln)[1:]} for ln in _lines(SLICE)
            if ln.startswith("(player_type")]
    for t in real[1:]:
        _trade_offs(t)
    ours = generate_player_types(ServerParams(), PlayerParams(), seed=11)
    assert len(ours) == 18 and ours[0].as_dict() == {**real[0], "id": 0}
    for t in ours[1:]:
        _trade_offs(t.as_dict())
    again = generate_player_types(ServerParams(), PlayerParams(), seed=11)
    assert again == ours and generate_player_types(seed=12) != ours


def test_rewriting_the_real_slice_is_byte_identical(tmp_path):
    header, frames = read_rcg(SLICE)
    out = tmp_path / "again.rcg.gz"
    n = write_rcg(out, frames, teams=header.teams, server_param=header.server_param,
                  player_param=header.player_param, player_types=header.player_types)
    assert n == 200 and _lines(out) == _lines(SLICE)


def test_rewriting_the_full_real_game_is_byte_identical(tmp_path):
    path = shared_file("helios_games", "game1", "raw", "game.rcg.gz")
    header, frames = read_rcg(path)
    frames = list(frames)
    out = tmp_path / "again.rcg"
    write_rcg(out, frames, teams=header.teams, server_param=header.server_param, player_param=header.player_param,
              player_types=header.player_types, result=header.result)
    assert header.result == "202612131350"
    assert _lines(out) == _lines(path)


def test_write_episode_rcg_copies_a_real_logs_header_and_types(tmp_path):
    eps = rcg_episodes(SLICE)
    src = tmp_path / "ep.npz"
    write_episode(src, eps[0])
    out = tmp_path / "out.rcg"
    assert write_episode_rcg(src, out) == 199
    ours, real = _lines(out), _lines(SLICE)
    assert ours[:21] == real[:21]  # server_param, player_param and the 18 types of the real game
    s_ours, s_real = _sexp(ours[23]), _sexp(real[23])
    assert [e[1] for e in s_ours[3:]] == [e[1] for e in s_real[3:]]  # each player's type
    assert _structure(ours)["shapes"] <= _structure(real)["shapes"]


def test_write_episode_rcg_of_a_simulated_game(tmp_path):
    ep = record_game(MatchConfig(max_cycles=30), seed=5)
    src = tmp_path / "game.npz"
    write_episode(src, ep)
    out = tmp_path / "game.rcg.gz"
    assert write_episode_rcg(src, out) == 30
    assert gzip.open(out, "rt").readline() == "ULG6\n"
    header, frames = read_rcg(out)
    frames = list(frames)
    assert len(header.player_types) == 18 and len(header.server_param) == 202
    np.testing.assert_allclose(np.array([f.players[:, :2] for f in frames]), ep.arrays["pos"][1:, 1:], atol=5e-5)
    turns = np.array([f.counts[:, 2] for f in frames])
    assert (np.diff(turns, axis=0) >= 0).all() and turns[-1].sum() > 0
