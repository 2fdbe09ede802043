"""End-to-end smoke runs of the ss2d command on tiny inputs (subprocesses)."""

from __future__ import annotations

import gzip
import json
import subprocess
import sys

import pytest

from .conftest import DATA


def ss2d(*args, check=True):
    return subprocess.run([sys.executable, "-m", "ss2d_env.cli", *args], capture_output=True, text=True,
                          check=check, timeout=600)


def test_fidelity_predict_matches_recorded_objects(tmp_path):
    src = tmp_path / "in.jsonl"
    recs = [json.loads(line) for line in gzip.open(DATA / "see_main_slice.jsonl.gz", "rt")][:60]
    exact = [r for r in recs if r["truth_exact"]]
    stripped = [{k: v for k, v in r.items() if k not in ("raw", "objects")} for r in recs]
    src.write_text("\n".join(json.dumps(r) for r in stripped) + "\n")
    out = tmp_path / "out.jsonl"
    ss2d("fidelity", "predict", str(src), str(out))
    pred = {p["id"]: p["objects"] for p in map(json.loads, out.read_text().splitlines())}
    assert set(pred) == {r["id"] for r in recs}
    for r in exact:
        got, want = pred[r["id"]], r["objects"]
        assert [o["kind"] for o in got] == [o["kind"] for o in want]
        for g, w in zip(got, want):
            assert g["dist"] == w["dist"] and g["dir"] == w["dir"]


def test_fidelity_score_json():
    res = ss2d("fidelity", "score", str(DATA / "see_focus_slice.jsonl.gz"), "--json")
    d = json.loads(res.stdout.strip().splitlines()[-1])
    assert d["truth_exact"]["object_lists"] == 1.0 and d["truth_exact"]["dist"] == 1.0


def test_fidelity_bad_files(tmp_path):
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"id": 1}\n')
    res = ss2d("fidelity", "score", str(bad), check=False)
    assert res.returncode == 2 and "lacks the field" in res.stderr
    trunc = tmp_path / "trunc.jsonl.gz"
    trunc.write_bytes((DATA / "see_main_slice.jsonl.gz").read_bytes()[:5000])
    out = tmp_path / "never.jsonl"
    res = ss2d("fidelity", "predict", str(trunc), str(out), check=False)
    assert res.returncode == 2 and "corrupt or truncated" in res.stderr
    assert not out.exists()


def test_bench_env_json():
    res = ss2d("bench", "env", "--cycles", "200", "--repeats", "3", "--json")
    d = json.loads(res.stdout.strip().splitlines()[-1])
    for key in ("full_game_cycles_per_s", "full_game_no_comm_cycles_per_s", "gym_steps_per_s",
                "parallel_steps_per_s", "warmup_s"):
        assert d[key] > 0
    assert len(d["full_game_runs"]) == 3 and d["full_game_cycles_per_s"] == sorted(d["full_game_runs"])[1]
    assert "median of 3" in res.stdout and "communication off" in res.stdout


def test_bench_env_refuses_zero_repeats():
    res = ss2d("bench", "env", "--repeats", "0", check=False)
    assert res.returncode == 2 and "repeats" in res.stderr


def test_demo_writes_outputs(tmp_path):
    ss2d("demo", "--cycles", "120", "--out", str(tmp_path))
    stats = json.loads((tmp_path / "stats.json").read_text())
    assert stats["cycles"] == 120 and (tmp_path / "demo.png").stat().st_size > 1000


@pytest.mark.parametrize("args", [["demo", "--cycles", "0"], ["fidelity", "score", "/nonexistent.jsonl"]])
def test_cli_errors(args):
    res = ss2d(*args, check=False)
    assert res.returncode == 2 and "error" in res.stderr


def test_bench_env_profile_prints_the_profile_first():
    res = ss2d("bench", "env", "--cycles", "50", "--profile")
    out = res.stdout
    assert "tottime" in out and "match.py" in out
    assert out.index("tottime") < out.index("full game, communication on")


def test_rcg_write_of_a_generated_game(tmp_path):
    from ss2d_env.io.rcg import read_rcg
    from ss2d_env.study.generate import generate

    generate(1, tmp_path / "data", cycles=40, workers=1, progress=False)
    episode = next((tmp_path / "data").glob("game_*.npz"))
    res = ss2d("rcg", "write", str(episode), str(tmp_path / "g.rcg"))
    header, frames = read_rcg(tmp_path / "g.rcg")
    n = len(list(frames))
    assert f"wrote {n} shows" in res.stdout and n >= 40
    bad = ss2d("rcg", "write", str(episode), str(episode), check=False)
    assert bad.returncode == 2 and "input" in bad.stderr and episode.stat().st_size > 0


def test_replay_rcg_refuses_before_any_work(tmp_path):
    from ss2d_env.realgames.replay import replay_rcg

    game = tmp_path / "g.rcg.gz"
    game.write_bytes((DATA / "game1_first200.rcg.gz").read_bytes())
    with pytest.raises(ValueError, match="existing file"):
        replay_rcg(game, ["helios"], game)
    assert game.read_bytes() == (DATA / "game1_first200.rcg.gz").read_bytes()
    with pytest.raises(ValueError, match="observer|player"):
        replay_rcg(game, ["helios"], tmp_path / "o", observers=["ball"])
    with pytest.raises(FileNotFoundError, match="none.rcg"):
        replay_rcg(tmp_path / "none.rcg", ["helios"], tmp_path / "o")
    assert not (tmp_path / "o").exists()


def test_format_pipeline_and_check_sensor():
    from ss2d_env.realgames.replay import format_check_sensor
    from ss2d_env.study.pipeline import format_pipeline

    cell = {"a": {"mean": 1.25, "n": 7}}
    summary = {"speed_ms": {"a": 0.5}, **{obj: {"pos_count": {"0": cell}, "distance": {"0-10": cell}}
                                          for obj in ("players", "ball")}}
    text = format_pipeline({"held_out": summary, "timings": {"total_s": 3.0}}, "OUT")
    assert "| 0 | 7 | 1.25 |" in text and "by distance" not in text
    assert "timings: {'total_s': 3.0}" in text and "wrote OUT/pipeline.md" in text
    r = {"messages": 4, "object_lists": 0.5, **{c: 1.0 for c in ("dist", "dir", "chg", "bodyhead")},
         **{c + "_n": 9 for c in ("dist", "dir", "chg", "bodyhead")},
         "first_mismatches": [{"observer": "l_9", "frame": 3, "what": "dist", "recorded": 1, "predicted": 2}] * 12}
    lines = format_check_sensor(r).splitlines()
    assert lines[0] == "4 see messages replayed: object lists 50.0000 %"
    assert lines[1] == "  dist      100.0000 % of 9" and len(lines) == 1 + 4 + 10


def test_train_takes_player_names_and_writes_the_checkpoint(tmp_path):
    from ss2d_env.study.generate import generate

    generate(2, tmp_path / "data", cycles=60, workers=1, progress=False)
    out = tmp_path / "ck" / "dnn"
    res = ss2d("train", "--estimator", "dnn", "--data", str(tmp_path / "data"), "--out", str(out), "--epochs", "1",
               "--observers", "l_9,right_9", "--model-config", '{"hidden": [8]}')
    assert res.stdout.splitlines()[-1].startswith(f"saved {out}.safetensors")
    assert (tmp_path / "ck" / "dnn.log.csv").exists()
    info = json.loads((tmp_path / "ck" / "dnn.json").read_text())
    assert info["info"]["train_config"]["observers"] == [9, 20]
    assert info["info"]["train_config"]["model"] == {"hidden": [8]}
