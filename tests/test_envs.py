"""Gymnasium / SB3 / PettingZoo API checks, determinism, pickle, spec JSON, render, bad input."""

from __future__ import annotations

import copy
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

import ss2d_env
from ss2d_env.envs.vision_env import SS2DVisionEnv

SMALL = {"match": {"max_cycles": 260}}


def test_gymnasium_check_env_no_warnings():
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gym.make("SS2DVision-v0", config=SMALL).unwrapped)
        check_env(gym.make("ss2d_env:SS2DVision-v0", config=SMALL, neck_bins=5).unwrapped)


def test_sb3_check_env():
    from stable_baselines3.common.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(SS2DVisionEnv(SMALL))


def test_parallel_api():
    parallel_api_test(ss2d_env.parallel_env(match={"max_cycles": 40}), num_cycles=50)


def test_parallel_env_of_one_team():
    env = ss2d_env.parallel_env(match={"max_cycles": 40}, parallel_agents="right")
    parallel_api_test(env, num_cycles=10)
    assert env.possible_agents == [f"right_{i}" for i in range(1, 12)]
    with pytest.raises(ValueError, match="parallel_agents"):
        ss2d_env.parallel_env(parallel_agents="middle")


def _rollout_gym(seed, n=220):
    env = gym.make("SS2DVision-v0", config=SMALL)
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [obs]
    rews = []
    for _ in range(n):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        out.append(obs)
        rews.append(r)
    return np.array(out), np.array(rews), info["true_state"]["pos"]


def test_gym_seeded_determinism_220_steps():
    a, ra, pa = _rollout_gym(3)
    b, rb, pb = _rollout_gym(3)
    c, _, _ = _rollout_gym(4)
    assert np.array_equal(a, b) and np.array_equal(ra, rb) and np.array_equal(pa, pb)
    assert not np.array_equal(a, c)


def _rollout_par(seed, n=210):
    env = ss2d_env.parallel_env(match={"max_cycles": 260})
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(0)
    frames = [np.stack([obs[a] for a in env.possible_agents])]
    for _ in range(n):
        acts = {a: {"view_width": int(rng.integers(3)), "neck": rng.uniform(-90, 90, 1).astype(np.float32)}
                for a in env.agents}
        obs, rew, term, trunc, info = env.step(acts)
        frames.append(np.stack([obs[a] for a in env.possible_agents]))
    return np.array(frames)


def test_parallel_seeded_determinism_210_steps():
    assert np.array_equal(_rollout_par(5), _rollout_par(5))
    assert not np.array_equal(_rollout_par(5, 20), _rollout_par(6, 20))


def test_pickle_and_spec_json_roundtrip():
    env = gym.make("SS2DVision-v0", config=SMALL, agent="left_5")
    env.reset(seed=1)
    env2 = pickle.loads(pickle.dumps(env))
    assert np.array_equal(env2.step(1)[0], env.step(1)[0])
    spec = gym.envs.registration.EnvSpec.from_json(env.spec.to_json())
    env3 = gym.make(spec)
    assert env3.unwrapped.config == env.unwrapped.config
    penv = ss2d_env.parallel_env(match={"max_cycles": 30})
    penv.reset(seed=2)
    penv2 = pickle.loads(pickle.dumps(penv))
    penv2.reset(seed=2)
    o1, _ = penv.reset(seed=2)
    o2, _ = penv2.reset(seed=2)
    assert all(np.array_equal(o1[a], o2[a]) for a in o1)


def test_render_rgb_array():
    env = gym.make("SS2DVision-v0", config=SMALL, render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(5):
        env.step(0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.std() > 10  # not a blank image
    env.close()
    env.close()


@pytest.mark.parametrize("bad", [3, -1, 1.5, np.array([1, 2]), "wide", np.nan])
def test_bad_gym_actions(bad):
    env = gym.make("SS2DVision-v0", config=SMALL, disable_env_checker=True)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="view width|integer"):
        env.step(bad)


def test_bad_parallel_actions():
    env = ss2d_env.parallel_env(match={"max_cycles": 30})
    env.reset(seed=0)
    good = {"view_width": 1, "neck": np.zeros(1, np.float32)}
    for bad, msg in (({"view_width": 5, "neck": np.zeros(1)}, "view_width"),
                     ({"view_width": 1, "neck": np.array([np.nan])}, "neck"),
                     ({"view_width": 1, "neck": np.zeros(2)}, "neck"),
                     ({"view_width": 1}, "keys")):
        with pytest.raises(ValueError, match=msg):
            env.step({"left_1": bad, "left_2": good})
    with pytest.raises(ValueError, match="unknown"):
        env.step({"left_12": good})


def test_view_width_changes_see_rate():
    rates = []
    for w in (0, 1, 2):
        env = gym.make("SS2DVision-v0", config=SMALL, disable_env_checker=True)
        env.reset(seed=0)
        saw = [env.step(w)[4]["saw"] for _ in range(60)]
        rates.append(np.mean(saw[3:]))
    assert rates[0] == 1.0 and abs(rates[1] - 0.5) < 0.03 and abs(rates[2] - 1 / 3) < 0.03


def test_focus_actions_change_the_sensor():
    from gymnasium.utils.env_checker import check_env

    env = gym.make("SS2DVision-v0", config=SMALL, neck_bins=3, focus_bins=5)
    assert env.action_space == gym.spaces.MultiDiscrete([3, 3, 5])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.array([0, 1, 4]))
    m = env.unwrapped.match
    assert m.focus_dist[9] == 40.0
    with pytest.raises(ValueError, match="MultiDiscrete"):
        env.step(np.array([0, 1, 5]))
    penv = ss2d_env.parallel_env(match={"max_cycles": 40}, focus_bins=2)
    parallel_api_test(penv, num_cycles=10)
    penv.reset(seed=0)
    act = {"view_width": 0, "neck": np.zeros(1, np.float32), "focus": np.array([20.0, 10.0], np.float32)}
    penv.step({"left_3": act})
    assert penv.match.focus_dist[3] == 20.0 and abs(np.rad2deg(penv.match.focus_dir[3]) - 10.0) < 1e-6
    with pytest.raises(ValueError, match="focus"):
        penv.step({"left_3": {**act, "focus": np.array([50.0, 0.0])}})


def test_reward_follows_the_chosen_estimator():
    rewards = {"last_seen": [], "helios": []}
    for seed in (1, 2, 3):  # pooled: one short game's first cycles can go either way
        for name in rewards:
            env = gym.make("SS2DVision-v0", config=SMALL, estimator=name, disable_env_checker=True)
            env.reset(seed=seed)
            rewards[name] += [env.step(1)[1] for _ in range(120)]
    assert rewards["last_seen"] != rewards["helios"]
    assert np.mean(rewards["helios"]) > np.mean(rewards["last_seen"])  # dead reckoning helps
    with pytest.raises(ValueError, match="estimator"):
        SS2DVisionEnv(SMALL, estimator="oracle")


MD = {"match": {"max_cycles": 120}, "parallel_action": "multidiscrete", "neck_bins": 5}


def test_parallel_multidiscrete_api():
    env = ss2d_env.parallel_env(MD, focus_bins=3)
    assert env.action_space("left_4") == gym.spaces.MultiDiscrete([3, 5, 3])
    parallel_api_test(env, num_cycles=30)
    env.reset(seed=0)
    for _ in range(3):  # neck bin 4 = +90 deg, focus bin 1 = 20 m; the neck turns at most 180 deg a cycle
        env.step({"left_4": np.array([0, 4, 1])})
    assert np.isclose(np.rad2deg(env.match.field.neck[4]), 90.0) and env.match.focus_dist[4] == 20.0
    assert env.match.view_width[4] == 0
    for bad, msg in ((np.array([0, 5, 0]), "outside MultiDiscrete"), (np.array([3, 0, 0]), "view width"),
                     (np.array([0.0, 1.0, 0.0]), "integer"), (np.array([0, 1]), "3 integers"),
                     ({"view_width": 0, "neck": np.zeros(1)}, "integer")):
        with pytest.raises(ValueError, match=f"left_4: action.*{msg}|{msg}"):
            env.step({"left_4": bad})
    assert ss2d_env.parallel_env(MD).action_space("right_1") == gym.spaces.MultiDiscrete([3, 5])


def test_parallel_action_config_errors():
    with pytest.raises(ValueError, match="parallel_action.*neck_bins"):
        ss2d_env.parallel_env(parallel_action="multidiscrete")
    with pytest.raises(ValueError, match="parallel_action must be"):
        ss2d_env.parallel_env(parallel_action="box")


def _rollout_md(seed, n=80):
    env = ss2d_env.parallel_env(MD)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    frames, rewards, states = [np.stack([obs[a] for a in env.possible_agents])], [], [env.state()]
    for _ in range(n):
        acts = {a: rng.integers(0, [3, 5]) for a in env.agents}
        obs, rew, term, trunc, info = env.step(acts)
        frames.append(np.stack([obs[a] for a in env.possible_agents]))
        rewards.append([rew[a] for a in env.possible_agents])
        states.append(env.state())
    return np.array(frames), np.array(rewards), np.array(states)


def test_parallel_multidiscrete_seeded_determinism_80_steps():
    a, b, c = _rollout_md(7), _rollout_md(7), _rollout_md(8, 20)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not np.array_equal(a[0][:21], c[0])


def test_parallel_state_is_the_truth():
    from pettingzoo.test.state_test import state_test
    from pettingzoo.utils.conversions import parallel_to_aec

    from ss2d_env.core.referee import PLAY_MODES
    from ss2d_env.envs.parallel_env import STATE_FEATURES, STATE_SIZE

    env = ss2d_env.parallel_env(match={"max_cycles": 60})
    with pytest.raises(RuntimeError, match="reset"):
        env.state()
    aec = parallel_to_aec(ss2d_env.parallel_env(match={"max_cycles": 60}))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        state_test(aec, env, num_cycles=10)
    env.reset(seed=3)
    for _ in range(45):
        env.step({})
    s, m = env.state(), env.match
    assert s.dtype == np.float32 and s.shape == env.state_space.shape == (STATE_SIZE,) == (156,)
    assert env.state_space.contains(s)
    rows = s[:23 * 6].reshape(23, 6)
    f = m.field
    for k, truth in enumerate((f.pos[:, 0], f.pos[:, 1], f.vel[:, 0], f.vel[:, 1], f.body, f.neck)):
        assert np.allclose(rows[:, k], truth, atol=1e-5)
    modes = s[23 * 6:-1]
    assert modes.sum() == 1 and PLAY_MODES[int(modes.argmax())] == m.referee.play_mode
    assert np.isclose(s[-1], 45 / 60)
    assert STATE_FEATURES[6 * 9] == "left_9.x" and STATE_FEATURES[-1] == "cycle_frac"


@pytest.mark.parametrize("copier", [lambda e: pickle.loads(pickle.dumps(e)), copy.deepcopy])
def test_copies_continue_mid_episode(copier):
    env = gym.make("SS2DVision-v0", config=SMALL, neck_bins=3, render_mode="rgb_array")
    env.reset(seed=1)
    for _ in range(30):
        env.step(np.array([2, 0]))
    env.render()  # a renderer exists: the copy must not need it
    env2 = copier(env)
    for k in range(25):
        act = np.array([k % 3, (k + 1) % 3])
        o1, r1, *_ = env.step(act)
        o2, r2, *_ = env2.step(act)
        assert np.array_equal(o1, o2) and r1 == r2
    assert env2.render().shape == env.render().shape
    assert np.array_equal(env.reset()[0], env2.reset()[0])  # the seed streams were copied too
    penv = ss2d_env.parallel_env(MD)
    penv.reset(seed=2)
    for _ in range(30):
        penv.step({a: np.array([1, 2]) for a in penv.agents})
    penv2 = copier(penv)
    assert penv2.agents == penv.agents and penv2.match.cycle == 30
    for k in range(25):
        acts = {a: np.array([k % 3, k % 5]) for a in penv.agents}
        (o1, r1, *_), (o2, r2, *_) = penv.step(acts), penv2.step(acts)
        assert all(np.array_equal(o1[a], o2[a]) and r1[a] == r2[a] for a in o1)
    assert np.array_equal(penv.state(), penv2.state())
    o1, o2 = penv.reset()[0], penv2.reset()[0]
    assert all(np.array_equal(o1[a], o2[a]) for a in o1)
