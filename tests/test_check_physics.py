"""ss2d rcg check-physics: the one-step replay of real games (known answers, bad inputs, real figures).

Known answers are worked out by hand from rcssserver 19 (player.cpp ``dash``/``applyDashEffect``/
``tackle``/``updateStamina``, leg.cpp ``calcDashAccel``, object.cpp ``MPObject::_inc``,
stadium.cpp ``collisions``); :func:`one_step` runs without noise, so every number is exact.
"""

from __future__ import annotations

import dataclasses
import gzip
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from ss2d_env.cli import main
from ss2d_env.core.collisions import EPS
from ss2d_env.core.commands import DASH, KICK, TACKLE, TURN, Commands
from ss2d_env.core.params import ServerParams
from ss2d_env.core.player_types import TypeArrays
from ss2d_env.core.stamina import StaminaState
from ss2d_env.io.rcg import read_rcg
from ss2d_env.realgames.check_physics import (
    MODELS,
    ROUNDING,
    check_physics,
    format_check_physics,
    frame_types,
    kick_noise_bound,
    noise_bound,
    one_step,
    tackle_noise_bound,
)

from .conftest import shared_file

DATA = Path(__file__).parent / "data"
P = ServerParams()
T0 = TypeArrays.default(P)
FAR = np.stack([100.0 + 10.0 * np.arange(23), np.full(23, 100.0)], axis=1)  # everyone apart


def _energy(stamina=8000.0, effort=1.0, recovery=1.0, capacity=130600.0) -> StaminaState:
    """A StaminaState (23,) built by hand; scalars fill every object."""
    return StaminaState(stamina=np.full(23, float(stamina)), effort=np.full(23, float(effort)),
                        recovery=np.full(23, float(recovery)), capacity=np.full(23, float(capacity)))


def _state():
    """Everyone at rest far apart, body and neck 0, full stamina."""
    return FAR.copy(), np.zeros((23, 2)), np.zeros(23), np.zeros(23), _energy()


def _types(**arrays_at) -> TypeArrays:
    """Type 0 for everyone, with ``name={object_index: value}`` replaced."""
    kw = {}
    for name, values in arrays_at.items():
        arr = getattr(T0, name).copy()
        for i, v in values.items():
            arr[i] = v
        kw[name] = arr
    return dataclasses.replace(T0, **kw)


def _step(pos, vel, body, neck, energy, cmds, *, types=T0, effort=None, params=P, **kw):
    eff = np.ones(23) if effort is None else effort
    return one_step(params, types, eff, pos, vel, body, neck, energy, cmds, **kw)


def _cmd(cmds: Commands, obj: int, kind: int, power: float = 0.0, direction: float = 0.0) -> Commands:
    cmds.kind[obj - 1], cmds.power[obj - 1], cmds.direction[obj - 1] = kind, power, direction
    return cmds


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


# ---------------------------------------------------------------- known answers by hand: movement

def test_free_rolling_ball_step():
    pos, vel, body, neck, en = _state()
    pos[0], vel[0] = (1.0, 2.0), (1.0, 0.5)
    out = _step(pos, vel, body, neck, en, Commands())
    np.testing.assert_allclose(out.pos[0], (2.0, 2.5))
    np.testing.assert_allclose(out.vel[0], (0.94, 0.47))  # ball_decay 0.94
    np.testing.assert_allclose(out.vprime[0], (1.0, 0.5))
    np.testing.assert_allclose(out.pos[1:], FAR[1:])  # nobody moved


def test_ball_speed_clipped_to_ball_speed_max_only_when_pushed():
    pos, vel, body, neck, en = _state()
    pos[0], vel[0] = (0.0, 0.0), (4.0, 0.0)
    out = _step(pos, vel, body, neck, en, Commands())
    np.testing.assert_allclose(out.vprime[0], (4.0, 0.0))  # MPObject::_inc clips only with an accel
    # pushed: 2.5 + a kick of 2.7 (touching, straight ahead) = 5.2 -> ball_speed_max 3.0
    pos[0], vel[0], pos[9] = (0.385, 0.0), (2.5, 0.0), (0.0, 0.0)
    out = _step(pos, vel, body, neck, en, _cmd(Commands(), 9, KICK, 100.0))
    np.testing.assert_allclose(out.vprime[0], (3.0, 0.0), atol=1e-12)
    np.testing.assert_allclose(out.pos[0], (3.385, 0.0), atol=1e-12)


def test_dash_step_with_power_direction_effort_and_per_player_rate():
    pos, vel, body, neck, en = _state()
    i = 3  # left_3
    pos[i], vel[i], body[i] = (0.0, 0.0), (0.1, 0.0), math.pi / 2
    cmds = _cmd(Commands(), i, DASH, 80.0)
    effort = np.ones(23)
    effort[i] = 0.8
    out = _step(pos, vel, body, neck, en, cmds, effort=effort)
    # 80 * 0.006 * 0.8 = 0.384 along the body (+y)
    np.testing.assert_allclose(out.vprime[i], (0.1, 0.384), atol=1e-12)
    np.testing.assert_allclose(out.pos[i], (0.1, 0.384), atol=1e-9)
    np.testing.assert_allclose(out.vel[i], (0.04, 0.1536), atol=1e-9)  # decay 0.4
    assert out.stamina[i] == pytest.approx(7965.0)  # 8000 - 80 + stamina_inc_max 45
    # the player's type: dash_power_rate 0.005 and decay 0.3 -> 80 * 0.005 * 0.8 = 0.32
    t = _types(dash_power_rate={i: 0.005}, player_decay={i: 0.3})
    out = _step(pos, vel, body, neck, en, cmds, effort=effort, types=t)
    np.testing.assert_allclose(out.vprime[i], (0.1, 0.32), atol=1e-12)
    np.testing.assert_allclose(out.vel[i], (0.03, 0.096), atol=1e-9)


def test_side_dash_rate():
    pos, vel, body, neck, en = _state()
    i = 14
    out = _step(pos, vel, body, neck, en, _cmd(Commands(), i, DASH, 100.0, 90.0))
    # 100 * 0.006 * side rate 0.4 = 0.24 towards body + 90 deg (+y)
    np.testing.assert_allclose(out.vprime[i], (0.0, 0.24), atol=1e-12)


def test_dash_capped_by_stamina_plus_extra_stamina():
    pos, vel, body, neck, _ = _state()
    i = 4
    en = _energy(stamina=20.0)
    out = _step(pos, vel, body, neck, en, _cmd(Commands(), i, DASH, 100.0))
    # need 100 > stamina 20 + extra 50: effective power 70 -> 70 * 0.006 = 0.42
    np.testing.assert_allclose(out.vprime[i], (0.42, 0.0), atol=1e-12)
    # stamina max(0, 20 - 70) = 0 <= 0.3 * 8000: recovery 0.998, effort 0.995; gain 0.998 * 45
    assert out.energy.recovery[i] == pytest.approx(0.998)
    assert out.energy.effort[i] == pytest.approx(0.995)
    assert out.stamina[i] == pytest.approx(0.998 * 45.0)
    assert out.energy.capacity[i] == pytest.approx(130600.0 - 0.998 * 45.0)
    # a type without extra stamina: power 20 -> 0.12
    out = _step(pos, vel, body, neck, en, _cmd(Commands(), i, DASH, 100.0), types=_types(extra_stamina={i: 0.0}))
    np.testing.assert_allclose(out.vprime[i], (0.12, 0.0), atol=1e-12)


def test_dash_direction_rounded_to_dash_angle_step():
    pos, vel, body, neck, en = _state()
    i = 6
    rate45 = 0.4 + 0.6 * 0.5  # side_dash_rate + (1 - side_dash_rate) * (1 - 45 / 90)
    want = 100.0 * 0.006 * rate45 * np.array([math.cos(math.pi / 4), math.sin(math.pi / 4)])
    out = _step(pos, vel, body, neck, en, _cmd(Commands(), i, DASH, 100.0, 44.6))  # step 1: 44.6 -> 45
    np.testing.assert_allclose(out.vprime[i], want, atol=1e-12)
    coarse = ServerParams(dash_angle_step=45.0)  # 30 -> 45
    out = _step(pos, vel, body, neck, en, _cmd(Commands(), i, DASH, 100.0, 30.0), params=coarse)
    np.testing.assert_allclose(out.vprime[i], want, atol=1e-12)


def test_negative_dash_power_gives_no_accel_and_no_consumption():
    pos, vel, body, neck, _ = _state()
    i = 7
    vel[i] = (0.2, 0.0)
    out = _step(pos, vel, body, neck, _energy(stamina=7000.0), _cmd(Commands(), i, DASH, -100.0))
    np.testing.assert_allclose(out.vprime[i], (0.2, 0.0))  # min_dash_power 0: power 0
    assert out.stamina[i] == pytest.approx(7045.0)  # nothing consumed, + stamina_inc_max 45


def test_stamina_update_after_a_dash_with_recovery_and_type():
    pos, vel, body, neck, _ = _state()
    i = 8
    en = _energy(recovery=0.8)
    t = _types(stamina_inc_max={i: 50.0})
    out = _step(pos, vel, body, neck, en, _cmd(Commands(), i, DASH, 80.0), types=t)
    assert out.stamina[i] == pytest.approx(8000.0 - 80.0 + 0.8 * 50.0)
    out = _step(pos, vel, body, neck, en, _cmd(Commands(), i, DASH, 30.0), types=t)
    assert out.stamina[i] == pytest.approx(8000.0)  # 7970 + min(40, 8000 - 7970)
    assert out.energy.capacity[i] == pytest.approx(130600.0 - 30.0)


def test_turn_with_per_player_inertia():
    pos, vel, body, neck, en = _state()
    i = 5
    vel[i] = (0.1, 0.0)
    cmds = _cmd(Commands(), i, TURN, 60.0)
    out = _step(pos, vel, body, neck, en, cmds)
    assert math.degrees(out.body[i]) == pytest.approx(40.0)  # 60 / (1 + 5 * 0.1)
    out = _step(pos, vel, body, neck, en, cmds, types=_types(inertia_moment={i: 2.0}))
    assert math.degrees(out.body[i]) == pytest.approx(50.0)  # 60 / (1 + 2 * 0.1)


def test_neck_moment_clipped_to_neck_range():
    pos, vel, body, neck, en = _state()
    neck[3] = math.radians(60.0)  # object 3 = left_3
    cmds = Commands()
    cmds.neck[1], cmds.neck[2] = 50.0, 50.0  # left_2 from 0, left_3 from 60 -> 90
    out = _step(pos, vel, body, neck, en, cmds)
    assert math.degrees(out.neck[2]) == pytest.approx(50.0)
    assert math.degrees(out.neck[3]) == pytest.approx(90.0)


def test_kick_moves_the_ball_only_within_kickable_margin_of_the_type():
    pos, vel, body, neck, en = _state()
    i = 9
    pos[i], pos[0] = (0.0, 0.0), (0.385, 0.0)  # touching: gap 0, straight ahead
    cmds = _cmd(Commands(), i, KICK, 100.0)
    out = _step(pos, vel, body, neck, en, cmds)
    np.testing.assert_allclose(out.vprime[0], (2.7, 0.0), atol=1e-12)  # 100 * 0.027, rate 1
    pos[0] = (1.2, 0.0)  # beyond 0.3 + 0.085 + 0.7
    out = _step(pos, vel, body, neck, en, cmds)
    np.testing.assert_allclose(out.vprime[0], (0.0, 0.0))
    out = _step(pos, vel, body, neck, en, cmds, types=_types(kickable_margin={i: 0.9}))
    # gap 1.2 - 0.385 = 0.815: 2.7 * (1 - 0.25 * 0.815 / 0.9)
    np.testing.assert_allclose(out.vprime[0], (2.7 * (1.0 - 0.25 * 0.815 / 0.9), 0.0), atol=1e-12)


def test_two_kicks_summed_and_clipped_once():
    pos, vel, body, neck, en = _state()
    pos[0] = (0.0, 0.0)
    pos[1], body[1] = (-0.385, 0.0), 0.0  # l_1 behind the ball, kicks along +x: (2.7, 0)
    pos[12], body[12] = (0.385, 0.0), math.pi  # r_1 facing it, kicks at -90 deg: body pi - 90 = +y: (0, 2.7)
    cmds = _cmd(_cmd(Commands(), 1, KICK, 100.0), 12, KICK, 100.0, -90.0)
    out = _step(pos, vel, body, neck, en, cmds)
    # the sum (2.7, 2.7) clipped once to ball_accel_max 2.7 (clipped apart then summed: 3.0 after the speed clip)
    np.testing.assert_allclose(out.vprime[0], (2.7 / math.sqrt(2.0), 2.7 / math.sqrt(2.0)), atol=1e-12)


# ---------------------------------------------------------------- known answers by hand: tackles

def test_tackle_straight_ahead():
    pos, vel, body, neck, en = _state()
    i = 2
    pos[i], pos[0] = (0.0, 0.0), (1.0, 0.5)
    out = _step(pos, vel, body, neck, en, _cmd(Commands(), i, TACKLE, 0.0))
    prob = (1.0 / 2.0) ** 6 + (0.5 / 1.25) ** 6  # (x / tackle_dist)^6 + (y / tackle_width)^6
    factor = 1.0 - 0.5 * math.atan2(0.5, 1.0) / math.pi
    np.testing.assert_allclose(out.vprime[0], (100.0 * 0.027 * factor, 0.0), atol=1e-12)
    # its noise widens the ball's bound: kick_rand * tackle_rand_factor * (pos_rate + speed_rate)
    assert out.tackle_noise == pytest.approx(0.1 * 2.0 * ((0.5 + 0.5 * (1.0 - prob)) + 0.5))
    assert not out.foul_tackles.any() and not out.charged.any()


def test_refused_tackle_leaves_the_ball_free():
    pos, vel, body, neck, en = _state()
    i = 2
    pos[i], pos[0], vel[0] = (0.0, 0.0), (1.0, 0.0), (0.5, 0.0)
    ok = np.ones(22, dtype=bool)
    ok[i - 1] = False
    out = _step(pos, vel, body, neck, en, _cmd(Commands(), i, TACKLE, 0.0), tackle_ok=ok)
    np.testing.assert_allclose(out.vprime[0], (0.5, 0.0))
    assert out.tackle_noise == 0.0


def test_foul_tackle_charges_the_holder_whose_later_kick_is_refused():
    pos, vel, body, neck, en = _state()
    pos[0] = (0.0, 0.0)
    pos[1], body[1] = (-1.0, 0.0), 0.0  # l_1: ball 1 m ahead, a foul tackle (foul_exponent 10)
    pos[12], body[12] = (0.385, 0.0), math.pi  # r_1 holds the ball (touching) and kicks it back, power 50
    cmds = _cmd(_cmd(Commands(), 1, TACKLE, 0.0), 12, KICK, 50.0, 0.0)
    foul = np.zeros(22, dtype=bool)
    foul[0] = True
    ok = np.ones(22, dtype=bool)
    order = np.arange(22, dtype=float)  # l_1's tackle reaches the server first
    out = _step(pos, vel, body, neck, en, cmds, foul=foul, tackle_ok=ok, order=order)
    np.testing.assert_allclose(out.vprime[0], (2.7, 0.0), atol=1e-12)  # the tackle only: the kick is refused
    assert out.foul_tackles[0] and out.charged[11] and out.charged.sum() == 1
    prob = (1.0 / 2.0) ** 10
    assert out.tackle_noise == pytest.approx(0.1 * 2.0 * ((0.5 + 0.5 * (1.0 - prob)) + 0.5))
    order[11] = -1.0  # the kick came first: it counts, 2.7 - 50 * 0.027
    out = _step(pos, vel, body, neck, en, cmds, foul=foul, tackle_ok=ok, order=order)
    np.testing.assert_allclose(out.vprime[0], (2.7 - 1.35, 0.0), atol=1e-12)
    assert out.charged[11]


# ---------------------------------------------------------------- known answers by hand: collisions, noise

def test_same_step_collision_of_two_players():
    pos, vel, body, neck, en = _state()
    pos[1], vel[1] = (0.0, 0.0), (0.5, 0.0)  # l_1 moves to (0.5, 0)
    pos[2] = (1.0, 0.0)  # l_2 stays: 0.5 m apart < 0.6
    out = _step(pos, vel, body, neck, en, Commands())
    # both moved from the midpoint 0.75 to 0.3 + EPS on each side
    np.testing.assert_allclose(out.pos[1], (0.75 - 0.3 - EPS, 0.0), atol=1e-12)
    np.testing.assert_allclose(out.pos[2], (0.75 + 0.3 + EPS, 0.0), atol=1e-12)
    np.testing.assert_allclose(out.vel[1], (0.5 * 0.4 * -0.1, 0.0), atol=1e-15)  # decay, then * -0.1
    np.testing.assert_allclose(out.vel[2], (0.0, 0.0))
    assert out.collided[1] and out.collided[2] and not out.collided[3:].any()


def test_noise_bound_and_kick_noise_bound_by_hand():
    assert float(noise_bound(0.1, np.array([[0.3, 0.4]]))[0]) == pytest.approx(0.1 * 0.5 + ROUNDING)
    assert float(noise_bound(0.05, np.array([[0.0, 0.0]]))[0]) == pytest.approx(ROUNDING)
    # straight ahead, touching, ball at rest: pos_rate 0.5, speed_rate 0.5 -> kick_rand * 1
    assert kick_noise_bound(P, 0.1, (0.0, 0.0), 0.0, (0.385, 0.0), (0.0, 0.0), 100.0) == pytest.approx(0.1)
    # behind (dir_diff pi), gap 0.7 (= margin), ball at 2.82 m/cycle (speed_rate 1): 0.1 * 0.5 * (1.0 + 1.0)
    b = kick_noise_bound(P, 0.1, (0.0, 0.0), 0.0, (-1.085, 0.0), (3.0 * 0.94, 0.0), 50.0)
    assert b == pytest.approx(0.1)
    # the type's margin: gap 0.7 with margin 1.4 -> pos_rate 0.5 + 0.25 * 0.5
    b = kick_noise_bound(P, 0.1, (0.0, 0.0), 0.0, (1.085, 0.0), (0.0, 0.0), 100.0, kickable_margin=1.4)
    assert b == pytest.approx(0.1 * (0.625 + 0.5))
    # tackle: a sure tackle (fail probability 0) on a ball at rest: 0.1 * 2 * (1 + 0.5)
    assert tackle_noise_bound(P, 0.1, 0.0, (0.0, 0.0)) == pytest.approx(0.3)


def test_frame_types_from_the_log():
    header, frames = read_rcg(DATA / "game1_first200.rcg.gz")
    fr = next(frames)
    t = frame_types(header.player_types, fr.players, header.params())
    # left_2 (object 2) is type 12 in show 1 (read from the log text by eye)
    assert t.ids[2] == 12 and t.ids[0] == -1
    assert t.dash_power_rate[2] == pytest.approx(0.00613934)
    assert t.player_decay[2] == pytest.approx(0.446429)
    assert t.inertia_moment[2] == pytest.approx(6.16072)
    assert t.kick_rand[2] == pytest.approx(0.0973097)
    none = frame_types([], fr.players, header.params())
    assert (none.ids[1:] == 0).all() and none.dash_power_rate[2] == pytest.approx(0.006)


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


def test_slice_faithful_model_and_what_the_log_values_explain(tmp_path):
    game = _game(tmp_path)
    r = check_physics(game)
    assert r["model"] == "faithful"
    assert r["transitions"] == _play_on_transitions(DATA / "game1_first200.rcg.gz")
    assert r["player_steps"] == 22 * r["transitions"]
    assert set(r["players"]) >= {"dash", "turn", "kick", "tackle", "collision"}
    assert set(r["ball"]) >= {"free", "kicked"}
    assert r["input"]["player_types_in_log"] == 18
    assert r["neck_exact"] == 1.0  # the neck rule is the server's
    assert r["collision_free_player_steps_within_noise"] >= 0.99
    assert r["ball"]["free"]["within_noise"] == 1.0  # free-rolling ball: the server's rule
    assert r["stamina"]["exact"] >= 0.99
    blind = check_physics(game, model="type0")
    assert blind["players"]["dash"]["within_noise"] < 0.8  # type 0 and effort 1 miss real dashes
    fixed = check_physics(game, model="type0", use_log_effort=True, use_log_types=True)
    assert fixed["players"]["dash"]["within_noise"] > 0.99
    assert fixed["players"]["dash"]["err_mean"] < blind["players"]["dash"]["err_mean"] / 1.5
    assert fixed["body_after_turn"]["within_noise"] > blind["body_after_turn"]["within_noise"]
    text = format_check_physics(fixed)
    assert "model type0 + use_log_effort, use_log_types" in text and "p:dash" in text


def test_max_frames_limits_the_replay(tmp_path):
    r = check_physics(_game(tmp_path), max_frames=40)
    assert r["frames"] == 40
    assert r["transitions"] == 40 - 25  # play_on from cycle 25; frames are cycles 1..40
    with pytest.raises(ValueError, match="max_frames must be >= 2"):
        check_physics(_game(tmp_path / "m"), max_frames=1)


def test_cli_json_and_text(tmp_path, capsys):
    game = _game(tmp_path)
    assert main(["rcg", "check-physics", str(game), "--json", "--max-frames", "60", "--model", "type0",
                 "--use-log-types"]) == 0
    r = json.loads(capsys.readouterr().out)
    for key in ("player_steps_within_noise", "ball_steps_within_noise", "cycles_all_within_noise"):
        assert 0.0 <= r[key] <= 1.0
    assert r["model"] == "type0" and r["use_log_types"] and not r["use_log_effort"]
    assert r["frames"] == 60
    assert main(["rcg", "check-physics", str(game), "--max-frames", "60"]) == 0
    assert "play_on transitions, model faithful" in capsys.readouterr().out


def test_cli_model_choices_are_the_modules():
    from ss2d_env.cli import build_parser

    parser = build_parser()
    rcg = next(a for a in parser._subparsers._group_actions[0].choices["rcg"]._subparsers._group_actions)
    check = rcg.choices["check-physics"]
    model = next(a for a in check._actions if a.dest == "model")
    assert tuple(model.choices) == MODELS
    assert model.default == MODELS[0]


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
    line = int(inp["malformed_examples"][0].split("game.rcl.gz:")[1].split(":")[0])
    with gzip.open(game / "raw" / "game.rcl.gz", "rt", encoding="latin-1") as fh:
        assert fh.read().splitlines()[line - 1].endswith("(dash abc)")  # the line named is the bad one
    assert inp["player_steps_excluded"] == 1
    clean = check_physics(_game(tmp_path / "c"))
    assert r["player_steps"] == clean["player_steps"] - 1
    assert "1 unknown and 1 malformed commands" in format_check_physics(r)


def test_bad_rcl_lines_are_counted(tmp_path):
    game = _game(tmp_path, rcl_lines=lambda lines: _insert_after_stamp(lines, "40,0", "Recv HELIOS_L_3: (dash 100"))
    r = check_physics(game)
    assert r["input"]["rcl_bad_lines"] == 1
    assert check_physics(_game(tmp_path / "c"))["input"]["rcl_bad_lines"] == 0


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
    r = check_physics(game)  # faithful falls back to type 0 for everyone
    assert r["model"] == "faithful" and r["input"]["player_types_in_log"] == 0
    assert "0 player types in the rcg" in format_check_physics(r)
    # type 0 with the log's effort is then the same model
    same = check_physics(game, model="type0", use_log_effort=True)
    assert r["players"]["dash"] == same["players"]["dash"]
    assert r["players"]["dash"]["within_noise"] < 0.8  # the real players are not type 0
    with pytest.raises(ValueError, match="no player_type lines"):
        check_physics(game, model="type0", use_log_types=True)


def test_rcl_of_other_teams_and_missing_files_and_unknown_model(tmp_path):
    game = _game(tmp_path, rcl_lines=lambda lines: [ln.replace("HELIOS_", "OTHER_") for ln in lines])
    with pytest.raises(ValueError, match="no player command of the rcg's teams"):
        check_physics(game)
    (game / "raw" / "game.rcl.gz").unlink()
    with pytest.raises(FileNotFoundError, match="no text log"):
        check_physics(game)
    with pytest.raises(FileNotFoundError):
        check_physics(tmp_path / "nowhere")
    with pytest.raises(ValueError, match="unknown model 'project'"):
        check_physics(_game(tmp_path / "m"), model="project")


# ---------------------------------------------------------------- the full real games (~40 s each)

def test_full_game1_faithful():
    shared_file("helios_games", "game1", "raw", "game.rcl.gz")
    game = shared_file("helios_games", "game1", "raw", "game.rcg.gz").parent.parent
    r = check_physics(game)
    assert r["transitions"] == 4583  # the count of play_on transitions
    assert r["player_steps_within_noise"] >= 0.99  # measured 0.999
    assert r["ball_steps_within_noise"] >= 0.99  # measured 0.9991
    assert r["cycles_all_within_noise"] >= 0.95  # measured 0.9788


def test_full_game0_faithful():
    shared_file("helios_games", "game0", "raw", "game.rcl.gz")
    game = shared_file("helios_games", "game0", "raw", "game.rcg.gz").parent.parent
    r = check_physics(game)
    assert r["player_steps_within_noise"] >= 0.99  # measured 0.9986
    assert r["ball_steps_within_noise"] >= 0.99  # measured 0.9979
    assert r["cycles_all_within_noise"] >= 0.95  # measured 0.9722
    assert r["input"]["unknown_commands"] == 0 and r["input"]["malformed_commands"] == 0
