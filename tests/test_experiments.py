"""Subprocess smoke run of every experiment script on a tiny budget."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent
SCRIPTS = sorted(p for p in (ROOT / "experiments").glob("*.py") if not p.name.startswith("_"))
TINY = {"cyrus_benchmark.py": ["--games", "3", "--test-games", "1", "--cycles", "150", "--epochs", "1"],
        "train_view_ppo.py": ["--total-timesteps", "256", "--n-envs", "2", "--episode-cycles", "100",
                              "--n-steps", "64", "--eval-freq", "128", "--no-progress"],
        "train_view_dqn.py": ["--total-timesteps", "300", "--episode-cycles", "100", "--learning-starts", "100",
                              "--eval-freq", "200", "--eval-episodes", "1", "--no-progress"],
        "view_report.py": ["--runs", "", "--baselines", "wide,helios", "--episodes", "1", "--cycles", "50"],
        "train_view_team.py": ["--total-timesteps", "1408", "--episode-cycles", "64", "--n-steps", "64", "--belief",
                               "--eval-freq", "704", "--no-progress"]}
OUTPUTS = {"cyrus_benchmark.py": ["*/held_out/summary.json", "*/unseen_style/heatmap_all.png"],
           "train_view_ppo.py": ["*/final_model.zip", "*/best_model.zip", "*/best_model.normalize.json",
                                 "*/logs/progress.csv"],
           "train_view_dqn.py": ["*/final_model.zip", "*/best_model.zip", "*/best_model.normalize.json"],
           "view_report.py": ["report.json", "report.md", "policies.png"],
           "train_view_team.py": ["*/final_model.zip", "*/best_model.zip", "*/final_model.normalize.json"]}


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_experiment_runs(script, tmp_path):
    assert script.name in TINY, f"give {script.name} a tiny configuration in TINY"
    res = subprocess.run([sys.executable, str(script), "--out", str(tmp_path), *TINY[script.name]],
                         capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert res.returncode == 0, res.stderr[-2000:]
    for pattern in OUTPUTS[script.name]:
        assert list(tmp_path.glob(pattern)), pattern


def test_there_are_experiments():
    assert SCRIPTS
