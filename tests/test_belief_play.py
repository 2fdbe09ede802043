"""Belief-driven teams, ss2d view goals, the team VecEnv and the DQN action wrapper."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from ss2d_env.core.match import Match, MatchConfig
from ss2d_env.envs.belief_team import BeliefPlay
from ss2d_env.envs.common import EnvConfig
from ss2d_env.view.goals import evaluate_goals, play_game


def _run(cfg, seed=4, hook=None):
    m = Match(cfg, seed=seed, decision_hook=hook)
    while not m.done:
        m.step()
    return m


def test_belief_team_decides_from_its_beliefs():
    base = dict(max_cycles=300, left_team="possession", right_team="possession")
    truth = _run(MatchConfig(**base))
    belief = _run(MatchConfig(**base), hook=BeliefPlay(("left",)))
    # the right team decides from the truth in both games, the left one does not: the games part
    assert not np.allclose(truth.field.pos, belief.field.pos)
    # the belief players' world model is what the estimator believes, close to the truth when fresh
    b = belief.hook
    assert b.agents == list(range(1, 12))
    err = np.hypot(*(b.pos[9, 0] - belief.field.pos[0]))
    assert belief.tracker.pos_count[8, 0] > 5 or err < 5.0
    # own pose is exact
    assert np.allclose(b.pos[9, 9], belief.field.pos[9])


def test_belief_match_is_deterministic():
    cfg = MatchConfig(max_cycles=120)
    a, b = _run(cfg, 7, BeliefPlay(("right",))), _run(cfg, 7, BeliefPlay(("right",)))
    assert np.array_equal(a.field.pos, b.field.pos)


def test_belief_config_errors():
    with pytest.raises(ValueError, match="belief_sides"):
        BeliefPlay(("middle",))
    with pytest.raises(ValueError, match="belief_estimator"):
        BeliefPlay(("left",), "dnn")
    with pytest.raises(ValueError, match="EnvConfig.belief_sides"):
        EnvConfig(belief_sides=("middle",))
    with pytest.raises(ValueError, match="EnvConfig.belief_estimator"):
        EnvConfig(belief_sides=("left",), belief_estimator="joint")
    assert EnvConfig.coerce({"belief_sides": ["left"]}).belief_sides == ("left",)
    assert isinstance(EnvConfig(belief_sides=("left",)).new_match().hook, BeliefPlay)


def test_view_policy_drives_the_belief_team():
    r = play_game("wide", seed=3, cycles=60)
    assert r["width_share"][2] == 1.0
    r = play_game("true_state", seed=3, cycles=60)
    assert set(r) >= {"goals_for", "goals_against"}


def test_goals_summary_and_cli(tmp_path):
    s = evaluate_goals(["true_state", "narrow"], games=2, cycles=50, progress=False)
    assert set(s) == {"true_state", "narrow"}
    assert len(s["narrow"]["per_game"]) == 2 and s["narrow"]["width_share"]["narrow"] == 1.0
    with pytest.raises(ValueError, match="unknown view policy"):
        evaluate_goals(["true_state", "psychic"], games=1, cycles=10, progress=False)
    out = tmp_path / "g"
    subprocess.run([sys.executable, "-m", "ss2d_env.cli", "view", "goals", "--policy", "true_state,helios",
                    "--games", "2", "--cycles", "60", "--workers", "2", "--out", str(out)], check=True,
                   capture_output=True, timeout=300)
    g = json.loads((out / "goals.json").read_text())
    assert set(g) == {"true_state", "helios"} and (out / "goals.png").stat().st_size > 1000


def test_team_vec_env_and_its_policy_in_the_gym_env(tmp_path):
    from stable_baselines3 import PPO

    from ss2d_env.view.policies import make_policy
    from ss2d_env.view.rl.team_vec_env import TeamVecEnv

    v = TeamVecEnv({"match": {"max_cycles": 20}}, neck_bins=3, seed=0)
    o = v.reset()
    assert o.shape == (11, v.observation_space.shape[0])
    for _ in range(20):
        o, r, d, info = v.step(np.tile([2, 0], (11, 1)))
        assert r.shape == (11,) and np.isfinite(r).all()
    assert d.all() and "terminal_observation" in info[0]  # all 11 end together, then a reset
    w = TeamVecEnv({"match": {"max_cycles": 20}}, neck_bins=3, seed=0)
    assert np.array_equal(w.reset(), TeamVecEnv({"match": {"max_cycles": 20}}, neck_bins=3, seed=0).reset())
    with pytest.raises(ValueError, match="team"):
        TeamVecEnv(team="centre")
    for bad in (np.zeros((11, 2)), np.zeros((10, 2), dtype=int), np.tile([3, 0], (11, 1)), np.tile([0, 3], (11, 1))):
        with pytest.raises(ValueError, match="actions"):
            w.step_async(bad)
    model = PPO("MlpPolicy", w, n_steps=16, batch_size=88, verbose=0)
    model.learn(176)
    model.save(tmp_path / "team.zip")
    pol = make_policy(str(tmp_path / "team.zip"))
    m = Match(MatchConfig(max_cycles=5), seed=0)
    acts = pol.act_many(m, list(range(1, 12)))
    assert len(acts) == 11 and all(a[0] in (0, 1, 2) and a[1] in (-90.0, 0.0, 90.0) for a in acts)


def test_flat_action_wrapper_and_normaliser(tmp_path):
    import gymnasium as gym

    import ss2d_env  # noqa: F401
    from ss2d_env.view.rl import FlatViewNeck, ObsNormalizer

    env = FlatViewNeck(gym.make("SS2DVision-v0", neck_bins=5, match={"max_cycles": 10}))
    assert env.action_space.n == 15 and list(env.action(13)) == [2, 3]
    with pytest.raises(ValueError, match="MultiDiscrete"):
        FlatViewNeck(gym.make("SS2DVision-v0", match={"max_cycles": 10}))
    n = ObsNormalizer([1.0, 2.0], [4.0, 0.0])
    assert np.allclose(n(np.array([3.0, 2.0])), [1.0, 0.0], atol=1e-6)
    bad = tmp_path / "x.normalize.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="corrupt"):
        ObsNormalizer.load(bad)
    with pytest.raises(ValueError, match="finite"):
        ObsNormalizer([np.nan], [1.0])


def test_imitation_reaches_the_teacher_with_dagger():
    """DAgger on a tiny budget: the clone's actions match wide_scan on its own states."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    import ss2d_env  # noqa: F401
    from ss2d_env.view.rl import dagger, env_kwargs, teacher_rollouts

    torch.manual_seed(0)
    kw = env_kwargs(200, 3, "last_seen")
    envs = VecNormalize(make_vec_env("ss2d_env:SS2DVision-v0", n_envs=1, seed=0, env_kwargs=kw))
    model = PPO("MlpPolicy", envs, n_steps=64, seed=0, verbose=0)
    # 3000 cycles per round: with 2000 the clone sat at the threshold (0.89 after the wait-request and
    # goalie messages moved the observations; 0.997 with 3000, whatever torch's seed)
    dagger(model, envs, kw, "wide_scan", cycles=3000, rounds=3, epochs=10, seed=1, log=lambda *_: None)
    o, a = teacher_rollouts(kw, "wide_scan", 300, seed=99, learner=model, vec_normalize=envs)
    assert set(a[:, 0]) == {2} and set(a[:, 1]) <= {0, 2}  # the teacher: wide, neck -90 / +90
    with torch.no_grad():
        x = torch.as_tensor(envs.normalize_obs(o), dtype=torch.float32)
        pred = model.policy.get_distribution(x).get_actions(deterministic=True).numpy()
    assert (pred == a).all(axis=1).mean() > 0.9
    with pytest.raises(ValueError, match="neck_bins"):
        teacher_rollouts(env_kwargs(50, 0, "last_seen"), "wide_scan", 10, seed=0)
