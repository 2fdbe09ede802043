"""View policies: interface, HELIOS heuristic, ss2d view evaluate."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from ss2d_env.core.match import Match, MatchConfig
from ss2d_env.view.policies import POLICIES, make_policy


@pytest.mark.parametrize("name", sorted(POLICIES))
def test_policy_interface(name):
    m = Match(MatchConfig(max_cycles=60), seed=0)
    pol = make_policy(name)
    pol.reset(0)
    widths = []
    while not m.done:
        w, neck = pol.act(m, 9)
        assert w in (0, 1, 2) and (np.isnan(neck) or -90 <= neck <= 90)
        view = np.full(23, -1)
        view[9] = w
        m.step(view=view)
        widths.append(int(m.view_width[9]))
    if name in ("narrow", "normal", "wide"):
        assert set(widths) == {("narrow", "normal", "wide").index(name)}


def test_unknown_policy():
    with pytest.raises(ValueError, match="known"):
        make_policy("learned_by_magic")


def test_view_evaluate_cli(tmp_path):
    out = tmp_path / "ve"
    subprocess.run([sys.executable, "-m", "ss2d_env.cli", "view", "evaluate", "--policy", "narrow,wide,helios",
                    "--episodes", "1", "--cycles", "150", "--out", str(out)], check=True, capture_output=True,
                   timeout=300)
    s = json.loads((out / "summary.json").read_text())
    assert set(s) == {"narrow", "wide", "helios"}
    for v in s.values():
        assert set(v) == {"mean_error", "ball_error", "players_error", "width_share", "goal_diff", "weighted_error",
                          "weighted_error_per_episode"}
        assert abs(sum(v["width_share"].values()) - 1.0) < 1e-9
    assert s["narrow"]["width_share"]["narrow"] == 1.0 and s["wide"]["width_share"]["wide"] == 1.0
    assert (out / "policies.png").stat().st_size > 1000


def test_trained_sb3_policy_is_usable(tmp_path):
    from stable_baselines3 import PPO

    from ss2d_env.envs.vision_env import SS2DVisionEnv
    from ss2d_env.view.evaluate import evaluate_policies

    env = SS2DVisionEnv({"match": {"max_cycles": 60}, "neck_bins": 3})
    model = PPO("MlpPolicy", env, n_steps=32, batch_size=32, seed=0, verbose=0)
    model.learn(total_timesteps=32)
    path = tmp_path / "p.zip"
    model.save(path)
    s = evaluate_policies([str(path), "wide"], episodes=1, cycles=40, progress=False)
    again = evaluate_policies([str(path)], episodes=1, cycles=40, progress=False)
    assert s[str(path)] == again[str(path)]  # the loaded policy acts deterministically
    assert s["wide"]["width_share"] == {"narrow": 0.0, "normal": 0.0, "wide": 1.0}
    share = s[str(path)]["width_share"]
    assert abs(sum(share.values()) - 1.0) < 1e-12 and np.isfinite(s[str(path)]["mean_error"])
    with pytest.raises(FileNotFoundError):
        make_policy(str(tmp_path / "missing.zip"))
    (tmp_path / "bad.zip").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="loadable"):
        make_policy(str(tmp_path / "bad.zip"))


@pytest.mark.parametrize("name", ["learned", "learned_team"])
def test_shipped_learned_policy_runs_in_the_gym_env(name):
    import gymnasium as gym

    import ss2d_env  # noqa: F401
    from ss2d_env.view.policies import LEARNED_PATH, LEARNED_TEAM_PATH
    from ss2d_env.view.rl import normalizer_path

    path = LEARNED_PATH if name == "learned" else LEARNED_TEAM_PATH
    assert path.exists() and normalizer_path(path).exists()
    info = json.loads(path.with_suffix(".json").read_text())
    assert {"algo", "seed", "timesteps", "train_wall_s", "test"} <= set(info)
    pol = make_policy(name)
    assert pol.name == name and pol.neck_bins >= 2
    env = gym.make("SS2DVision-v0", neck_bins=pol.neck_bins, match={"max_cycles": 30})
    obs, _ = env.reset(seed=0)
    for _ in range(30):
        a = pol.predict(obs)
        assert env.action_space.contains(a)
        obs, r, term, trunc, _ = env.step(a)
    assert trunc
