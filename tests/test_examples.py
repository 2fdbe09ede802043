"""Subprocess smoke runs of docs/examples/*.py on a tiny budget, and the SuperSuit seeding they rely on."""

from __future__ import annotations

import importlib.util
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).parent.parent
EXAMPLES = sorted((ROOT / "docs" / "examples").glob("*.py"))
TINY = {"sb3_ppo.py": ["--timesteps", "128", "--cycles", "64"],
        "supersuit_ppo.py": ["--timesteps", "64", "--cycles", "32", "--copies", "2"],
        "rllib_ppo.py": ["--iterations", "1", "--cycles", "32", "--batch", "64"]}
NEEDS = {"supersuit_ppo.py": "supersuit", "rllib_ppo.py": "ray"}  # optional packages beyond the rl extra
RESULT = re.compile(r"(?:mean_return|episode_return_mean)=(\S+)")


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(script):
    assert script.name in TINY, f"give {script.name} a tiny configuration in TINY"
    need = NEEDS.get(script.name)
    if need and importlib.util.find_spec(need) is None:
        how = "make example-rllib (ray pins gymnasium 1.2.2: own venv)" if need == "ray" else f"pip install {need}"
        pytest.skip(f"{script.name} needs {need!r}, not installed here: {how}")
    res = subprocess.run([sys.executable, str(script), *TINY[script.name]], capture_output=True, text=True,
                         timeout=600, cwd=ROOT)
    assert res.returncode == 0, res.stderr[-3000:]
    found = RESULT.findall(res.stdout)
    assert found, res.stdout[-2000:]
    ret = float(found[-1])
    assert math.isfinite(ret) and ret < 0  # returns are minus belief errors [m]


def test_every_example_is_documented():
    doc = (ROOT / "docs" / "envs.md").read_text()
    assert EXAMPLES
    for script in EXAMPLES:
        assert f"docs/examples/{script.name}" in doc, script.name


def _concat_obs(seed, steps=12):
    ss = pytest.importorskip("supersuit", reason="supersuit not installed (pip install supersuit)")
    import ss2d_env

    env = ss2d_env.parallel_env(match={"max_cycles": 40}, parallel_agents="left",
                                parallel_action="multidiscrete", neck_bins=3)
    venv = ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(env), 2, num_cpus=0, base_class="gymnasium")
    obs, _ = venv.reset(seed=seed)
    act = np.tile([2, 1], (venv.num_envs, 1))
    for _ in range(steps):
        obs, *_ = venv.step(act)
    return obs.reshape(2, 11, -1)  # copy, player, features


def test_supersuit_copies_are_seeded_apart():
    a, b = _concat_obs(3), _concat_obs(3)
    assert np.array_equal(a, b)  # reproducible
    assert not np.array_equal(a[0], a[1])  # copy 0 plays seed 3, copy 1 seed 4


def test_unseeded_copies_are_exact_copies():
    """What the supersuit example warns about: a pickle of the env is the same env."""
    ss = pytest.importorskip("supersuit", reason="supersuit not installed (pip install supersuit)")
    import ss2d_env

    env = ss2d_env.parallel_env(match={"max_cycles": 40}, parallel_agents="left",
                                parallel_action="multidiscrete", neck_bins=3)
    venv = ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(env), 2, num_cpus=0, base_class="gymnasium")
    venv.reset()
    for _ in range(12):
        obs, *_ = venv.step(np.tile([2, 1], (venv.num_envs, 1)))
    obs = obs.reshape(2, 11, -1)
    assert np.array_equal(obs[0], obs[1])
