"""Bad inputs of the real-game and benchmark commands, same-path refusals, strict JSON, and the
benchmark engine's known answers (worked out by hand, not by the code under test)."""

from __future__ import annotations

import copy
import dataclasses
import gzip
import json
import math
import shutil

import numpy as np
import pytest

from estimators.base import WorldEstimate
from ss2d_env.core.params import ServerParams
from ss2d_env.core.referee import PLAY_MODES
from ss2d_env.io.episodes import Episode, write_episode
from ss2d_env.realgames.check_sensor import check_sensor
from ss2d_env.realgames.compare_beliefs import compare_beliefs
from ss2d_env.realgames.game_dir import load_belief_csv, load_see_csv, observer_files
from ss2d_env.realgames.sensor_fidelity import predict_file, read_records, score_records
from ss2d_env.study.accuracy import DIST_BUCKETS, POS_BUCKETS, bucket_table, format_summary, run_benchmark
from ss2d_env.study.evaluate import ErrorRows, position_errors

from .conftest import DATA

# ---------------------------------------------------------------- estimators for the tests


class CycleEstimator:
    """Believes every object is at (cycle, 5): its error on a target at (x, 5) is |x - cycle|."""

    def reset(self, *, params=None, seed=None):
        self.t = 0

    def update(self, obs):
        self.t = obs.cycle

    def predict(self):
        pos = np.column_stack([np.full(23, float(self.t)), np.full(23, 5.0)])
        return WorldEstimate(pos, np.zeros((23, 2)), np.zeros(23))


class NaNEstimator(CycleEstimator):
    """Knows nothing, ever: NaN everywhere (scored as a centre-spot guess)."""

    def predict(self):
        return WorldEstimate(np.full((23, 2), np.nan), np.full((23, 2), np.nan), np.full(23, np.inf))


class InfEstimator(CycleEstimator):
    """A broken estimator: infinite positions (infinite errors)."""

    def predict(self):
        return WorldEstimate(np.full((23, 2), np.inf), np.zeros((23, 2)), np.zeros(23))


CYCLE = f"{__name__}:CycleEstimator"
NAN = f"{__name__}:NaNEstimator"
INF = f"{__name__}:InfEstimator"


def _strict(text: str):
    def no_constant(name):
        raise AssertionError(f"non-strict JSON constant {name}")

    return json.loads(text, parse_constant=no_constant)


def _gz(path, text: str):
    with gzip.open(path, "wt", encoding="utf-8") as fh:
        fh.write(text)
    return path


def _listing(folder):
    return sorted((p.relative_to(folder).as_posix(), p.stat().st_size, p.stat().st_mtime_ns)
                  for p in folder.rglob("*"))


# ---------------------------------------------------------------- see / belief CSVs

SEE_HEADER = ("frame,cycle,stopped,obs_side,obs_unum,obj,team,target_side,target_unum,goalie,dist,dir,dist_chg,"
              "dir_chg,body_dir,head_dir,point_dir,flags,sb_view_quality,sb_view_width,sb_head_angle,sb_speed,"
              "sb_speed_dir")
SEE_ROWS = ["-1,0,-1,l,9,ball,,,0,0,44.7,54,,,,,,,high,normal,0,0,0",
            "3,4,-1,l,9,player,HELIOS_L,l,2,0,20.1,-3,0.5,1.2,10,20,,,high,normal,0,0,0",
            "3,4,-1,l,9,ball,,,0,0,7.4,12,,,,,,,high,normal,0,0,0"]
BELIEF_HEADER = ("frame,cycle,stopped,obs_side,obs_unum,kind,target_side,target_unum,goalie,x,y,vx,vy,body,neck,"
                 "pos_count,rpos_count,vel_count,face_count,unum_count,player_type,pointto,tackle_or_kick,"
                 "ball_reach_step,wm_stopped")
BELIEF_ROWS = ["2,3,-1,l,9,self,l,9,0,-14.990,-9.980,0.000,-0.000,-107.000,0.000,3,-1,3,3,0,1,,,-1,0",
               "2,3,-1,l,9,ball,,0,0,1.500,-2.250,0.000,0.000,,,0,3,0,-1,-1,-1,,,-1,0",
               "2,3,-1,l,9,o,r,7,0,10.000,5.000,nan,nan,,,4,-1,3,3,0,1,,,-1,0",
               "2,3,-1,l,9,uo,,0,0,11.000,6.000,nan,nan,,,4,-1,3,3,0,1,,,-1,0"]


def test_see_csv_good_rows_are_typed(tmp_path):
    path = _gz(tmp_path / "see_l_9.csv.gz", "\n".join([SEE_HEADER, *SEE_ROWS]) + "\n")
    rows = load_see_csv(path)
    assert list(rows) == [3]  # frame -1 (no truth show) dropped
    player, ball = rows[3]
    assert player == {"obj": "player", "team": "HELIOS_L", "target_side": "l", "target_unum": 2, "dist": 20.1,
                      "dir": -3.0, "dist_chg": 0.5, "dir_chg": 1.2, "body_dir": 10.0, "head_dir": 20.0}
    assert ball["obj"] == "ball" and ball["target_unum"] == 0 and ball["dist_chg"] is None and ball["dist"] == 7.4


def test_belief_csv_good_rows(tmp_path):
    path = _gz(tmp_path / "belief_l_9.csv.gz", "\n".join([BELIEF_HEADER, *BELIEF_ROWS]) + "\n")
    # self and the numberless opponent are dropped; opponent r_7 is object 11 + 7 = 18
    assert load_belief_csv(path) == {2: [(0, 1.5, -2.25, 0), (18, 10.0, 5.0, 4)]}


def _replace_field(row: str, index: int, value: str) -> str:
    cells = row.split(",")
    cells[index] = value
    return ",".join(cells)


# (row to replace at data line 2 = file line 3, expected message fragment)
SEE_BAD = {
    "non-numeric dist": (_replace_field(SEE_ROWS[1], 10, "far"), "column 'dist' must be a finite number"),
    "nan dir": (_replace_field(SEE_ROWS[1], 11, "nan"), "column 'dir' must be a finite number"),
    "missing dist": (_replace_field(SEE_ROWS[1], 10, ""), "column 'dist' must be a finite number"),
    "bad frame": (_replace_field(SEE_ROWS[1], 0, "3.5"), "column 'frame' must be an integer"),
    "unknown obj": (_replace_field(SEE_ROWS[1], 5, "flag"), "column 'obj' must be one of"),
    "bad side": (_replace_field(SEE_ROWS[1], 7, "x"), "column 'target_side'"),
    "unum 12": (_replace_field(SEE_ROWS[1], 8, "12"), "column 'target_unum'"),
    "dist_chg without dir_chg": (_replace_field(SEE_ROWS[1], 13, ""), "must both be given or both be empty"),
    "short row": ("3,4,-1,l,9,ball", "fields expected"),
}


@pytest.mark.parametrize("case", list(SEE_BAD))
def test_see_csv_bad_values_name_file_and_line(tmp_path, case):
    row, msg = SEE_BAD[case]
    path = _gz(tmp_path / "see_l_9.csv.gz", "\n".join([SEE_HEADER, SEE_ROWS[0], row, SEE_ROWS[2]]) + "\n")
    with pytest.raises(ValueError, match=rf"see_l_9\.csv\.gz:3: .*{msg}"):
        load_see_csv(path)


BELIEF_BAD = {
    "non-numeric x": (_replace_field(BELIEF_ROWS[2], 9, "abc"), "column 'x' must be a finite number"),
    "nan y": (_replace_field(BELIEF_ROWS[2], 10, "nan"), "column 'y' must be a finite number"),
    "inf x": (_replace_field(BELIEF_ROWS[1], 9, "inf"), "column 'x' must be a finite number"),
    "fractional pos_count": (_replace_field(BELIEF_ROWS[2], 15, "1.5"), "column 'pos_count' must be an integer"),
    "negative pos_count": (_replace_field(BELIEF_ROWS[2], 15, "-2"), "column 'pos_count' must be >= 0"),
    "opponent without side": (_replace_field(BELIEF_ROWS[2], 6, ""), "column 'target_side' must be l or r"),
    "opponent unum 0": (_replace_field(BELIEF_ROWS[2], 7, "0"), "column 'target_unum' must be 1..11"),
    "unknown kind": (_replace_field(BELIEF_ROWS[2], 5, "enemy"), "column 'kind' must be one of"),
}


@pytest.mark.parametrize("case", list(BELIEF_BAD))
def test_belief_csv_bad_values_name_file_and_line(tmp_path, case):
    row, msg = BELIEF_BAD[case]
    lines = [BELIEF_HEADER, *BELIEF_ROWS]
    k = 2 if case == "inf x" else 3  # the ball row (file line 3) or the opponent row (file line 4)
    lines[k] = row
    path = _gz(tmp_path / "belief_l_9.csv.gz", "\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=rf"belief_l_9\.csv\.gz:{k + 1}: .*{msg}"):
        load_belief_csv(path)


@pytest.mark.parametrize("reader, header, rows, column", [
    (load_see_csv, SEE_HEADER, SEE_ROWS, "dist"), (load_belief_csv, BELIEF_HEADER, BELIEF_ROWS, "pos_count")])
def test_csv_missing_column_bad_gzip_truncated_missing_file(tmp_path, reader, header, rows, column):
    cut = header.replace(f",{column},", ",")
    path = _gz(tmp_path / "a.csv.gz", "\n".join([cut, *[",".join(r.split(",")[:-1]) for r in rows]]) + "\n")
    with pytest.raises(ValueError, match=rf"a\.csv\.gz:1: .*lacks the column\(s\) {column}"):
        reader(path)
    plain = tmp_path / "plain.csv.gz"
    plain.write_text("\n".join([header, *rows]))
    with pytest.raises(ValueError, match=r"plain\.csv\.gz: corrupt"):
        reader(plain)
    big = "\n".join([header, *(rows[1:] * 4000)]) + "\n"
    whole = gzip.compress(big.encode())
    trunc = tmp_path / "trunc.csv.gz"
    trunc.write_bytes(whole[:len(whole) // 2])
    with pytest.raises(ValueError, match=r"trunc\.csv\.gz: corrupt .* after line \d+"):
        reader(trunc)
    empty = _gz(tmp_path / "empty.csv.gz", "")
    with pytest.raises(ValueError, match=r"empty\.csv\.gz: empty"):
        reader(empty)
    with pytest.raises(FileNotFoundError, match="nope.csv.gz"):
        reader(tmp_path / "nope.csv.gz")


# ---------------------------------------------------------------- game folders and observers


@pytest.fixture
def game(tmp_path):
    g = tmp_path / "game"
    (g / "raw").mkdir(parents=True)
    shutil.copy(DATA / "game1_first200.rcg.gz", g / "raw" / "game.rcg.gz")
    shutil.copy(DATA / "game1_see_l_9_first200.csv.gz", g / "see_l_9.csv.gz")
    shutil.copy(DATA / "game1_belief_l_9_first200.csv.gz", g / "belief_l_9.csv.gz")
    return g


def test_observer_files_errors(game, tmp_path):
    assert observer_files(game, ["l_9"], ("see", "belief")) == {
        "l_9": {"see": game / "see_l_9.csv.gz", "belief": game / "belief_l_9.csv.gz"}}
    with pytest.raises(FileNotFoundError, match=r"observer\(s\) r_5; available: l_9"):
        observer_files(game, ["l_9", "r_5"], ("see", "belief"))
    with pytest.raises(ValueError, match="observer must look like l_9"):
        observer_files(game, ["left9"])
    with pytest.raises(ValueError, match="observer must look like l_9"):
        observer_files(game, ["l_12"])
    with pytest.raises(FileNotFoundError, match="not a game folder"):
        observer_files(tmp_path / "missing")
    (game / "belief_l_9.csv.gz").unlink()
    with pytest.raises(FileNotFoundError, match=r"belief_<side>_<unum>.csv.gz for observer\(s\) l_9; available: none"):
        observer_files(game, ["l_9"], ("see", "belief"))
    with pytest.raises(FileNotFoundError, match=r"no see_<side>_<unum>.csv.gz and belief_<side>_<unum>.csv.gz files"):
        observer_files(game, None, ("see", "belief"))


def test_check_sensor_missing_observer_and_files(game, tmp_path):
    with pytest.raises(FileNotFoundError, match=r"r_9; available: l_9"):
        check_sensor(game, ["r_9"])
    with pytest.raises(FileNotFoundError, match="not a game folder"):
        check_sensor(tmp_path / "nowhere")
    (game / "raw" / "game.rcg.gz").unlink()
    with pytest.raises(FileNotFoundError, match=r"no game log \(raw/game.rcg\[.gz\]\)"):
        check_sensor(game)


def test_compare_beliefs_missing_and_corrupt_inputs(game, tmp_path):
    out = tmp_path / "out"
    with pytest.raises(FileNotFoundError, match=r"r_1; available: l_9"):
        compare_beliefs(game, ["r_1"], [], out, progress=False)
    lines = gzip.open(game / "belief_l_9.csv.gz", "rt").read().splitlines()
    lines[5] = _replace_field(lines[5], 9, "x?")
    _gz(game / "belief_l_9.csv.gz", "\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=r"belief_l_9\.csv\.gz:6: column 'x'"):
        compare_beliefs(game, ["l_9"], [], out, progress=False)
    assert not out.exists()


def test_compare_beliefs_refuses_the_game_folder_as_output(game):
    before = _listing(game)
    with pytest.raises(ValueError, match="is the input"):
        compare_beliefs(game, ["l_9"], ["last_seen"], game, progress=False)
    with pytest.raises(ValueError, match="is an existing file"):
        compare_beliefs(game, ["l_9"], ["last_seen"], game / "see_l_9.csv.gz", progress=False)
    assert _listing(game) == before


def test_compare_beliefs_strict_json_with_infinite_estimates(game, tmp_path):
    out = tmp_path / "out"
    s = compare_beliefs(game, ["l_9"], [INF, NAN], out, progress=False)
    disk = _strict((out / "summary.json").read_text())
    rows = disk["config"]["rows"]
    assert rows > 100 and disk["nonfinite_errors"] == {"real_belief": 0, INF: rows, NAN: 0}
    assert disk["missing_estimates"] == {INF: 0, NAN: rows}
    cell = disk["players"]["pos_count"]["0"]
    assert cell[INF]["mean"] is None and cell[INF]["nonfinite"] == cell[INF]["n"] > 0
    assert cell[NAN]["mean"] > 0 and cell["real_belief"]["mean"] > 0 and cell[NAN]["nonfinite"] == 0
    md = (out / "summary.md").read_text()
    assert f"nan({cell[INF]['n']})" in md and "non-finite errors" in md and "centre-spot" in md
    assert s["nonfinite_errors"] == disk["nonfinite_errors"]


# ---------------------------------------------------------------- JSONL recordings


def _record() -> dict:
    with gzip.open(DATA / "see_main_slice.jsonl.gz", "rt") as fh:
        return json.loads(fh.readline())


def _set(path: tuple, value):
    def f(rec):
        d = rec
        for k in path[:-1]:
            d = d[k]
        d[path[-1]] = value
        return rec
    return f


def _delete(path: tuple):
    def f(rec):
        d = rec
        for k in path[:-1]:
            d = d[k]
        del d[path[-1]]
        return rec
    return f


RECORD_BAD = {
    "null": (lambda r: None, "a record must be a JSON object, got NoneType"),
    "a list": (lambda r: [1, 2], "a record must be a JSON object, got list"),
    "no truth": (_delete(("truth",)), "record lacks the field 'truth'"),
    "string x": (_set(("observer_state", "x"), "1.0"), r"observer_state\.x must be a finite number"),
    "bool vx": (_set(("truth", "ball", "vx"), True), r"truth\.ball\.vx must be a finite number"),
    "NaN": (_set(("truth", "ball", "x"), float("nan")), "non-finite number NaN"),
    "Infinity": (_set(("observer_state", "vy"), float("inf")), "non-finite number Infinity"),
    "no body_deg": (_delete(("truth", "players", 3, "body_deg")), r"truth\.players\[3\] lacks the field 'body_deg'"),
    "21 players": (lambda r: (r["truth"]["players"].pop(), r)[1], "truth must hold the ball and 22 players"),
    "duplicate player": (lambda r: (r["truth"]["players"].__setitem__(1, copy.deepcopy(r["truth"]["players"][0])),
                                    r)[1], "truth.players must hold each side.s players 1..11 once"),
    "unum 12": (_set(("observer", "unum"), 12), "observer needs side 'l'/'r' and unum 1..11"),
    "view a string": (_set(("view",), "wide"), "view must be a JSON object, got str"),
    "bad width": (_set(("view", "width"), "huge"), "view.width must be one of"),
    "bad run": (_set(("run",), "quick"), "run must be one of"),
    "objects a dict": (_set(("objects",), {}), "objects must be a list, got dict"),
    "object dist null": (_set(("objects", 0, "dist"), None), r"objects\[0\]\.dist must be a finite number"),
    "object kind": (_set(("objects", 1, "kind"), "planet"), r"objects\[1\] needs a name and a kind"),
    "raw a number": (_set(("raw",), 5), "raw must be a string"),
    "id a list": (_set(("id",), [1]), "id must be an integer or a string"),
}


@pytest.mark.parametrize("case", list(RECORD_BAD))
def test_read_records_bad_record_names_file_and_line(tmp_path, case):
    mutate, msg = RECORD_BAD[case]
    good = json.dumps(_record())
    path = tmp_path / "rec.jsonl"
    path.write_text(good + "\n\n" + json.dumps(mutate(_record())) + "\n" + good + "\n")
    with pytest.raises(ValueError, match=rf"rec\.jsonl:3: {msg}"):
        list(read_records(path))


def test_read_records_bad_text(tmp_path):
    good = json.dumps(_record())
    cases = {"{": "not valid JSON", good.replace('"x": ', '"x": 1.0 + ', 1): "not valid JSON",
             good.replace('"vx": 0.0', '"vx": 1e999', 1): "number 1e999 is out of range",
             good.replace('"x": ', '"x": ' + "9" * 400 + ", \"z\": ", 1): "must be a finite number"}
    for text, msg in cases.items():
        path = tmp_path / "bad.jsonl"
        path.write_text(good + "\n" + text + "\n")
        with pytest.raises(ValueError, match=rf"bad\.jsonl:2: .*{msg}"):
            list(read_records(path))


def test_read_records_blank_lines_counted_and_files(tmp_path):
    good = json.dumps(_record())
    path = tmp_path / "ok.jsonl"
    path.write_text("\n" + good + "\n   \n" + good + "\n\n")
    stats = {}
    recs = list(read_records(path, stats=stats))
    assert len(recs) == 2 and stats == {"blank_lines": 3, "records": 2}
    assert recs[0].where == f"{path}:2" and recs[1].where == f"{path}:4" and recs[0] == _record()
    gz = tmp_path / "bad.jsonl.gz"
    gz.write_bytes(b"not gzip at all\n")
    with pytest.raises(ValueError, match=r"bad\.jsonl\.gz: corrupt or truncated"):
        list(read_records(gz))
    whole = (DATA / "see_main_slice.jsonl.gz").read_bytes()
    trunc = tmp_path / "trunc.jsonl.gz"
    trunc.write_bytes(whole[:len(whole) // 2])
    with pytest.raises(ValueError, match=r"trunc\.jsonl\.gz: corrupt or truncated file after line \d+"):
        list(read_records(trunc))
    with pytest.raises(FileNotFoundError):
        list(read_records(tmp_path / "none.jsonl"))


def test_score_without_objects_names_file_and_line(tmp_path):
    rec = _record()
    del rec["objects"]
    path = tmp_path / "no_objects.jsonl"
    path.write_text(json.dumps(_record()) + "\n" + json.dumps(rec) + "\n")
    with pytest.raises(ValueError, match=r"no_objects\.jsonl:2: no 'objects' to score against"):
        score_records(read_records(path))


def test_predict_file_refuses_its_input_and_folders(tmp_path):
    src = tmp_path / "three.jsonl"
    lines = gzip.open(DATA / "see_main_slice.jsonl.gz", "rt").read().splitlines()[:3]
    src.write_text("\n".join(lines) + "\n")
    before = src.read_bytes()
    with pytest.raises(ValueError, match="is the input"):
        predict_file(src, src)
    with pytest.raises(ValueError, match="is the input"):
        predict_file(src, tmp_path / "." / "three.jsonl")
    with pytest.raises(ValueError, match="is a folder"):
        predict_file(src, tmp_path)
    assert src.read_bytes() == before
    out = tmp_path / "pred.jsonl"
    assert predict_file(src, out) == 3
    got = [json.loads(ln) for ln in out.read_text().splitlines()]
    assert [g["id"] for g in got] == [json.loads(ln)["id"] for ln in lines] and all(g["objects"] for g in got)


# ---------------------------------------------------------------- bucket tables by hand


def test_pos_buckets_known_answer():
    # pos_counts 0, 5, 6, 10, 11 with errors 1, 2, 3, 5, 8 [m]
    t = bucket_table(np.array([0, 5, 6, 10, 11]), {"e": np.array([1.0, 2.0, 3.0, 5.0, 8.0])}, POS_BUCKETS)
    assert list(t) == ["0", "1", "2", "3", "4", "5", "6-10", ">10"]
    assert {b: t[b]["e"]["n"] for b in t} == {"0": 1, "1": 0, "2": 0, "3": 0, "4": 0, "5": 1, "6-10": 2, ">10": 1}
    assert t["0"]["e"]["mean"] == 1.0 and t["5"]["e"]["mean"] == 2.0 and t[">10"]["e"]["median"] == 8.0
    assert t["6-10"]["e"]["mean"] == 4.0 and t["6-10"]["e"]["median"] == 4.0  # (3 + 5) / 2
    assert t["1"]["e"] == {"mean": None, "median": None, "p90": None, "n": 0, "nonfinite": 0}


def test_dist_buckets_known_answer():
    # distances 9.9, 10, 20, 40.1 m with errors 1, 2, 4, 6 [m], and a fifth row at 40.1 with error 10
    t = bucket_table(np.array([9.9, 10.0, 20.0, 40.1, 40.1]), {"e": np.array([1.0, 2.0, 4.0, 6.0, 10.0])},
                     DIST_BUCKETS)
    assert list(t) == ["0-10", "10-20", "20-40", ">40"]
    assert {b: t[b]["e"]["n"] for b in t} == {"0-10": 1, "10-20": 1, "20-40": 1, ">40": 2}
    assert [t[b]["e"]["mean"] for b in t] == [1.0, 2.0, 4.0, 8.0]
    assert t[">40"]["e"]["median"] == 8.0


def test_bucket_edges_at_boundaries():
    pos = {0: "0", 1: "1", 2: "2", 3: "3", 4: "4", 5: "5", 6: "6-10", 7: "6-10", 10: "6-10", 11: ">10",
           999: ">10"}
    for c, want in pos.items():
        t = bucket_table(np.array([c]), {"e": np.array([1.0])}, POS_BUCKETS)
        assert [b for b in t if t[b]["e"]["n"]] == [want], c
    dist = {0.0: "0-10", 9.999: "0-10", 10.0: "10-20", 19.999: "10-20", 20.0: "20-40", 39.999: "20-40",
            40.0: ">40", 40.001: ">40", 120.0: ">40"}
    for d, want in dist.items():
        t = bucket_table(np.array([d]), {"e": np.array([1.0])}, DIST_BUCKETS)
        assert [b for b in t if t[b]["e"]["n"]] == [want], d


def test_stats_p90_and_nonfinite_rule():
    t = bucket_table(np.zeros(10, int), {"e": np.arange(1.0, 11.0)}, POS_BUCKETS)["0"]["e"]
    assert t["mean"] == 5.5 and t["median"] == 5.5 and t["p90"] == pytest.approx(9.1)  # 9 + 0.1 * (10 - 9)
    t = bucket_table(np.zeros(3, int), {"e": np.array([1.0, np.inf, 2.0])}, POS_BUCKETS)["0"]["e"]
    assert t == {"mean": None, "median": None, "p90": None, "n": 3, "nonfinite": 1}


def test_error_rows_by_hand():
    rows = ErrorRows()
    rows.target.append(np.array([5, 0, 5, 5]))
    rows.observer.append(np.array([9, 9, 9, 9]))
    rows.pos_count.append(np.array([0, 5, 6, 11]))
    rows.distance.append(np.array([9.9, 10.0, 20.0, 40.1]))
    rows.game.append(np.zeros(4, int))
    rows.errors["e"] = [np.array([1.0, 2.0, 3.0, 4.0])]
    a = rows.arrays()
    players = a["target"] > 0
    by_pc = bucket_table(a["pos_count"][players], {"e": a["errors"]["e"][players]}, POS_BUCKETS)
    assert by_pc["0"]["e"]["n"] == 1 and by_pc["5"]["e"]["n"] == 0 and by_pc["6-10"]["e"]["mean"] == 3.0
    by_d = bucket_table(a["distance"][players], {"e": a["errors"]["e"][players]}, DIST_BUCKETS)
    assert [by_d[b]["e"]["n"] for b in by_d] == [1, 0, 1, 1]


def test_position_errors_centre_spot_and_infinite():
    pred = np.array([[np.nan, np.nan], [3.0, 4.0], [np.inf, 0.0]])
    truth = np.array([[3.0, 4.0], [0.0, 0.0], [1.0, 1.0]])
    e = position_errors(pred, truth)
    assert e[0] == 5.0 and e[1] == 5.0 and np.isposinf(e[2])


# ---------------------------------------------------------------- the benchmark on a hand-made episode

T = 12  # cycles 0..12; the observer sees only at cycle 0, so pos_count = t


def _episode() -> Episode:
    """Observer left_9 at (10, 5) facing +x with a 180 deg view; left_5 at (19.9, 5) is 9.9 m from it
    (but 20.1 m from the ball at (40, 5), 30 m from the observer); everyone else far behind, unseen."""
    n = T + 1
    pos = np.zeros((n, 23, 2))
    pos[:, 9] = (10.0, 5.0)
    pos[:, 5] = (19.9, 5.0)
    pos[:, 0] = (40.0, 5.0)
    for k, j in enumerate(j for j in range(1, 23) if j not in (5, 9)):
        pos[:, j] = (-30.0, -30.0 + 3.0 * k)
    arrays = {"pos": pos, "vel": np.zeros((n, 23, 2)), "body": np.zeros((n, 23)), "neck": np.zeros((n, 23)),
              "view_width": np.full((n, 23), 2, np.int8), "focus": np.zeros((n, 23, 2)),
              "saw": np.zeros((n, 23), bool), "play_mode": np.full(n, PLAY_MODES.index("play_on"), np.int8),
              "score": np.zeros((n, 2), np.int16)}
    arrays["saw"][0, 1:] = True
    meta = {"format": "ss2d-vision episode", "version": 1, "cycles": T, "sensor_seed": 0,
            "params": dataclasses.asdict(ServerParams()), "sensor_mode": "default", "landmarks": False,
            "self_localization": False}
    return Episode(arrays, meta)


@pytest.fixture
def data(tmp_path):
    d = tmp_path / "data"
    d.mkdir()
    write_episode(d / "game_00000.npz", _episode())
    return d


def test_benchmark_known_answers(data, tmp_path):
    out = tmp_path / "bench"
    s = run_benchmark(data, [CYCLE], out, observers=[9], min_n=1, progress=False)
    disk = _strict((out / "summary.json").read_text())
    assert disk["players"] == s["players"] and disk["config"]["rows"] == 2 * (T + 1)
    pc = {b: v[CYCLE] for b, v in disk["players"]["pos_count"].items()}
    # left_5 at x = 19.9, estimate x = t: error 19.9 - t at pos_count t
    for c in range(6):
        assert pc[str(c)]["n"] == 1 and pc[str(c)]["mean"] == pytest.approx(19.9 - c)
    assert pc["6-10"]["n"] == 5 and pc["6-10"]["mean"] == pytest.approx(11.9)  # 13.9 .. 9.9
    assert pc["6-10"]["median"] == pytest.approx(11.9)
    assert pc[">10"]["n"] == 2 and pc[">10"]["mean"] == pytest.approx(8.4)  # (8.9 + 7.9) / 2
    ball = {b: v[CYCLE] for b, v in disk["ball"]["pos_count"].items()}
    assert ball["6-10"]["mean"] == pytest.approx(32.0) and ball[">10"]["mean"] == pytest.approx(28.5)
    # distance from the observer (9.9 m -> 0-10), not from the ball (20.1 m -> 20-40)
    dist = {b: v[CYCLE] for b, v in disk["players"]["distance"].items()}
    assert [dist[b]["n"] for b in ("0-10", "10-20", "20-40", ">40")] == [13, 0, 0, 0]
    assert dist["0-10"]["mean"] == pytest.approx((13 * 19.9 - 78) / 13)  # sum over t = 0..12 of 19.9 - t
    assert dist["10-20"]["mean"] is None
    bdist = {b: v[CYCLE] for b, v in disk["ball"]["distance"].items()}
    assert [bdist[b]["n"] for b in ("0-10", "10-20", "20-40", ">40")] == [0, 0, 13, 0]
    assert bdist["20-40"]["mean"] == pytest.approx(34.0)  # (13 * 40 - 78) / 13
    grid = disk["heatmaps"]["pair"][CYCLE]  # rows: pos buckets, columns: distance buckets
    assert grid[0][0] == pytest.approx(19.9) and grid[7][0] == pytest.approx(8.4) and grid[0][1] is None
    md = (out / "summary.md").read_text()
    assert "| 1 | 1 | 18.90 |" in md and "| 10-20 | 0 | - |" in md
    for png in ("heatmap_pair.png", "heatmap_all.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_benchmark_min_n_and_nan_rule(data, tmp_path):
    out = tmp_path / "bench"
    run_benchmark(data, [CYCLE, NAN, INF], out, observers=[9], min_n=2, progress=False)
    disk = _strict((out / "summary.json").read_text())
    grid = disk["heatmaps"]["pair"][CYCLE]
    assert grid[0][0] is None  # pos_count 0: 1 row < min_n: black
    assert grid[7][0] == pytest.approx(8.4)  # pos_count > 10: 2 rows = min_n: shown
    assert grid[6][0] == pytest.approx(11.9)
    assert all(v is None for row in disk["heatmaps"]["pair"][INF] for v in row)
    assert disk["missing_estimates"] == {CYCLE: 0, NAN: 26, INF: 0}
    assert disk["nonfinite_errors"] == {CYCLE: 0, NAN: 0, INF: 26}
    cell = disk["players"]["pos_count"]["6-10"]
    assert cell[NAN]["mean"] == pytest.approx(math.hypot(19.9, 5.0))  # centre-spot guess
    assert cell[INF] == {"mean": None, "median": None, "p90": None, "n": 5, "nonfinite": 5}
    csv_rows = (out / "errors_by_bucket.csv").read_text().splitlines()
    assert csv_rows[0].endswith(",n,nonfinite") and f"players,pos_count,6-10,{INF},,,,5,5" in csv_rows
    md = (out / "summary.md").read_text()
    assert "nan(5)" in md and f"**non-finite errors** (cells marked nan(k), not averaged): {INF} 26 rows" in md
    assert f"{NAN} 26 rows" in md
    assert "nan(5)" in format_summary(disk)


def test_benchmark_refuses_data_folder_as_output(data, tmp_path):
    before = _listing(data)
    with pytest.raises(ValueError, match="is the input"):
        run_benchmark(data, [CYCLE], data, progress=False)
    with pytest.raises(ValueError, match="is an existing file"):
        run_benchmark(data, [CYCLE], data / "game_00000.npz", progress=False)
    assert _listing(data) == before
    with pytest.raises(ValueError, match="min_n must be >= 1"):
        run_benchmark(data, [CYCLE], tmp_path / "o", min_n=0, progress=False)
    assert not (tmp_path / "o").exists()


def test_files_of_another_game_are_refused(game, tmp_path):
    short = gzip.open(DATA / "game1_first200.rcg.gz", "rt").read().splitlines(keepends=True)
    k = [i for i, ln in enumerate(short) if ln.startswith("(show ")][150]  # keep 150 of the 200 frames
    _gz(game / "raw" / "game.rcg.gz", "".join(short[:k]))
    with pytest.raises(ValueError, match=r"see_l_9\.csv\.gz: rows up to frame 199, but the game log .* has 150 frames"):
        check_sensor(game)
    with pytest.raises(ValueError, match=r"see_l_9\.csv\.gz: rows up to frame 199, .* 150 frames"):
        compare_beliefs(game, ["l_9"], [], tmp_path / "out", progress=False)
    assert check_sensor(game, max_frames=100)["messages"] > 0  # a prefix on purpose is fine
