"""Team styles fitted from real logs: the fit (known answers), the file checks, the match playing them, the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ss2d_env.cli import main
from ss2d_env.core.match import Match, MatchConfig
from ss2d_env.core.params import ServerParams
from ss2d_env.core.teams.fitted import (
    KICK_OFF,
    MODE_GROUPS,
    OPP_SET_PLAY,
    OWN_SET_PLAY,
    PLAY_ON,
    bilinear,
    load_style,
    mode_group,
)
from ss2d_env.core.teams.scripted import ScriptedTeam, TeamPair
from ss2d_env.realgames.style_fit import GRID, TAKE_CYCLES, fit_style, write_style
from ss2d_env.realgames.team_frames import GameFrames, load_games, side_view, team_sides

DATA = Path(__file__).parent / "data"
P = ServerParams()


# ------------------------------------------------------------------------------------------ known answers

def test_bilinear_is_exact_on_a_linear_table_and_clamps_outside():
    xs, ys = np.linspace(-10, 10, 5), np.linspace(-4, 4, 3)  # dx 5, dy 4
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    table = np.stack([2 * gx + 3 * gy + 1, -gx], axis=-1)  # (5, 3, 2)
    # inside: 2 * 1.5 + 3 * (-1) + 1 = 1; -1.5
    assert bilinear(table, -10, 5, -4, 4, 1.5, -1.0) == pytest.approx([1.0, -1.5])
    # a node
    assert bilinear(table, -10, 5, -4, 4, 5.0, 4.0) == pytest.approx([2 * 5 + 12 + 1, -5])
    # outside the grid: the edge value (x clamped to 10, y to -4): 20 - 12 + 1
    assert bilinear(table, -10, 5, -4, 4, 99.0, -99.0) == pytest.approx([9.0, -10.0])


@pytest.mark.parametrize("mode, side, group", [
    ("play_on", 0, PLAY_ON), ("drop_ball", 1, PLAY_ON),
    ("kick_in_l", 0, OWN_SET_PLAY), ("kick_in_l", 1, OPP_SET_PLAY), ("corner_kick_r", 1, OWN_SET_PLAY),
    ("goal_kick_r", 0, OPP_SET_PLAY), ("free_kick_l", 0, OWN_SET_PLAY), ("indirect_free_kick_r", 1, OWN_SET_PLAY),
    # the suffix of an offence names who committed it: the other side takes the free kick
    ("foul_charge_l", 0, OPP_SET_PLAY), ("foul_charge_l", 1, OWN_SET_PLAY), ("offside_r", 0, OWN_SET_PLAY),
    ("back_pass_l", 1, OWN_SET_PLAY),
    ("kick_off_l", 1, KICK_OFF), ("goal_r", 0, KICK_OFF), ("before_kick_off", 0, KICK_OFF),
])
def test_mode_groups_known_answers(mode, side, group):
    assert mode_group(mode, side) == group


def _synthetic_game(n=400, modes=None, teams=("HELIOS_L", "HELIOS_R"), seed=0) -> GameFrames:
    """Players fixed at known places (left unum i at (-5 i, i - 6), right mirrored), the ball wandering."""
    rng = np.random.default_rng(seed)
    ball = np.zeros((n, 4))
    ball[:, 0] = rng.uniform(-50, 50, n)
    ball[:, 1] = rng.uniform(-30, 30, n)
    players = np.zeros((n, 22, 4))
    for i in range(11):
        players[:, i, :2] = (-5.0 * (i + 1), i - 6.0)
        players[:, 11 + i, :2] = (5.0 * (i + 1), -(i - 6.0))  # the same places in the right's own frame
    modes = np.array(["play_on"] * n if modes is None else modes)
    return GameFrames("synthetic", teams, ball, players, modes, np.zeros(n, np.int64))


def _places():
    return np.array([(-5.0 * (i + 1), i - 6.0) for i in range(11)])


def test_fit_of_fixed_places_gives_those_places_everywhere(monkeypatch):
    modes = (["kick_off_l"] * 20 + ["play_on"] * 300 + ["kick_in_l"] * 12 + ["play_on"] * 40 + ["kick_in_r"] * 28
             + ["play_on"] * 5)
    game = _synthetic_game(len(modes), modes)
    monkeypatch.setattr("ss2d_env.realgames.style_fit.load_games", lambda p: [game])
    doc = fit_style(["x"], "helios")
    assert [g["sides"] for g in doc["provenance"]["games"]] == [["l", "r"]]
    for name in MODE_GROUPS:
        table = np.array(doc["formation"][name])  # (11, nx, ny, 2)
        assert table.shape == (11, GRID["nx"], GRID["ny"], 2)
        # every node, every player: its fixed place (none of them is ever the nearest to the ball? the
        # chaser frames are left out, the rest are the same place, and the prior is that place too)
        assert np.allclose(table, _places()[:, None, None, :], atol=0.051)
    assert np.allclose(doc["kickoff_positions"], np.minimum(_places(), [[-0.5, np.inf]]), atol=0.051)
    # both sides' kick-ins: the left's 12-frame run (the right's own set play is kick_in_r, 28 frames);
    # pooled over the two sides: median of [12, 28] = 20, less the taker's cycles
    assert doc["set_play_wait"]["kick_in"] == 20 - TAKE_CYCLES
    # kick_off_l is the left's: one run of 20 frames (the right's view has none)
    assert doc["set_play_wait"]["kick_off"] == 20 - TAKE_CYCLES
    assert doc["provenance"]["frames"]["own_set_play"] == 12 + 28  # each side's own kick-in


def test_a_set_play_cut_by_the_end_of_the_log_is_not_a_duration(monkeypatch):
    modes = ["play_on"] * 100 + ["corner_kick_l"] * 50
    game = _synthetic_game(len(modes), modes, teams=("HELIOS_L", "OTHER"))
    monkeypatch.setattr("ss2d_env.realgames.style_fit.load_games", lambda p: [game])
    assert "corner_kick" not in fit_style(["x"], "helios")["set_play_wait"]


def test_the_chaser_is_left_out_of_the_formation(monkeypatch):
    game = _synthetic_game(300, teams=("HELIOS_L", "OTHER"))
    # player 5 (index 4) runs to the ball in every third frame: nearest to it, so left out there
    game.players[::3, 4, :2] = game.ball[::3, :2] + 0.1
    monkeypatch.setattr("ss2d_env.realgames.style_fit.load_games", lambda p: [game])
    table = np.array(fit_style(["x"], "helios")["formation"]["play_on"])
    assert np.allclose(table[4], _places()[4], atol=0.051)


def test_a_ball_dependent_place_is_recovered_in_the_middle_of_the_field(monkeypatch, tmp_path):
    n = 6000
    game = _synthetic_game(n, teams=("HELIOS_L", "OTHER"), seed=3)
    # unum 7 stands 10 m behind the ball and halfway across (own frame = global for the left);
    # unum 11 is always at the ball (the chaser, left out of the fit)
    game.players[:, 10, :2] = game.ball[:, :2] + 0.3
    game.players[:, 6, 0] = game.ball[:, 0] - 10.0
    game.players[:, 6, 1] = 0.5 * game.ball[:, 1]
    monkeypatch.setattr("ss2d_env.realgames.style_fit.load_games", lambda p: [game])
    style = load_style_from(fit_style(["x"], "helios", bandwidth=4.0), tmp_path / "style.json")
    for bx, by in [(0.0, 0.0), (12.0, -8.0), (-20.0, 10.0)]:
        place = style.fitted.targets(PLAY_ON, (bx, by))[6]
        assert place == pytest.approx([bx - 10.0, 0.5 * by], abs=0.6)


def load_style_from(doc: dict, path: Path):
    if path.exists():
        path.unlink()
    write_style(doc, path)
    return load_style(f"style:{path}")


# ------------------------------------------------------------------------------------------ the file

@pytest.fixture(scope="module")
def style_file(tmp_path_factory) -> Path:
    """A style fitted from the first 200 frames of a real helios-base game (tests/data)."""
    path = tmp_path_factory.mktemp("style") / "helios.json"
    write_style(fit_style([DATA / "game1_first200.rcg.gz"], "HELIOS"), path)
    return path


def _doc(style_file: Path) -> dict:
    return json.loads(style_file.read_text())


@pytest.mark.parametrize("edit, message", [
    (lambda d: d.update(format="other"), "not a fitted team style"),
    (lambda d: d.update(version=2), "unsupported version 2"),
    (lambda d: d.update(extra=1), r"unknown key\(s\) \['extra'\]"),
    (lambda d: d.update(base="tiki"), "base 'tiki' is not a scripted style"),
    (lambda d: d["grid"].update(nx=1), "grid nx and ny must be integers in 2..200"),
    (lambda d: d["grid"].update(x0=60.0), "x0 < x1"),
    (lambda d: d["formation"].pop("kick_off"), "formation must have exactly the groups"),
    (lambda d: d["formation"]["play_on"].pop(),
     r"formation.play_on: shape \(10, 22, 15, 2\), expected \(11, 22, 15, 2\)"),
    (lambda d: d["formation"]["own_set_play"][0][0][0].__setitem__(0, float("nan")), "own_set_play: has non-finite"),
    (lambda d: d["kickoff_positions"][3].__setitem__(0, 5.0), "kickoff_positions must all be in the own half"),
    (lambda d: d["set_play_wait"].update(kick_in=-1), "set_play_wait must map kinds"),
    (lambda d: d["set_play_wait"].update(throw=3), "set_play_wait must map kinds"),
    (lambda d: d["style"].update(chasers="two"), "style.chasers must be a finite number"),
    (lambda d: d["style"].update(name="x"), "style overrides must be among"),
])
def test_a_bad_style_file_is_one_error_naming_the_field(tmp_path, style_file, edit, message):
    doc = _doc(style_file)
    edit(doc)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc, allow_nan=True))
    with pytest.raises(ValueError, match=message) as info:
        load_style(f"style:{bad}")
    assert str(bad) in str(info.value) and "\n" not in str(info.value)


def test_not_json_and_missing_files_are_errors(tmp_path):
    (tmp_path / "x.json").write_text("{nope")
    with pytest.raises(ValueError, match="not JSON"):
        load_style(f"style:{tmp_path / 'x.json'}")
    with pytest.raises(ValueError, match="cannot read"):
        load_style(f"style:{tmp_path / 'missing.json'}")
    with pytest.raises(ValueError, match="named style:PATH"):
        load_style("style:")


def test_the_match_config_checks_a_style_name(tmp_path, style_file):
    with pytest.raises(ValueError, match="^MatchConfig.left_team: team style .*cannot read"):
        MatchConfig(left_team=f"style:{tmp_path / 'none.json'}")
    with pytest.raises(ValueError, match="MatchConfig.right_team: unknown style 'tiki'"):
        MatchConfig(right_team="tiki")
    assert MatchConfig(left_team=f"style:{style_file}").left_team == f"style:{style_file}"


# ------------------------------------------------------------------------------------------ playing it

def test_fitted_targets_are_the_tables_in_both_paths(style_file):
    style = load_style(f"style:{style_file}")
    pair = TeamPair((ScriptedTeam(f"style:{style_file}", P), ScriptedTeam("pressing", P)))
    ball = np.array([[12.3, -7.7], [-30.0, 20.0]])
    opp = np.zeros((2, 11, 2))
    for group in ([PLAY_ON, PLAY_ON], [OWN_SET_PLAY, OPP_SET_PLAY], [KICK_OFF, KICK_OFF]):
        compiled = pair.targets(ball, opp, np.zeros((2, 2)), np.array(group))
        reference = pair.targets_numpy(ball, opp, np.zeros((2, 2)), np.array(group))
        assert np.allclose(compiled, reference, atol=1e-12)
        want = style.fitted.targets(group[0], ball[0])
        assert np.allclose(compiled[0], np.clip(want, [-52.0, -33.5], [52.0, 33.5]), atol=1e-12)
    # the scripted side does not depend on the group
    a = pair.targets(ball, opp, np.zeros((2, 2)), np.array([PLAY_ON, PLAY_ON]))
    b = pair.targets(ball, opp, np.zeros((2, 2)), np.array([PLAY_ON, OWN_SET_PLAY]))
    assert np.array_equal(a[1], b[1])


def test_the_goalie_of_a_fitted_style_still_moves_to_a_shot(style_file):
    pair = TeamPair((ScriptedTeam(f"style:{style_file}", P), ScriptedTeam("pressing", P)))
    ball = np.array([[-30.0, 0.0], [0.0, 0.0]])
    vel = np.array([[-2.0, 0.2], [0.0, 0.0]])  # towards the own goal
    t = pair.targets(ball, np.zeros((2, 11, 2)), vel)
    want_y = 0.0 + 0.2 * (t[0, 0, 0] - -30.0) / -2.0
    assert t[0, 0, 1] == pytest.approx(want_y)
    assert np.allclose(t, pair.targets_numpy(ball, np.zeros((2, 11, 2)), vel, None))


def test_a_match_with_fitted_styles_uses_their_kickoff_places_and_waits(style_file):
    style = load_style(f"style:{style_file}")
    m = Match(MatchConfig(left_team=f"style:{style_file}", right_team="counter", max_cycles=60), seed=3)
    place = np.minimum(np.array(style.kickoff), [-1.0, np.inf])
    taker = 9  # the kicking side's unum 10 stands at the ball
    rows = [i for i in range(11) if i != taker]
    assert np.allclose(m.field.pos[1:12][rows], place[rows])
    waits = dict(style.set_play_wait)
    assert m.referee.set_play_waits[0] == waits and m.referee.set_play_waits[1] == {}
    m.referee.restart("kick_in_l", 0)
    m.referee.mode_cycles = waits.get("kick_in", 20) - 1
    assert not m.referee.may_take()
    m.referee.mode_cycles += 1
    assert m.referee.may_take()
    while not m.done:
        m.step()
    assert np.isfinite(m.field.pos).all()


def test_fitted_games_are_deterministic(style_file):
    def play():
        m = Match(MatchConfig(left_team=f"style:{style_file}", right_team=f"style:{style_file}", max_cycles=150),
                  seed=11)
        while not m.done:
            m.step()
        return m.field.pos.copy()

    assert np.array_equal(play(), play())


# ------------------------------------------------------------------------------------------ logs

def test_team_frames_read_a_real_log_and_find_the_sides():
    (game,) = load_games(DATA / "game1_first200.rcg.gz")
    assert game.teams == ("HELIOS_L", "HELIOS_R") and len(game) > 150
    assert team_sides(game, "helios-base") == [0, 1] and team_sides(game, "HELIOS") == [0, 1]
    assert team_sides(game, "right") == [1] and team_sides(game, "Cyrus2DBase") == []
    v = side_view(game, 1)
    assert np.allclose(v.mates, -game.players[:, 11:, :2]) and np.allclose(v.ball, -game.ball[:, :2])


def test_team_frames_errors(tmp_path):
    with pytest.raises(ValueError, match="no such file"):
        load_games(tmp_path / "nothing")
    with pytest.raises(ValueError, match="no game found"):
        load_games(tmp_path)
    (tmp_path / "x.txt").write_text("x")
    with pytest.raises(ValueError, match="not a game log"):
        load_games(tmp_path / "x.txt")


# ------------------------------------------------------------------------------------------ the command

def test_style_fit_command_writes_a_playable_style(tmp_path, capsys):
    out = tmp_path / "h.json"
    assert main(["style", "fit", str(DATA / "game1_first200.rcg.gz"), "--team", "HELIOS", "--out", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    assert load_style(f"style:{out}").fitted.table.shape == (4, 11, GRID["nx"], GRID["ny"], 2)
    assert main(["style", "fit", str(DATA / "game1_first200.rcg.gz"), "--team", "CYRUS", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "team 'CYRUS' plays in none of the 1 games given (teams seen: HELIOS_L, HELIOS_R)" in err


def test_style_fit_never_overwrites_an_input_or_another_file(tmp_path, capsys):
    game = tmp_path / "game"
    game.mkdir()
    log = game / "game.rcg.gz"
    log.write_bytes((DATA / "game1_first200.rcg.gz").read_bytes())
    before = log.read_bytes()
    assert main(["style", "fit", str(log), "--team", "HELIOS", "--out", str(log)]) == 2
    assert "is the input" in capsys.readouterr().err
    # a file inside an input folder is an input too (the truth.npz of a game folder, say)
    assert main(["style", "fit", str(game), "--team", "HELIOS", "--out", str(log)]) == 2
    assert "is an existing file inside the input folder" in capsys.readouterr().err
    assert log.read_bytes() == before
    other = tmp_path / "notes.json"
    other.write_text('{"mine": 1}')
    assert main(["style", "fit", str(log), "--team", "HELIOS", "--out", str(other)]) == 2
    assert "not a team style file" in capsys.readouterr().err
    assert other.read_text() == '{"mine": 1}'


def test_the_style_file_names_the_scripted_bases_and_fields():
    from dataclasses import fields

    from ss2d_env.core.teams.fitted import SCRIPTED_STYLES, STYLE_OVERRIDES
    from ss2d_env.core.teams.scripted import STYLES, TeamStyle

    assert set(SCRIPTED_STYLES) == set(STYLES)
    numbers = {f.name for f in fields(TeamStyle)} - {"name", "formation", "fitted", "kickoff", "set_play_wait"}
    assert set(STYLE_OVERRIDES) == numbers


def test_the_shipped_styles_load_by_name_and_a_path_is_a_path(tmp_path):
    from ss2d_env.core.teams.fitted import SHIPPED_DIR, shipped_styles, style_path
    from ss2d_env.core.teams.scripted import resolve_style

    assert shipped_styles() == ["cyrus2dbase", "helios-base"]
    assert style_path("style:helios-base") == SHIPPED_DIR / "helios-base.json"
    assert style_path("style:./helios-base") == Path("./helios-base")  # a path stays a path
    for name in shipped_styles():
        s = resolve_style(f"style:{name}")
        assert s.fitted.table.shape[:2] == (4, 11) and s.walk_gain == 40.0
        prov = json.loads((SHIPPED_DIR / f"{name}.json").read_text())["provenance"]
        assert prov["games"] and all(g["sha256"] for g in prov["games"])  # fitted from named, hashed logs
    # helios-base: 2 and 3 the centre backs, 4 and 5 the full backs (the role of each unum, from the logs)
    home = np.array(resolve_style("style:helios-base").formation)
    assert abs(home[1, 1]) < 10 and abs(home[2, 1]) < 10 and abs(home[3, 1]) > 10 and abs(home[4, 1]) > 10
