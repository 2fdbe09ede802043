"""ss2d rcg stats: the STATS.md statistics of game logs through the CLI (plumbing; the values: test_game_stats)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ss2d_env.cli import main
from ss2d_env.io.rcg import read_rcg
from ss2d_env.realgames.game_stats import game_statistics

SLICE = Path(__file__).parent / "data" / "game1_first200.rcg.gz"


def test_stats_json_equals_the_library_per_side(capsys):
    assert main(["rcg", "stats", str(SLICE), "--side", "l", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert list(out) == ["game1_first200.rcg.gz l"]
    lib = game_statistics(read_rcg(SLICE)[1], side="l")
    assert out["game1_first200.rcg.gz l"] == pytest.approx(lib, nan_ok=True)


def test_stats_table_names_a_game_folder_by_its_name(tmp_path, capsys):
    raw = tmp_path / "gameX" / "raw"
    raw.mkdir(parents=True)
    (raw / "game.rcg.gz").write_bytes(SLICE.read_bytes())
    assert main(["rcg", "stats", str(raw / "game.rcg.gz"), str(SLICE)]) == 0
    text = capsys.readouterr().out
    assert text.splitlines()[0] == "| statistic | gameX | game1_first200.rcg.gz |"
    assert "| disp_p50 |" in text and "| spread_x |" in text


def test_stats_of_a_missing_or_broken_log_is_one_line(tmp_path, capsys):
    assert main(["rcg", "stats", str(tmp_path / "nope.rcg")]) == 2
    bad = tmp_path / "bad.rcg"
    bad.write_text("not a log\n")
    assert main(["rcg", "stats", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(line.startswith("ss2d: error:") for line in err)
