"""Hearing statistics (realgames/hearing_stats.py): heard updates and the share of rows last updated by hearing.

Known answers worked by hand on short pos_count series, a synthetic belief file, an independent
per-player implementation on the real game0 belief (when ../shared is present), the simulated
games with and without communication, and the two CLI commands.
"""

from __future__ import annotations

import csv
import gzip
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ss2d_env.realgames.hearing_stats import (
    belief_pos_counts,
    format_hearing,
    hearing_stats,
    mean_stats,
    real_hearing_stats,
    simulated_hearing_stats,
)

from .test_ball_watch import ScriptedMatch

GAME0 = Path(__file__).resolve().parents[2] / "shared" / "data" / "helios_games" / "game0"


def _col(*xs):
    return np.array(xs, dtype=np.int64)[:, None]


def test_heard_update_and_origins_by_hand():
    # frame:   0  1  2  3  4  5  6  7
    # count:   0  1  2  1  2  3  0  1   -> one heard update (frame 3: 1 after 2)
    # origin:  s  s  s  h  h  h  s  s   -> 1-2 rows: s s h h s = 2/5 heard; 3-5: the 3 (heard)
    st = hearing_stats(_col(0, 1, 2, 1, 2, 3, 0, 1))
    assert st["updates"] == 1 and st["frames"] == 8 and st["updates_per_frame"] == pytest.approx(1 / 8)
    assert st["share"]["1-2"] == pytest.approx(0.4) and st["rows"]["1-2"] == 5
    assert st["share"]["3-5"] == 1.0 and st["rows"]["3-5"] == 1
    assert st["share"]["6-10"] is None and st["rows"][">10"] == 0


def test_a_player_appearing_at_one_was_heard():
    st = hearing_stats(_col(-1, 1, 2))
    assert st["updates"] == 1 and st["share"]["1-2"] == 1.0 and st["rows"]["1-2"] == 2


def test_the_first_frame_has_no_known_past():
    # a series starting at 1 may be one cycle after a sighting: neither an update nor a known origin
    st = hearing_stats(_col(1, 2, 0, 1))
    assert st["updates"] == 0 and st["rows"]["1-2"] == 1 and st["share"]["1-2"] == 0.0


def test_unknown_origin_is_left_out():
    # appears at 3 (origin unknown: 3 and 4 left out), then seen (0) and aged (1: seen)
    st = hearing_stats(_col(-1, 3, 4, 0, 1))
    assert st["updates"] == 0
    assert st["rows"]["3-5"] == 0 and st["share"]["3-5"] is None
    assert st["rows"]["1-2"] == 1 and st["share"]["1-2"] == 0.0


def test_forgotten_at_thirty():
    # 29 is a seen row above 10; 30 = dropped, so the following 1 is a heard update of an absent player
    st = hearing_stats(_col(0, 29, 30, 1))
    assert st["rows"][">10"] == 1 and st["share"][">10"] == 0.0
    assert st["updates"] == 1 and st["share"]["1-2"] == 1.0


def test_uncounted_frames_carry_the_series():
    st = hearing_stats(_col(0, 1, 2, 1), counted=np.array([True, True, True, False]))
    assert st["frames"] == 3 and st["updates"] == 0
    assert st["rows"]["1-2"] == 2 and st["share"]["1-2"] == 0.0
    # the same frame counted: the update and its heard row appear
    st = hearing_stats(_col(0, 1, 2, 1))
    assert st["updates"] == 1 and st["share"]["1-2"] == pytest.approx(1 / 3)


def test_columns_are_independent():
    both = hearing_stats(np.hstack([_col(0, 1, 2, 1), _col(-1, 1, 0, 1)]))
    assert both["updates"] == 2  # column 0 at frame 3, column 1 at frame 1
    assert both["updates_per_frame"] == pytest.approx(0.5)


def test_bad_shapes_are_refused():
    with pytest.raises(ValueError, match="frames, players"):
        hearing_stats(np.zeros(5))
    with pytest.raises(ValueError, match="one entry per frame"):
        hearing_stats(np.zeros((4, 2)), counted=np.ones(3, dtype=bool))


def test_mean_stats_skips_missing_shares():
    a = {"updates_per_frame": 0.5, "share": {"1-2": 0.1, "3-5": None, "6-10": 0.5, ">10": 0.4}}
    b = {"updates_per_frame": 0.7, "share": {"1-2": 0.3, "3-5": 0.2, "6-10": None, ">10": 0.2}}
    m = mean_stats([a, b])
    assert m["updates_per_frame"] == pytest.approx(0.6)
    assert m["share"] == pytest.approx({"1-2": 0.2, "3-5": 0.2, "6-10": 0.5, ">10": 0.3})
    table = format_hearing({"real": a, "sim": b}, "real")
    assert "| sim / real | 1.40 |" in table  # 0.7 / 0.5: outside 25 %
    assert "3.00" in table and "0.50" in table  # 0.3 / 0.1 and 0.2 / 0.4


_FIELDS = ["frame", "cycle", "stopped", "obs_side", "obs_unum", "kind", "target_side", "target_unum", "pos_count"]


def _belief(path: Path, rows) -> Path:
    with gzip.open(path, "wt", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(_FIELDS)
        for frame, stopped, kind, side, unum, pc in rows:
            w.writerow([frame, frame, stopped, "l", 9, kind, side, unum, pc])
    return path


def test_belief_pos_counts_by_hand(tmp_path):
    path = _belief(tmp_path / "belief_l_9.csv.gz", [
        (-1, -1, "t", "l", 2, 0),  # frame -1: skipped
        (0, 0, "self", "l", 9, 0), (0, 0, "t", "l", 2, 0), (0, 0, "o", "r", 1, 3), (0, 0, "t", "l", 9, 0),
        (1, 1, "t", "l", 2, 1), (1, 1, "ut", "l", 0, 0),  # an unnumbered teammate: not a column
        (2, 0, "o", "r", 1, 1)])
    pc, counted = belief_pos_counts(path)
    assert pc.shape == (3, 21)
    assert list(pc[:, 1]) == [0, 1, -1]  # l_2: the second column (teammates 1..11 but 9, then r 1..11)
    assert list(pc[:, 10]) == [3, -1, 1]  # r_1: the first opponent
    assert (np.delete(pc, [1, 10], axis=1) == -1).all()
    assert list(counted) == [True, False, True]


def test_belief_file_errors_name_the_problem(tmp_path):
    with pytest.raises(ValueError, match="belief_<side>_<unum>"):
        belief_pos_counts(_belief(tmp_path / "beliefs.csv.gz", [(0, 0, "t", "l", 2, 0)]))
    bad = _belief(tmp_path / "belief_l_9.csv.gz", [(0, 0, "t", "l", 2, 0), (1, 0, "t", "l", 2, "x")])
    with pytest.raises(ValueError, match=r"belief_l_9.csv.gz:3"):
        belief_pos_counts(bad)
    with pytest.raises(FileNotFoundError, match="belief_"):
        real_hearing_stats(tmp_path / "nothing")


def _independent(path: Path) -> tuple[float, dict]:
    """A per-player dictionary walk of the definition (not the module's arrays)."""
    series, stopped = {}, {}
    with gzip.open(path, "rt") as fh:
        for r in csv.DictReader(fh):
            f = int(r["frame"])
            if f < 0:
                continue
            stopped[f] = r["stopped"] != "0"
            key = (r["target_side"], int(r["target_unum"]))
            if r["kind"] in ("t", "o") and key != ("l", 9) and key[1] > 0:
                series.setdefault(key, {})[f] = int(r["pos_count"])
    ups, heard, rows = 0, {}, {}
    for d in series.values():
        origin = None
        for f in range(max(stopped) + 1):
            pc = d.get(f)
            pc = None if pc is None or pc >= 30 else pc
            prev = d.get(f - 1, -2 if f == 0 else None)
            prev = None if prev is None or prev >= 30 else prev
            if pc is None:
                origin = None
                continue
            if pc == 0:
                origin = "seen"
            elif pc == 1 and prev not in (0, -2):
                origin = "heard"
                ups += not stopped[f]
            elif prev is None or prev == -2:
                origin = None
            if pc >= 1 and origin is not None and not stopped[f]:
                b = "1-2" if pc <= 2 else "3-5" if pc <= 5 else "6-10" if pc <= 10 else ">10"
                rows[b] = rows.get(b, 0) + 1
                heard[b] = heard.get(b, 0) + (origin == "heard")
    frames = sum(not s for s in stopped.values())
    return ups / frames, {b: heard[b] / rows[b] for b in rows}


@pytest.mark.skipif(not GAME0.exists(), reason="the real games are in ../shared/data (not in a fresh clone)")
def test_real_belief_matches_an_independent_walk():
    path = GAME0 / "belief_l_9.csv.gz"
    ups, share = _independent(path)
    st = hearing_stats(*belief_pos_counts(path))
    assert st["updates_per_frame"] == pytest.approx(ups)
    assert st["share"] == pytest.approx(share)
    assert 0.5 < ups < 0.9 and 0.05 < share["1-2"] < 0.2  # the order of magnitude


def test_simulated_games_hear_only_with_communication():
    on = simulated_hearing_stats(games=1, cycles=150, seed=3)
    off = simulated_hearing_stats(games=1, cycles=150, seed=3, config={"communication": False})
    assert on["mean"]["updates_per_frame"] > 0.2
    assert off["mean"]["updates_per_frame"] == 0.0 and off["all_field"]["updates_per_frame"] == 0.0
    assert all(v in (0.0, None) for v in off["mean"]["share"].values())
    assert set(on["observers"]) == {"5", "9", "10", "16", "20"}
    with pytest.raises(ValueError, match="games and cycles"):
        simulated_hearing_stats(games=0)


def test_cli_hearing_commands(tmp_path):
    game = tmp_path / "g"
    game.mkdir()
    _belief(game / "belief_l_9.csv.gz", [(0, 0, "t", "l", 2, 0), (1, 0, "t", "l", 2, 1), (2, 0, "t", "l", 2, 1)])
    run = [sys.executable, "-m", "ss2d_env"]
    out = subprocess.run(run + ["rcg", "hearing-stats", str(game), "--json"], capture_output=True, text=True,
                         check=True).stdout
    res = json.loads(out)["g"]["observers"]["l_9"]
    assert res["updates"] == 1 and res["updates_per_frame"] == pytest.approx(1 / 3)
    out = subprocess.run(run + ["bench", "hearing", "--games", "1", "--cycles", "40", "--real", str(game)],
                         capture_output=True, text=True, check=True).stdout
    assert "| real (g) |" in out and "simulated, shirts l5 l9 l10 r5 r9 / real (g)" in out
    bad = subprocess.run(run + ["rcg", "hearing-stats", str(tmp_path / "missing")], capture_output=True, text=True)
    assert bad.returncode != 0 and "belief_" in bad.stderr and "Traceback" not in bad.stderr


def test_the_buckets_edges():
    # seen at 0, then aged 1..29: rows 1-2: 2, 3-5: 3, 6-10: 5, >10: 11..29 = 19, none heard
    st = hearing_stats(_col(*range(30)))
    assert st["rows"] == {"1-2": 2, "3-5": 3, "6-10": 5, ">10": 19}
    assert st["share"] == {"1-2": 0.0, "3-5": 0.0, "6-10": 0.0, ">10": 0.0}
    # heard at 1 after an absence, aged to 29, dropped at 30: the same rows, all heard, one update
    st = hearing_stats(_col(-1, *range(1, 31)))
    assert st["rows"] == {"1-2": 2, "3-5": 3, "6-10": 5, ">10": 19} and st["updates"] == 1
    assert st["share"] == {"1-2": 1.0, "3-5": 1.0, "6-10": 1.0, ">10": 1.0}


def test_a_player_back_after_being_dropped_has_an_unknown_origin():
    # 30 = dropped (absent), so the 2 after it has no known origin: left out of 1-2
    st = hearing_stats(_col(0, 29, 30, 2))
    assert st["rows"] == {"1-2": 0, "3-5": 0, "6-10": 0, ">10": 1} and st["share"]["1-2"] is None
    assert st["updates"] == 0


def test_counted_is_a_mask_even_as_zeros_and_ones():
    # frame 0 (absent) not counted; the heard 1 at frame 1 and its aged 2 are: 1 update, 2 heard rows
    st = hearing_stats(_col(-1, 1, 2, 0), counted=[0, 1, 1, 1])
    assert st["frames"] == 3 and st["updates"] == 1
    assert st["rows"]["1-2"] == 2 and st["share"]["1-2"] == 1.0


def test_no_counted_frame_gives_no_rate():
    st = hearing_stats(_col(0, 1, 2, 1), counted=np.zeros(4, dtype=bool))
    assert st["frames"] == 0 and st["updates"] == 0 and st["updates_per_frame"] is None
    assert all(v is None for v in st["share"].values()) and all(n == 0 for n in st["rows"].values())


def test_mean_stats_of_nothing_known():
    none = {"updates_per_frame": None, "share": {"1-2": None, "3-5": None, "6-10": None, ">10": None}}
    m = mean_stats([none, none])
    assert m == {"updates_per_frame": None, "share": none["share"], "observers": 2}


_REAL = {"updates_per_frame": 0.5, "share": {"1-2": 0.25, "3-5": 0.5, "6-10": 0.0, ">10": 0.4}}
_SIM = {"updates_per_frame": 0.625, "share": {"1-2": 0.3, "3-5": 0.25, "6-10": 0.5, ">10": None}}
_HEAD = ("|  | heard updates / frame | heard share 1-2 | heard share 3-5 | heard share 6-10 | heard share >10 |\n"
         "|---|---|---|---|---|---|\n")


def test_format_hearing_table_by_hand():
    # ratios sim / real: 0.625 / 0.5 = 1.25 (exactly 25 % off: ok), 0.3 / 0.25 = 1.2 (ok),
    # 0.25 / 0.5 = 0.5, reference 0 -> "-", value None -> "-"; the reference row gets no ratio row
    assert format_hearing({"real": _REAL, "sim": _SIM}, "real") == _HEAD + (
        "| real | 0.500 | 25.0 % | 50.0 % | 0.0 % | 40.0 % |\n"
        "| sim | 0.625 | 30.0 % | 25.0 % | 50.0 % | - |\n"
        "| sim / real | 1.25 ok | 1.20 ok | 0.50 | - | - |")


def test_format_hearing_without_reference_and_tolerance():
    assert format_hearing({"sim": _SIM}) == _HEAD + "| sim | 0.625 | 30.0 % | 25.0 % | 50.0 % | - |"
    # a tighter tolerance: 1.25 and 1.2 are no longer ok
    assert format_hearing({"real": _REAL, "sim": _SIM}, "real", tolerance=0.1).endswith(
        "| sim / real | 1.25 | 1.20 | 0.50 | - | - |")
    # a ratio of exactly 1 is ok
    assert format_hearing({"a": _REAL, "b": _REAL}, "a").endswith(
        "| b / a | 1.00 ok | 1.00 ok | 1.00 ok | - | 1.00 ok |")


def test_belief_columns_of_a_right_observer(tmp_path):
    # r_5's columns: r_1..r_11 but r_5 (0..9), then l_1..l_11 (10..20)
    path = _belief(tmp_path / "belief_r_5.csv.gz", [
        (0, 0, "t", "r", 1, 0), (0, 0, "t", "r", 6, 2), (0, 0, "o", "l", 3, 4), (0, 0, "t", "r", 5, 0)])
    pc, counted = belief_pos_counts(path)
    assert pc.shape == (1, 21) and list(counted) == [True]
    assert pc[0, 0] == 0 and pc[0, 4] == 2 and pc[0, 12] == 4
    assert (np.delete(pc[0], [0, 4, 12]) == -1).all()


def test_belief_frames_missing_entirely_are_not_counted(tmp_path):
    path = _belief(tmp_path / "belief_l_9.csv.gz", [(0, 0, "t", "l", 2, 0), (2, 0, "t", "l", 2, 2)])
    pc, counted = belief_pos_counts(path)
    assert list(counted) == [True, False, True] and list(pc[:, 1]) == [0, -1, 2]


def test_a_belief_without_rows_in_play_is_refused(tmp_path):
    path = _belief(tmp_path / "belief_l_9.csv.gz", [(-1, -1, "t", "l", 2, 0)])
    with pytest.raises(ValueError, match=r"belief_l_9\.csv\.gz: no belief rows"):
        belief_pos_counts(path)


def test_real_hearing_stats_per_observer_and_mean(tmp_path):
    # l_9 hears l_2 at frame 2 (1 after 1): 1 update in 3 frames, rows 1-2 seen + heard
    _belief(tmp_path / "belief_l_9.csv.gz", [(0, 0, "t", "l", 2, 0), (1, 0, "t", "l", 2, 1), (2, 0, "t", "l", 2, 1)])
    # r_5 sees l_3 and lets it age: no update, rows 1-2 both seen
    _belief(tmp_path / "belief_r_5.csv.gz", [(0, 0, "o", "l", 3, 0), (1, 0, "o", "l", 3, 1), (2, 0, "o", "l", 3, 2)])
    res = real_hearing_stats(tmp_path)
    assert list(res["observers"]) == ["l_9", "r_5"]
    l9, r5 = res["observers"]["l_9"], res["observers"]["r_5"]
    assert l9["updates"] == 1 and l9["updates_per_frame"] == pytest.approx(1 / 3) and l9["share"]["1-2"] == 0.5
    assert r5["updates"] == 0 and r5["rows"]["1-2"] == 2 and r5["share"]["1-2"] == 0.0
    assert res["mean"]["observers"] == 2 and res["mean"]["updates_per_frame"] == pytest.approx(1 / 6)
    assert res["mean"]["share"]["1-2"] == pytest.approx(0.25)
    assert list(real_hearing_stats(tmp_path, observers=("r_5",))["observers"]) == ["r_5"]
    with pytest.raises(FileNotFoundError, match=r"belief_\{l_5,l_9,l_10,r_5,r_9\}\.csv\.gz"):
        real_hearing_stats(tmp_path / "empty")


@pytest.fixture
def scripted(monkeypatch):
    """``core.match.Match`` replaced by the scripted four-step match of tests/test_ball_watch.py."""
    import ss2d_env.core.match as match_module

    monkeypatch.setattr(match_module, "Match", ScriptedMatch)
    monkeypatch.setattr(ScriptedMatch, "made", [])
    return ScriptedMatch


def test_simulated_hearing_stats_on_a_scripted_match(scripted, capsys):
    # each observer's 21 other players count 0, 1, 2, 1 over the 4 steps: 21 updates in 4 frames,
    # rows 1-2: 42 seen, 21 heard; the ball's column (0, 0, 1, 0) and the observer's own (1, 1, 1, 1)
    # are not counted. Ball watch (tests/test_ball_watch.py): 59 sees, 39 show the ball, 20 its velocity
    res = simulated_hearing_stats(games=2, cycles=4, seed=5)
    assert scripted.made == [(4, 5), (4, 6)]
    assert set(res["observers"]) == {"5", "9", "10", "16", "20"}
    for st in [*res["observers"].values(), res["mean"], res["all_field"]]:
        assert st["updates_per_frame"] == pytest.approx(21 / 4)
        assert st["share"]["1-2"] == pytest.approx(1 / 3) and st["share"]["3-5"] is None
    assert res["observers"]["9"]["observers"] == 2  # one per game
    assert res["mean"]["observers"] == 10 and res["all_field"]["observers"] == 40  # 5 and 20 per game
    assert res["ball_watch"] == {"sees": 118, "ball": pytest.approx(39 / 59), "ball_velocity": pytest.approx(20 / 59)}
    assert (res["games"], res["cycles"], res["seed"]) == (2, 4, 5)
    assert capsys.readouterr().err == ""  # no progress bar unless asked


def test_simulated_hearing_stats_edges_and_defaults(scripted, capsys, monkeypatch):
    one = simulated_hearing_stats(games=1, cycles=1, observers=(2, 13))
    assert one["mean"]["updates_per_frame"] == 0.0 and one["observers"]["13"]["observers"] == 1
    assert one["ball_watch"] == {"sees": 20, "ball": 1.0, "ball_velocity": 1.0}
    simulated_hearing_stats(progress=True)
    assert scripted.made[1:] == [(3000, 100), (3000, 101)]  # the signature's defaults: 2 games, seeds 100, 101
    err = capsys.readouterr().err
    assert "simulated games" in err and re.search(r"game/s|s/game", err)
    monkeypatch.setattr(ScriptedMatch, "MODES", ("before_kick_off",) * 4)  # no play_on: no ball watch
    assert simulated_hearing_stats(games=1, cycles=4)["ball_watch"] is None


def test_a_cut_short_or_foreign_belief_file_is_one_clear_error(tmp_path):
    whole = gzip.compress(b"frame,cycle,stopped,obs_side,obs_unum,kind,target_side,target_unum,pos_count\n"
                          + b"".join(b"%d,%d,0,l,9,t,l,2,0\n" % (f, f) for f in range(3000)))
    cut = tmp_path / "belief_l_9.csv.gz"
    cut.write_bytes(whole[: len(whole) // 2])
    with pytest.raises(ValueError, match=r"belief_l_9.csv.gz: unreadable belief file"):
        belief_pos_counts(cut)
    cut.write_bytes(b"not gzip at all")
    with pytest.raises(ValueError, match="unreadable belief file"):
        belief_pos_counts(cut)
    with pytest.raises(FileNotFoundError):
        belief_pos_counts(tmp_path / "belief_l_5.csv.gz")
