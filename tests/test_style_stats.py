"""style_stats: known answers on tiny hand-built games, compare's checks, and one run on the real game0."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ss2d_env.realgames.style_stats import (
    classify_kicks,
    compare,
    detect_kicks,
    format_compare,
    kick_flag_agreement,
    mode_kind,
    plot_compare,
    team_stats,
    zone_index,
)
from ss2d_env.realgames.team_frames import GameFrames

from .conftest import shared_file

DECAY = 0.94


def _far_players(n: int) -> np.ndarray:
    """(n, 22, 4): everybody parked on the touch lines, far from a ball near the centre line."""
    p = np.zeros((n, 22, 4))
    p[:, :11, 0] = np.linspace(-45, 45, 11)
    p[:, :11, 1] = -33.0
    p[:, 11:, 0] = np.linspace(-45, 45, 11)
    p[:, 11:, 1] = 33.0
    return p


def _game(ball, players, modes=None, *, simulated=True, teams=("A", "B")) -> GameFrames:
    n = len(ball)
    modes = np.array(["play_on"] * n if modes is None else modes)
    return GameFrames("synthetic", teams, np.asarray(ball, float), np.asarray(players, float), modes,
                      np.zeros(n, np.int64), simulated=simulated)


def _mirror(g: GameFrames) -> GameFrames:
    """The same game with the sides swapped (x, y -> -x, -y; l <-> r)."""
    ball = -g.ball
    players = -np.concatenate([g.players[:, 11:], g.players[:, :11]], axis=1)
    swap = {"l": "r", "r": "l"}
    modes = [m[:-1] + swap[m[-1]] if m[-2:] in ("_l", "_r") else m for m in g.play_mode]
    return _game(ball, players, modes, simulated=g.simulated, teams=g.teams[::-1])


def _trajectory():
    """One pass l2 -> l3, then l3 dribbles (kicks again), then l3's last kick: known kick frames and places."""
    n = 60
    kicks = {5: (1, (2.0, 0.0)), 20: (2, (0.0, 0.8)), 35: (2, (-1.0, 0.0))}  # frame: (player index, velocity after)
    ball = np.zeros((n, 4))
    for t in range(1, n):
        if t in kicks:
            v = np.array(kicks[t][1])
            ball[t, 2:] = v
            ball[t, :2] = ball[t - 1, :2] + v / DECAY
        else:
            ball[t, 2:] = DECAY * ball[t - 1, 2:]
            ball[t, :2] = ball[t - 1, :2] + ball[t - 1, 2:]
    p = _far_players(n)
    p[:, 1, :2] = (-0.5, 0.0)  # l2 next to the ball at the start
    p[:, 2, :2] = ball[19, :2] + (0.0, 0.5)  # l3 waits where the ball is before its first kick
    p[20:, 2, :2] = ball[19:-1, :2] + (0.0, -0.5)  # then follows the ball
    return _game(ball, p), ball


# ---------------------------------------------------------------------------------------------- zones, modes

def test_zone_boundaries():
    ix, iy = zone_index([-52.5, -35.0, -35.0001, 0.0, 52.5, 60.0, -70.0], [-34.0, -17.0, -17.0001, 0.0, 17.0, 34.0, 50])
    assert ix.tolist() == [0, 1, 0, 3, 5, 5, 0]
    assert iy.tolist() == [0, 1, 0, 2, 3, 3, 3]
    ix, iy = zone_index([np.nan, 1.0], [0.0, np.inf])
    assert ix.tolist() == [-1, -1] and iy.tolist() == [-1, -1]


def test_mode_kinds():
    assert [mode_kind(m) for m in ("play_on", "kick_in_l", "indirect_free_kick_r", "before_kick_off", "goal_r",
                                   "offside_l", "foul_charge_r", "drop_ball", "back_pass_l", "time_over")] == [
        "play_on", "kick_in", "free_kick", "kick_off", "goal", "offside", "foul_charge", "other", "other", "other"]


def test_role_zone_means_and_counts():
    n = 40
    ball = np.zeros((n, 4))
    ball[:20, :2] = (-35.0, -17.0)  # zone (1, 1): on the lower boundaries
    ball[20:, :2] = (10.0, 20.0)  # zone (3, 3)
    p = _far_players(n)
    p[:20, 4, :2] = (-30.0, -10.0)
    p[20:, 4, :2] = (20.0, 5.0)
    p[20:30, 4, :2] = (22.0, 7.0)
    p[0, 6, :2] = np.nan  # l7 missing in one frame
    modes = ["play_on"] * 30 + ["kick_in_l"] * 10
    s = team_stats(_game(ball, p, modes), "left")
    mean, frames = np.array(s["role_zone_mean"]["mean"], float), np.array(s["role_zone_mean"]["frames"])
    assert frames[4, 1, 1] == 20 and frames[4, 3, 3] == 20 and frames[4].sum() == 40
    assert frames[6, 1, 1] == 19
    np.testing.assert_allclose(mean[4, 1, 1], (-30.0, -10.0))
    np.testing.assert_allclose(mean[4, 3, 3], (21.0, 6.0))
    assert np.isnan(mean[4, 0, 0]).all()
    on_mean = np.array(s["role_zone_mean_play_on"]["mean"], float)
    assert s["role_zone_mean_play_on"]["frames"][4][3][3] == 10
    np.testing.assert_allclose(on_mean[4, 3, 3], (22.0, 7.0))
    # the right side sees the same in its own frame
    r = team_stats(_mirror(_game(ball, p, modes)), "right")
    assert r["role_zone_mean"]["frames"] == s["role_zone_mean"]["frames"]
    np.testing.assert_allclose(np.array(r["role_zone_mean"]["mean"], float), mean, equal_nan=True)


def test_play_on_share_and_kinds():
    n = 10
    modes = ["play_on"] * 7 + ["kick_in_l", "corner_kick_r", "goal_l"]
    s = team_stats(_game(np.zeros((n, 4)), _far_players(n), modes), "left")
    assert s["play_on_share"] == pytest.approx(0.7)
    k = s["play_mode_shares"]["kinds"]
    assert k["play_on"] == pytest.approx(0.7) and k["kick_in"] == pytest.approx(0.1)
    assert k["corner_kick"] == pytest.approx(0.1) and k["goal"] == pytest.approx(0.1) and k["other"] == 0
    g = s["play_mode_shares"]["groups"]
    assert g["own_set_play"] == pytest.approx(0.1) and g["opp_set_play"] == pytest.approx(0.1)
    assert g["kick_off"] == pytest.approx(0.1)
    assert sum(k.values()) == pytest.approx(1.0)


# ---------------------------------------------------------------------------------------------- spread, speed

def test_spread_of_known_places():
    n = 4
    p = _far_players(n)
    xs, ys = np.meshgrid([-10.0, 10.0], [-20.0, -10.0, 0.0, 10.0, 20.0])
    p[:, 1:11, 0] = xs.ravel() + 5.0
    p[:, 1:11, 1] = ys.ravel()
    p[:, 0, :2] = (-50.0, 0.0)  # the goalie does not count
    p[3, 1:11, :2] *= 3.0  # a set-play frame does not count
    s = team_stats(_game(np.zeros((n, 4)), p, ["play_on"] * 3 + ["free_kick_l"]), "left")
    want = (2 * math.sqrt(500) + 2 * math.sqrt(200) + 10) * 2 / 10
    assert s["spread"]["mean_dist_m"] == pytest.approx(want, abs=1e-4)
    assert s["spread"]["length_m"] == pytest.approx(20.0)
    assert s["spread"]["width_m"] == pytest.approx(40.0)
    assert s["spread"]["frames"] == 3


def test_speeds():
    n = 3
    p = _far_players(n)
    p[:, 1:11, 2] = 0.1 * np.arange(2, 12)  # field players 0.2 .. 1.1 m/cycle
    p[:, 0, 2] = 5.0  # the goalie's does not count
    p[2, 1:11, 2] = 3.0  # nor a set play's
    s = team_stats(_game(np.zeros((n, 4)), p, ["play_on", "play_on", "kick_off_l"]), "left")
    assert s["speed"]["p50"] == pytest.approx(0.65)
    assert s["speed"]["p90"] == pytest.approx(1.01)
    assert s["speed"]["mean"] == pytest.approx(0.65)
    assert s["speed"]["samples"] == 20


# ---------------------------------------------------------------------------------------------- kicks

def test_kick_detection_pass_and_dribble():
    g, ball = _trajectory()
    k = detect_kicks(g)
    assert k["frame"].tolist() == [5, 20, 35] and k["player"].tolist() == [1, 2, 2]
    c = classify_kicks(g, k)
    assert c["kind"].tolist() == ["pass", "dribble", "other"]
    length = float(np.hypot(*(ball[19, :2] - ball[4, :2])))
    s = team_stats(g, "left")
    kk = s["kicks"]
    assert (kk["count"], kk["passes"], kk["dribbles"], kk["shots"], kk["other"]) == (3, 1, 1, 0, 1)
    assert kk["pass_length_p50"] == pytest.approx(length, abs=1e-3)
    assert kk["pass_length_mean"] == pytest.approx(length, abs=1e-3)
    assert kk["pass_direction_hist"] == [1.0] + [0.0] * 7  # straight forward
    zs = kk["zone_shares"]
    # the pass from (0, 0): zone (3, 2); the dribble from (21.4, 0) and the last kick from (21.4, 8.6): zone (4, 2)
    assert zs["kicks"][3][2] == 1 and zs["kicks"][4][2] == 2 and sum(map(sum, zs["kicks"])) == 3
    assert zs["pass"][3][2] == 1.0 and zs["dribble"][3][2] == 0.0
    assert zs["pass"][4][2] == 0.0 and zs["dribble"][4][2] == pytest.approx(0.5)
    assert zs["shot"][4][2] == 0 and zs["pass"][0][0] is None
    # mirrored: the right side makes the same pass in its own frame
    m = team_stats(_mirror(g), "right")["kicks"]
    assert (m["passes"], m["dribbles"], m["pass_direction_hist"][0]) == (1, 1, 1.0)
    assert m["pass_length_p50"] == pytest.approx(length, abs=1e-3)
    assert team_stats(g, "right")["kicks"]["count"] == 0


def test_soft_touch_and_stop_are_not_kicks():
    g, _ = _trajectory()
    ball = g.ball.copy()
    ball[20:, 2:] = ball[19, 2:] * DECAY ** np.arange(1, len(ball) - 19)[:, None]  # no kick at 20
    ball[20, 2:] += (0.0, 0.25)  # a touch below 0.3 m/cycle
    ball[35, 2:] = (0.3, 0.0)  # a stop: slower than 0.5 after
    assert detect_kicks(_game(ball, g.players))["frame"].tolist() == [5]


def test_restart_cuts_the_link_and_shots():
    g, _ = _trajectory()
    modes = np.array(["play_on"] * len(g))
    modes[10:12] = "kick_in_l"
    k = detect_kicks(_game(g.ball, g.players, modes))
    assert classify_kicks(_game(g.ball, g.players, modes), k)["kind"].tolist() == ["other", "dribble", "other"]
    # a hard kick at the goal mouth from 25 m: a shot; the same towards the corner flag: not
    p = _far_players(20)
    p[:, 9, :2] = (27.0, 3.0)
    shot = _game(_kicked((27.5, 3.0), (2.5, -0.2), 20), p)
    assert classify_kicks(shot, detect_kicks(shot))["kind"].tolist() == ["shot"]
    assert team_stats(shot, "left")["kicks"]["shots"] == 1
    wide = _game(_kicked((27.5, 3.0), (2.5, 1.5), 20), p)
    assert classify_kicks(wide, detect_kicks(wide))["kind"].tolist() == ["other"]
    # a slow kick that still rolls into the goal within 30 frames: a shot
    slow = _game(_kicked((49.0, 0.5), (0.6, 0.0), 20), p)
    p[:, 9, :2] = (48.5, 0.5)
    slow = _game(slow.ball, p)
    assert classify_kicks(slow, detect_kicks(slow))["kind"].tolist() == ["shot"]


def _kicked(start, vel, n: int, t0: int = 5) -> np.ndarray:
    """A ball resting at ``start`` kicked at frame ``t0`` to velocity ``vel``, then rolling with decay."""
    ball = np.zeros((n, 4))
    ball[:, :2] = start
    for t in range(t0, n):
        ball[t, 2:] = np.array(vel) * DECAY ** (t - t0)
        ball[t, :2] = ball[t - 1, :2] + (ball[t, 2:] / DECAY if t == t0 else ball[t - 1, 2:])
    return ball


# ---------------------------------------------------------------------------------------------- compare

def test_compare_with_itself_passes():
    g, _ = _trajectory()
    s = team_stats([g, g], "left")
    res = compare(s, s)
    assert res["max_role_zone_error_m"] == 0.0 and res["mean_role_zone_error_m"] == 0.0
    assert res["role_zone_cells_compared"] > 0
    assert res["play_on_share_diff"] == 0.0
    for key in ("spread_rel_error", "speed_p50_rel_error", "speed_p90_rel_error", "pass_length_rel_error"):
        assert res[key] == 0.0
    assert res["all_pass"] and all(c["pass"] for c in res["checks"].values())
    assert res["role_zone_error_m"][0][0][0] is None  # zone (0, 0) has no frame
    assert "role_zone_mean" not in res["a"] and "zone_shares" not in res["a"]["kicks"]
    json.dumps(res, allow_nan=False)
    text = format_compare(res)
    assert "| role zone max error |" in text and "FAIL" not in text and "| 11 |" in text
    # compare also takes games directly
    assert compare([g], [g], team_a="left", team_b="A")["all_pass"]


def test_compare_fails_far_apart():
    g, _ = _trajectory()
    p = g.players.copy()
    p[:, :11, :2] += (5.0, 0.0)
    res = compare(_game(g.ball, p), g)
    assert res["max_role_zone_error_m"] == pytest.approx(5.0)
    assert not res["checks"]["role_zone"]["pass"] and not res["all_pass"]
    assert "FAIL" in format_compare(res)


def test_absent_team_one_line_error():
    g, _ = _trajectory()
    with pytest.raises(ValueError, match=r"^team 'cyrus' plays in none of the 2 games under the given games "
                                         r"\(teams seen: A, B\)$"):
        team_stats([g, g], "cyrus")
    real = _game(g.ball, g.players, simulated=False, teams=("HELIOS_L", "HELIOS_R"))
    with pytest.raises(ValueError, match="a team is required"):
        compare([real], [g])
    assert team_stats([real], "helios")["meta"]["sides"] == 2


def test_plot_compare(tmp_path):
    pytest.importorskip("matplotlib")
    g, _ = _trajectory()
    s = team_stats([g, g], "left")
    out = plot_compare(s, s, tmp_path / "roles.png")
    assert out.stat().st_size > 1000


# ---------------------------------------------------------------------------------------------- real data

def test_real_game0_kicks_and_self_compare():
    game0 = shared_file("helios_games", "game0")
    agree = kick_flag_agreement(game0)
    assert agree["precision"] > 0.95 and agree["recall_strong"] > 0.99 and agree["kicker_agreement"] > 0.98
    assert agree["tackle_share_of_rest"] == 1.0
    s = team_stats(game0, "helios")
    assert s["meta"]["sides"] == 2 and s["play_on_share"] == pytest.approx(0.689, abs=1e-3)  # STATS.md
    assert s["kicks"]["shots"] >= 5 and s["kicks"]["passes"] > 100
    res = compare(s, s)
    assert res["all_pass"] and res["max_role_zone_error_m"] == 0.0
    with pytest.raises(ValueError, match=r"team 'cyrus' plays in none of the 1 games under .*HELIOS_L, HELIOS_R"):
        team_stats(game0, "cyrus")
