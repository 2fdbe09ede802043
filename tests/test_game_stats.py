"""game_stats: the STATS.md statistics on hand-made frames, the real game1 slice and the full real games."""

from __future__ import annotations

import gc
import json
import math
import weakref
from pathlib import Path

import numpy as np
import pytest

from ss2d_env.io.rcg import PLAYER_FIELDS, RcgFrame, read_rcg
from ss2d_env.realgames.game_stats import (
    STATISTICS,
    StatsAccumulator,
    format_statistics,
    game_statistics,
    simulated_statistics,
)

from .conftest import DATA, shared_file

F = {name: k for k, name in enumerate(PLAYER_FIELDS)}


def make_frame(cycle, mode="play_on", *, x=0.0, neck=0.0, width=120.0, ball_x=0.0, score=(0, 0)):
    """A frame whose 22 players stand at y = 3 * index, x = ``x`` (scalar or (22,)), goalies flagged."""
    players = np.zeros((22, len(PLAYER_FIELDS)))
    players[:, F["x"]] = x
    players[:, F["y"]] = 3.0 * np.arange(22)
    players[:, F["neck"]] = neck
    players[:, F["view_width"]] = width
    players[:, F["state"]] = 0x1
    players[[0, 11], F["state"]] = 0x9
    return RcgFrame(cycle, cycle, 0, mode, score, np.array([ball_x, 0.0, 0.0, 0.0]), players)


def test_displacement_known_answer():
    frames = [make_frame(t, x=0.5 * t, ball_x=1.2 * t) for t in (1, 2, 3)]
    s = game_statistics(frames)
    assert s["disp_p50"] == pytest.approx(0.5) and s["disp_p99"] == pytest.approx(0.5)
    assert s["ball_disp_p50"] == pytest.approx(1.2)
    assert s["play_on"] == 1.0


def test_pairs_only_consecutive_play_on_cycles():
    # 1->2 moves 0.5 (kept); 2->3 into a kick-in, 3->4 out of it, 5->7 a cycle gap, 7->7 a stoppage show: all dropped
    frames = [make_frame(1, x=0.0), make_frame(2, x=0.5), make_frame(3, "kick_in_l", x=10.0),
              make_frame(4, x=20.0), make_frame(5, x=20.5), make_frame(7, x=40.0), make_frame(7, x=45.0)]
    s = game_statistics(frames)
    assert s["disp_p50"] == pytest.approx(0.5) and s["disp_p99"] == pytest.approx(0.5)
    assert s["play_on"] == pytest.approx(6 / 7)


def test_play_on_share_from_play_modes():
    modes = ["play_on", "play_on", "kick_in_l", "play_on", "goal_l", "play_on", "play_on", "free_kick_r"]
    s = game_statistics(make_frame(t + 1, m) for t, m in enumerate(modes))
    assert s["play_on"] == pytest.approx(5 / 8)


def test_width_shares_in_play_on_only():
    width = np.array([60.0] * 11 + [120.0] * 6 + [180.0] * 5)
    frames = [make_frame(1, width=width), make_frame(2, width=width), make_frame(3, "kick_in_r", width=180.0)]
    s = game_statistics(frames)
    assert (s["narrow"], s["normal"], s["wide"]) == pytest.approx((11 / 22, 6 / 22, 5 / 22))
    left = game_statistics(frames, side="l")
    assert (left["narrow"], left["normal"], left["wide"]) == (1.0, 0.0, 0.0)


def test_neck_and_width_changes():
    w1 = np.full(22, 120.0)
    w2 = w1.copy()
    w2[3] = 60.0  # one player changes width in the first of two pairs
    frames = [make_frame(1, neck=-30.0, width=w1), make_frame(2, neck=30.0, width=w2),
              make_frame(3, neck=-30.0, width=w2)]
    s = game_statistics(frames)
    assert s["abs_neck"] == pytest.approx(30.0)
    assert s["neck_move_p50"] == pytest.approx(60.0)
    assert s["width_changes_per100"] == pytest.approx(100 / 44)
    assert game_statistics(frames, side="r")["width_changes_per100"] == 0.0


def test_spread_is_mean_over_frames_of_outfield_std():
    x1 = np.r_[-50.0, np.arange(1.0, 11.0), 50.0, 2 * np.arange(1.0, 11.0)]  # goalies far away: not counted
    x2 = np.r_[-50.0, np.zeros(10), 50.0, np.zeros(10)]  # a frame where everyone else stands on x = 0
    frames = [make_frame(1, x=x1), make_frame(2, x=x2), make_frame(3, "goal_l", x=np.arange(22.0) * 9)]
    std = np.sqrt(8.25)  # population std of 1..10
    assert game_statistics(frames, side="l")["spread_x"] == pytest.approx(std / 2)
    assert game_statistics(frames, side="r")["spread_x"] == pytest.approx(2 * std / 2)
    assert game_statistics(frames)["spread_x"] == pytest.approx((std / 2 + std) / 2)
    # y = 3 * index: outfield rows 1..10 and 12..21 have the std of 3 * (1..10) in every frame
    assert game_statistics(frames)["spread_y"] == pytest.approx(3 * std)


def test_goals_from_the_last_frame():
    frames = [make_frame(1, score=(0, 0)), make_frame(2, score=(2, 0)), make_frame(3, "goal_r", score=(3, 1))]
    assert game_statistics(frames)["goals"] == 4
    assert game_statistics(frames, side="l")["goals"] == 3
    assert game_statistics(frames, side="r")["goals"] == 1


def test_games_are_pooled_never_paired_and_goals_averaged():
    acc = StatsAccumulator()
    for f in [make_frame(1, x=0.0), make_frame(2, x=0.5, score=(2, 0))]:
        acc.add(f)
    acc.end_game()
    # the next game starts one cycle later, far away: pairing across games would give a 30 m step
    for f in [make_frame(3, x=30.0), make_frame(4, x=30.5, score=(0, 0))]:
        acc.add(f)
    s = acc.result()
    assert s["disp_p99"] == pytest.approx(0.5)
    assert s["goals"] == pytest.approx(1.0)


def test_frames_are_not_kept():
    frame = make_frame(1)
    ref = weakref.ref(frame)
    acc = StatsAccumulator()
    acc.add(frame)
    del frame
    gc.collect()
    assert ref() is None


def test_bad_input_errors():
    with pytest.raises(ValueError, match="side"):
        game_statistics([make_frame(1)], side="left")
    with pytest.raises(ValueError, match="no frames"):
        game_statistics(iter(()))
    with pytest.raises(ValueError, match="cycles"):
        simulated_statistics(None, [0], 0)
    with pytest.raises(ValueError, match="seed"):
        simulated_statistics(None, [], 100)


def test_no_play_on_pairs_give_nan():
    s = game_statistics([make_frame(1, "kick_off_l"), make_frame(2, "play_on")])
    assert math.isnan(s["disp_p50"]) and math.isnan(s["neck_move_p50"]) and math.isnan(s["width_changes_per100"])
    assert s["play_on"] == 0.5 and s["narrow"] == 0.0  # the play_on frame still counts for shares


def test_format_statistics_table():
    a = {k: 0.0 for k in STATISTICS}
    a.update(play_on=0.67123, disp_p99=1.0234, goals=10.0, neck_move_p50=58.0)
    b = {"play_on": float("nan")}
    lines = format_statistics({"game1": a, "sim": b}).splitlines()
    assert lines[0] == "| statistic | game1 | sim |"
    assert lines[1] == "|---|---|---|"
    assert len(lines) == 2 + len(STATISTICS)
    assert lines[2] == "| play_on | 0.671 | n/a |"
    assert "| disp_p99 | 1.02 |  |" in lines
    assert "| goals | 10 |  |" in lines and "| neck_move_p50 | 58 |  |" in lines


def test_game1_slice_golden():
    # expected values from an independent vectorised computation over the slice's 200 shows (all frames in
    # arrays, pairs by mask), not from this module
    _, frames = read_rcg(DATA / "game1_first200.rcg.gz")
    s = game_statistics(frames)
    expected = {"play_on": 0.71, "disp_p50": 0.385753, "disp_p90": 0.700763, "disp_p99": 0.83157,
                "ball_disp_p50": 0.631966, "ball_disp_p90": 2.008319, "ball_disp_p99": 2.933321,
                "narrow": 0.356594, "normal": 0.372279, "wide": 0.271127, "abs_neck": 59.701985,
                "neck_move_p50": 57.0, "width_changes_per100": 7.142857, "spread_x": 11.397013,
                "spread_y": 12.930707, "goals": 0.0}
    for key, value in expected.items():
        assert s[key] == pytest.approx(value, abs=2e-6), key


def stats_md_table() -> dict[str, dict[str, str]]:
    """STATS.md's table as {column: {statistic: printed text}}."""
    text = shared_file("helios_games", "STATS.md").read_text(encoding="utf-8")
    rows = [line.strip().strip("|").split("|") for line in text.splitlines() if line.startswith("|")]
    head = [c.strip() for c in rows[0]]
    assert head[0] == "statistic"
    table: dict[str, dict[str, str]] = {c: {} for c in head[1:]}
    for row in rows[2:]:
        cells = [c.strip() for c in row]
        for col, cell in zip(head[1:], cells[1:]):
            table[col][cells[0]] = cell
    return table


def half_unit(printed: str) -> float:
    """Half a unit of the last printed digit: '0.671' -> 0.0005, '58' -> 0.5."""
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return 0.5 * 10.0 ** -decimals + 1e-12


@pytest.mark.parametrize("game, columns", [("game1", {"game1": None}), ("game0", {"game0": None}),
                                           ("game7", {"game7 l": "l", "game7 r": "r"})])
def test_full_games_match_stats_md(game, columns):
    table = stats_md_table()
    _, frames = read_rcg(shared_file("helios_games", game, "raw", "game.rcg.gz"))
    accs = {col: StatsAccumulator(side) for col, side in columns.items()}
    for frame in frames:  # one pass over the log for all columns
        for acc in accs.values():
            acc.add(frame)
    for col, acc in accs.items():
        got = acc.result()
        assert set(table[col]) == set(STATISTICS)
        for stat, printed in table[col].items():
            assert abs(got[stat] - float(printed)) <= half_unit(printed), (col, stat, got[stat], printed)


def test_simulated_statistics_small_games():
    seeds = [3, 4]
    out = simulated_statistics({"left_team": "counter", "right_team": "pressing"}, seeds, 150)
    assert set(out) == {"both", "l", "r"}
    both, left, right = out["both"], out["l"], out["r"]
    assert set(both) == set(STATISTICS)
    # view widths arrive as cone degrees (60/120/180): every play_on player-frame is one of the three
    assert both["narrow"] + both["normal"] + both["wide"] == pytest.approx(1.0)
    assert both["goals"] == pytest.approx(left["goals"] + right["goals"])
    assert both["spread_x"] == pytest.approx((left["spread_x"] + right["spread_x"]) / 2)
    assert both["play_on"] == left["play_on"] == right["play_on"]
    # the same games, frame by frame, through game_statistics: the config (styles, cycles) was honoured
    from ss2d_env.io.episodes import record_game
    from ss2d_env.io.rcg import episode_frames

    acc = StatsAccumulator("l")
    for seed in seeds:
        episode = record_game({"left_team": "counter", "right_team": "pressing", "max_cycles": 150}, seed)
        assert episode.cycles == 150
        for frame in episode_frames(episode):
            acc.add(frame)
        acc.end_game()
    assert acc.result() == pytest.approx(left, nan_ok=True)


def load_calibration():
    """benchmarks/calibration.py as a module (it is a script, not part of the package)."""
    import importlib.util

    path = Path(__file__).resolve().parent.parent / "benchmarks" / "calibration.py"
    spec = importlib.util.spec_from_file_location("calibration_script", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_calibration_moved_lines():
    cal = load_calibration()
    real = {"game1": {"disp_p50": 0.35, "goals": 10.0}, "game0": {"disp_p50": 0.39, "goals": 6.0}}
    before = {"sim a v b": {"disp_p50": 0.30, "goals": 8.0}, "sim a v b l": {"disp_p50": 0.30, "goals": 2.0}}
    after = {**real, "sim a v b": {"disp_p50": 0.34, "goals": 8.5}, "sim a v b l": {"disp_p50": 0.25, "goals": 5.0}}
    lines = cal.moved(before, after)
    assert lines[2:] == [
        "| sim a v b | disp_p50 | 0.3 | 0.34 | +13% | 0.37 | no |",  # goals +6 %: not listed
        "| sim a v b l | disp_p50 | 0.3 | 0.25 | -17% | 0.37 | yes |",
        "| sim a v b l | goals | 2 | 5 | +150% | 4 | no |",  # one team: half the real games' goals
    ]


def test_calibration_script_smoke(tmp_path):
    cal = load_calibration()
    out = tmp_path / "cal.md"
    cal.main(["--games", "1", "--cycles", "60", "--no-real", "--out", str(out), "--label", "smoke"])
    data = json.loads(out.with_suffix(".json").read_text())
    assert set(data["rows"]) == {f"sim {a} v {b}{s}" for a, b in cal.MATCHES for s in ("", " l", " r")}
    assert out.read_text().startswith("Simulation code: smoke; 1 games x 60 cycles")
    assert "| statistic | sim possession v pressing |" in out.read_text()
    # a baseline whose play_on was twice as high: listed as moved by -50 %
    base = {"rows": {k: {**v, "play_on": 2 * v["play_on"]} for k, v in data["rows"].items()}}
    (tmp_path / "base.json").write_text(json.dumps(base))
    cal.main(["--games", "1", "--cycles", "60", "--no-real", "--out", str(out), "--baseline",
              str(tmp_path / "base.json")])
    moved_rows = [line for line in out.read_text().splitlines() if "| play_on |" in line and "-50%" in line]
    assert len(moved_rows) == 6
    with pytest.raises(FileNotFoundError, match="nothere.json"):
        cal.main(["--no-real", "--out", str(out), "--baseline", str(tmp_path / "nothere.json")])


def _line(style):
    """Mean home x of the outfield players plus the style's line push [m, own frame]."""
    return float(np.asarray(style.formation)[1:, 0].mean()) + style.line_offset


def test_calibrated_styles_stay_distinct():
    from ss2d_env.core.teams.scripted import STYLES

    pos, press, counter = STYLES["possession"], STYLES["pressing"], STYLES["counter"]
    # pressing: the highest line, two chasers, pressing from the halfway line; counter: the deepest block
    assert _line(press) > _line(pos) > _line(counter)
    assert press.chasers > pos.chasers and press.press_from_x > pos.press_from_x
    # possession passes first, pressing dribbles first
    assert pos.pass_bias > counter.pass_bias > press.pass_bias
    for style in STYLES.values():
        assert 0.0 < style.view_narrow_within < style.view_wide_beyond, style.name


def test_counter_view_thresholds_closer_to_stats_md(monkeypatch):
    # STATS.md (game1, game0): helios-base looks narrow/normal/wide 0.28/0.43/0.28 of the play_on time.
    # The counter team's re-calibrated thresholds must come closer to it than the former 15/30 m.
    import dataclasses

    from ss2d_env.core.teams import scripted

    real = np.array([0.284, 0.435, 0.281])
    config = {"left_team": "counter", "right_team": "pressing"}

    def deviation():
        out = simulated_statistics(config, [0], 600)["l"]
        shares = np.array([out[w] for w in ("narrow", "normal", "wide")])
        assert all(0.1 < s < 0.65 for s in shares), shares  # all three widths in use
        return float(np.abs(shares - real).sum())

    calibrated = deviation()
    former = dataclasses.replace(scripted.STYLES["counter"], view_narrow_within=15.0, view_wide_beyond=30.0)
    monkeypatch.setitem(scripted.STYLES, "counter", former)
    assert calibrated < deviation() - 0.03
