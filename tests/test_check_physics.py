"""ss2d rcg check-physics: the one-step replay of real games (known answers, bad inputs, real figures)."""

from __future__ import annotations

import gzip
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from ss2d_env.cli import main
from ss2d_env.core.commands import DASH, KICK, TURN, Commands
from ss2d_env.core.params import ServerParams
from ss2d_env.io.rcg import read_rcg
from ss2d_env.realgames.check_physics import (
    MODELS,
    ROUNDING,
    check_physics,
    format_check_physics,
    kick_noise_bound,
    log_model,
    noise_bound,
    one_step,
    project_model,
)

from .conftest import shared_file

DATA = Path(__file__).parent / "data"
P = ServerParams()
FAR = np.stack([100.0 + 10.0 * np.arange(23), np.full(23, 100.0)], axis=1)  # everyone apart


def _state():
    pos, vel = FAR.copy(), np.zeros((23, 2))
    return pos, vel, np.zeros(23), np.zeros(23), np.full(23, 8000.0)


def _game(tmp_path: Path, rcg_lines=None, rcl_lines=None) -> Path:
    """A game folder with the game1 slices, optionally rewritten line by line."""
    raw = tmp_path / "g" / "raw"
    raw.mkdir(parents=True)
    for kind, edit in (("rcg", rcg_lines), ("rcl", rcl_lines)):
        src = DATA / f"game1_first200.{kind}.gz"
        dst = raw / f"game.{kind}.gz"
        if edit is None:
            shutil.copy(src, dst)
        else:
            with gzip.open(src, "rt", encoding="latin-1") as fh:
                lines = fh.read().splitlines()
            with gzip.open(dst, "wt", encoding="latin-1") as fh:
                fh.write("\n".join(edit(lines)) + "\n")
    return tmp_path / "g"


# ---------------------------------------------------------------- known answers by hand

def test_free_rolling_ball_step():
    pos, vel, body, neck, stamina = _state()
    pos[0], vel[0] = (1.0, 2.0), (1.0, 0.5)
    out = one_step(P, project_model(P), pos, vel, body, neck, stamina, Commands())
    np.testing.assert_allclose(out.pos[0], (2.0, 2.5))
    np.testing.assert_allclose(out.vel[0], (0.94, 0.47))  # ball_decay 0.94
    np.testing.assert_allclose(out.vprime[0], (1.0, 0.5))
    np.testing.assert_allclose(out.pos[1:], FAR[1:])  # nobody moved


def test_ball_speed_clipped_to_ball_speed_max():
    pos, vel, body, neck, stamina = _state()
    pos[0], vel[0] = (0.0, 0.0), (4.0, 0.0)
    out = one_step(P, project_model(P), pos, vel, body, neck, stamina, Commands())
    np.testing.assert_allclose(out.vprime[0], (3.0, 0.0))
    np.testing.assert_allclose(out.pos[0], (3.0, 0.0))


def test_dash_step_with_power_direction_effort_and_per_player_rate():
    pos, vel, body, neck, stamina = _state()
    i = 3  # left_3
    pos[i], vel[i], body[i] = (0.0, 0.0), (0.1, 0.0), math.pi / 2
    cmds = Commands()
    cmds.kind[i - 1], cmds.power[i - 1], cmds.direction[i - 1] = DASH, 80.0, 0.0
    model = project_model(P)
    eff = model.effort.copy()
    eff[i - 1] = 0.8
    import dataclasses
    model = dataclasses.replace(model, effort=eff)
    out = one_step(P, model, pos, vel, body, neck, stamina, cmds)
    # 80 * 0.006 * 0.8 = 0.384 along the body (+y)
    np.testing.assert_allclose(out.vprime[i], (0.1, 0.384), atol=1e-12)
    np.testing.assert_allclose(out.pos[i], (0.1, 0.384), atol=1e-9)
    np.testing.assert_allclose(out.vel[i], (0.04, 0.1536), atol=1e-9)  # decay 0.4
    assert out.stamina[i] == pytest.approx(7965.0)  # 8000 - 80 + stamina_inc_max 45
    # a per-player dash_power_rate and decay: 80 * 0.005 * 0.8 = 0.32, decay 0.3
    dpr, dec = model.dash_power_rate.copy(), model.player_decay.copy()
    dpr[i - 1], dec[i - 1] = 0.005, 0.3
    out = one_step(P, dataclasses.replace(model, dash_power_rate=dpr, player_decay=dec), pos, vel, body, neck,
                   stamina, cmds)
    np.testing.assert_allclose(out.vprime[i], (0.1, 0.32), atol=1e-12)
    np.testing.assert_allclose(out.vel[i], (0.03, 0.096), atol=1e-9)


def test_side_dash_rate():
    pos, vel, body, neck, stamina = _state()
    i = 14
    cmds = Commands()
    cmds.kind[i - 1], cmds.power[i - 1], cmds.direction[i - 1] = DASH, 100.0, 90.0
    out = one_step(P, project_model(P), pos, vel, body, neck, stamina, cmds)
    # 100 * 0.006 * side rate 0.4 = 0.24 towards body + 90 deg (+y)
    np.testing.assert_allclose(out.vprime[i], (0.0, 0.24), atol=1e-12)


def test_turn_with_per_player_inertia():
    pos, vel, body, neck, stamina = _state()
    i = 5
    vel[i] = (0.1, 0.0)
    cmds = Commands()
    cmds.kind[i - 1], cmds.power[i - 1] = TURN, 60.0
    out = one_step(P, project_model(P), pos, vel, body, neck, stamina, cmds)
    assert math.degrees(out.body[i]) == pytest.approx(40.0)  # 60 / (1 + 5 * 0.1)
    import dataclasses
    inertia = np.full(22, 5.0)
    inertia[i - 1] = 2.0
    out = one_step(P, dataclasses.replace(project_model(P), inertia_moment=inertia), pos, vel, body, neck,
                   stamina, cmds)
    assert math.degrees(out.body[i]) == pytest.approx(50.0)  # 60 / (1 + 2 * 0.1)


def test_neck_moment_clipped_to_neck_range():
    pos, vel, body, neck, stamina = _state()
    neck[3] = math.radians(60.0)  # object 3 = left_3
    cmds = Commands()
    cmds.neck[1], cmds.neck[2] = 50.0, 50.0  # left_2 from 0, left_3 from 60 -> 90
    out = one_step(P, project_model(P), pos, vel, body, neck, stamina, cmds)
    assert math.degrees(out.neck[2]) == pytest.approx(50.0)
    assert math.degrees(out.neck[3]) == pytest.approx(90.0)


def test_kick_moves_the_ball_only_within_kickable_margin():
    pos, vel, body, neck, stamina = _state()
    i = 9
    pos[i], pos[0] = (0.0, 0.0), (0.385, 0.0)  # touching: gap 0, straight ahead
    cmds = Commands()
    cmds.kind[i - 1], cmds.power[i - 1] = KICK, 100.0
    out = one_step(P, project_model(P), pos, vel, body, neck, stamina, cmds)
    np.testing.assert_allclose(out.vprime[0], (2.7, 0.0), atol=1e-12)  # 100 * 0.027, rate 1
    pos[0] = (1.2, 0.0)  # beyond 0.3 + 0.085 + 0.7
    out = one_step(P, project_model(P), pos, vel, body, neck, stamina, cmds)
    np.testing.assert_allclose(out.vprime[0], (0.0, 0.0))
    import dataclasses
    km = np.full(22, 0.7)
    km[i - 1] = 0.9  # a type with a wider margin reaches it
    out = one_step(P, dataclasses.replace(project_model(P), kickable_margin=km), pos, vel, body, neck, stamina, cmds)
    assert out.vprime[0, 0] > 0.0


def test_noise_bound_and_kick_noise_bound_by_hand():
    assert float(noise_bound(0.1, np.array([[0.3, 0.4]]))[0]) == pytest.approx(0.1 * 0.5 + ROUNDING)
    assert float(noise_bound(0.05, np.array([[0.0, 0.0]]))[0]) == pytest.approx(ROUNDING)
    # straight ahead, touching, ball at rest: pos_rate 0.5, speed_rate 0.5 -> kick_rand * 1
    assert kick_noise_bound(P, 0.1, (0.0, 0.0), 0.0, (0.385, 0.0), (0.0, 0.0), 100.0) == pytest.approx(0.1)
    # behind (dir_diff pi), gap 0.7 (= margin), ball at 2.82 m/cycle (speed_rate 1): 0.1 * 0.5 * (1.0 + 1.0)
    b = kick_noise_bound(P, 0.1, (0.0, 0.0), 0.0, (-1.085, 0.0), (3.0 * 0.94, 0.0), 50.0)
    assert b == pytest.approx(0.1)


def test_log_model_takes_effort_and_types_from_the_frame():
    header, frames = read_rcg(DATA / "game1_first200.rcg.gz")
    fr = next(frames)
    base = project_model(header.params())
    m = log_model(base, fr.players, header.player_types, use_log_effort=True, use_log_types=True)
    # left_2 is type 12 with effort 0.852481 in show 1 (read from the log text by eye)
    assert m.effort[1] == pytest.approx(0.852481)
    assert m.dash_power_rate[1] == pytest.approx(0.00613934)
    assert m.player_decay[1] == pytest.approx(0.446429)
    assert m.inertia_moment[1] == pytest.approx(6.16072)
    assert m.kick_rand[1] == pytest.approx(0.0973097)
    assert log_model(base, fr.players, header.player_types) is base


# ---------------------------------------------------------------- the game1 slice

def _play_on_transitions(path: Path) -> int:
    """Count play_on -> play_on show pairs one cycle apart, read from the text (not by the code under test)."""
    mode, prev, n = "", None, 0
    with gzip.open(path, "rt") as fh:
        for line in fh:
            if line.startswith("(playmode "):
                mode = line.split()[2].rstrip(")")
            elif line.startswith("(show "):
                cyc = int(line.split()[1])
                if prev is not None and prev[1] == "play_on" and mode == "play_on" and cyc == prev[0] + 1:
                    n += 1
                prev = (cyc, mode)
    return n


def test_slice_counts_and_the_log_values_explain_the_dash_error(tmp_path):
    game = _game(tmp_path)
    r = check_physics(game)
    assert r["transitions"] == _play_on_transitions(DATA / "game1_first200.rcg.gz")
    assert r["player_steps"] == 22 * r["transitions"]
    assert set(r["players"]) >= {"dash", "turn", "kick", "tackle", "collision"}
    assert set(r["ball"]) >= {"free", "kicked"}
    assert r["input"]["player_types_in_log"] == 18
    assert r["neck_exact"] == 1.0  # the neck rule is the server's
    assert r["ball"]["free"]["within_noise"] == 1.0  # free-rolling ball: the server's rule
    assert r["players"]["dash"]["within_noise"] < 0.8  # type 0 and effort 1 miss real dashes
    fixed = check_physics(game, use_log_effort=True, use_log_types=True)
    assert fixed["players"]["dash"]["within_noise"] > 0.99
    assert fixed["collision_free_player_steps_within_noise"] > 0.99
    assert fixed["players"]["dash"]["err_mean"] < r["players"]["dash"]["err_mean"] / 1.5
    assert fixed["body_after_turn"]["within_noise"] > r["body_after_turn"]["within_noise"]
    text = format_check_physics(fixed)
    assert "use_log_effort, use_log_types" in text and "p:dash" in text


def test_max_frames_limits_the_replay(tmp_path):
    r = check_physics(_game(tmp_path), max_frames=40)
    assert r["frames"] == 40
    assert r["transitions"] == 40 - 25  # play_on from cycle 25; frames are cycles 1..40


def test_cli_json(tmp_path, capsys):
    game = _game(tmp_path)
    assert main(["rcg", "check-physics", str(game), "--json", "--max-frames", "60", "--use-log-types"]) == 0
    r = json.loads(capsys.readouterr().out)
    for key in ("player_steps_within_noise", "ball_steps_within_noise", "cycles_all_within_noise"):
        assert 0.0 <= r[key] <= 1.0
    assert r["use_log_types"] and not r["use_log_effort"]
    assert main(["rcg", "check-physics", str(game), "--max-frames", "60"]) == 0
    assert "play_on transitions, model project" in capsys.readouterr().out


def test_cli_model_choices_are_the_modules():
    from ss2d_env.cli import build_parser

    parser = build_parser()
    rcg = next(a for a in parser._subparsers._group_actions[0].choices["rcg"]._subparsers._group_actions)
    check = rcg.choices["check-physics"]
    model = next(a for a in check._actions if a.dest == "model")
    assert tuple(model.choices) == MODELS


# ---------------------------------------------------------------- bad inputs

def _insert_after_stamp(lines, stamp: str, text: str):
    out = []
    for ln in lines:
        out.append(ln)
        if ln.startswith(stamp + "\t") and text:
            out.append(f"{stamp}\t{text}")
            text = ""
    return out


def test_unknown_and_malformed_commands_are_counted_with_their_line(tmp_path):
    def edit(lines):
        lines = _insert_after_stamp(lines, "30,0", "Recv HELIOS_L_2: (fly 3)")
        return _insert_after_stamp(lines, "31,0", "Recv HELIOS_R_4: (dash abc)")

    game = _game(tmp_path, rcl_lines=edit)
    r = check_physics(game)
    inp = r["input"]
    assert inp["unknown_commands"] == 1 and "unknown command (fly" in inp["unknown_examples"][0]
    assert inp["malformed_commands"] == 1 and "not a number" in inp["malformed_examples"][0]
    assert "game.rcl.gz:" in inp["malformed_examples"][0]
    assert inp["player_steps_excluded"] == 1
    clean = check_physics(_game(tmp_path / "c"))
    assert r["player_steps"] == clean["player_steps"] - 1
    assert "1 unknown and 1 malformed commands" in format_check_physics(r)


def test_bad_rcl_lines_are_counted(tmp_path):
    game = _game(tmp_path, rcl_lines=lambda lines: _insert_after_stamp(lines, "40,0", "Recv HELIOS_L_3: (dash 100"))
    r = check_physics(game)
    assert r["input"]["rcl_bad_lines"] == 1


def _drop_player(line: str, who: str) -> str:
    start = line.find(f"(({who})")
    if start < 0:
        return line
    depth = 0
    for j in range(start, len(line)):
        depth += {"(": 1, ")": -1}.get(line[j], 0)
        if depth == 0:
            return line[:start].rstrip() + line[j + 1:]
    raise AssertionError("unbalanced")


def test_commands_for_a_player_not_on_the_field(tmp_path):
    def edit(lines):
        return [_drop_player(ln, "r 11") if ln.startswith("(show ") else ln for ln in lines]

    r = check_physics(_game(tmp_path, rcg_lines=edit))
    inp = r["input"]
    assert inp["commands_for_absent_players"] > 100  # r_11 sends commands every play cycle
    assert "r_11 not on the field" in inp["absent_examples"][0]
    assert r["player_steps"] == 21 * r["transitions"]


def test_rcg_without_player_type_lines(tmp_path):
    game = _game(tmp_path, rcg_lines=lambda lines: [ln for ln in lines if not ln.startswith("(player_type ")])
    r = check_physics(game)  # the project's model needs no types
    assert r["input"]["player_types_in_log"] == 0
    assert "0 player types in the rcg" in format_check_physics(r)
    with pytest.raises(ValueError, match="no player_type lines"):
        check_physics(game, use_log_types=True)


def test_rcl_of_other_teams_and_missing_files(tmp_path):
    game = _game(tmp_path, rcl_lines=lambda lines: [ln.replace("HELIOS_", "OTHER_") for ln in lines])
    with pytest.raises(ValueError, match="no player command of the rcg's teams"):
        check_physics(game)
    (game / "raw" / "game.rcl.gz").unlink()
    with pytest.raises(FileNotFoundError, match="no text log"):
        check_physics(game)
    with pytest.raises(ValueError, match="unknown model 'faithful'"):
        check_physics(_game(tmp_path / "m"), model="faithful")


# ---------------------------------------------------------------- the full real games

def test_full_game1_matches_the_issue_counts():
    shared_file("helios_games", "game1", "raw", "game.rcl.gz")
    game = shared_file("helios_games", "game1", "raw", "game.rcg.gz").parent.parent
    r = check_physics(game)
    assert r["transitions"] == 4583  # the issue's count of play_on transitions
    assert r["ball"]["free"]["within_noise"] > 0.99
    assert r["player_states_within_noise"] < 0.6  # the issue: 43.2 % (position and velocity)
    dash = r["players"]["dash"]
    assert dash["err_mean"] > 1.5 * dash["noise_floor"]  # the issue: 0.063 m against 0.028


def test_full_game0_log_values_explain_the_dashes():
    shared_file("helios_games", "game0", "raw", "game.rcl.gz")
    game = shared_file("helios_games", "game0", "raw", "game.rcg.gz").parent.parent
    fixed = check_physics(game, use_log_effort=True, use_log_types=True)
    assert fixed["players"]["dash"]["within_noise"] > 0.98
    assert fixed["collision_free_player_steps_within_noise"] > 0.98
    assert fixed["input"]["unknown_commands"] == 0 and fixed["input"]["malformed_commands"] == 0
