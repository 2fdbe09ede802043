"""Train stable-baselines3 PPO on ``SS2DVision-v0`` and score it with ``evaluate_policy``.

One player (left_9) learns its view width (``Discrete(3)``; the neck is the scripted helios-like one;
``--neck-bins 5`` lets it choose the neck angle too: ``MultiDiscrete([3, 5])``) from own-frame,
normalised observations (``OwnFrameObservation``); the reward is minus the weighted
error [m] of its beliefs, so higher is better. The trained policy is scored beside the always-wide
view (neck straight) on the same held-out games.

    python docs/examples/sb3_ppo.py                          # 20 000 cycles, about 2 minutes
    python docs/examples/sb3_ppo.py --timesteps 128 --cycles 64   # smoke run (tests/test_examples.py)

Needs ``pip install 'ss2d-vision[rl]'`` (stable-baselines3, torch).
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor

import ss2d_env  # noqa: F401  (registers SS2DVision-v0)
from ss2d_env.envs.own_frame import OwnFrameObservation


class AlwaysWide:
    """The baseline: wide view (180 deg, a see every 3rd cycle); with neck bins, the neck straight (0 deg)."""

    def __init__(self, neck_bins: int) -> None:
        self.action = [2, neck_bins // 2] if neck_bins else 2

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        """SB3's predict: the same action for every observation of the batch."""
        return np.array([self.action] * len(np.atleast_2d(obs))), state


def _env(config: dict):
    return Monitor(OwnFrameObservation(gym.make("SS2DVision-v0", config=config)))


def main(timesteps: int, cycles: int, seed: int, progress: bool = True, neck_bins: int = 0) -> float:
    """Train for ``timesteps`` cycles on episodes of ``cycles`` cycles; the mean evaluation return."""
    torch.set_num_threads(1)  # small MLPs: one thread is fastest
    config = {"match": {"max_cycles": cycles}, "neck_bins": neck_bins}
    env = _env(config)
    n_steps = min(512, timesteps)
    model = PPO("MlpPolicy", env, n_steps=n_steps, batch_size=min(128, n_steps), n_epochs=10, gamma=0.95,
                learning_rate=1e-3,
                seed=seed, verbose=0)
    model.learn(total_timesteps=timesteps, progress_bar=progress)
    scores = {}
    for name, policy in (("ppo", model), ("always_wide", AlwaysWide(neck_bins))):
        eval_env = _env(config)
        eval_env.reset(seed=seed + 10_000)  # held-out games: later resets continue this seed's stream
        scores[name] = evaluate_policy(policy, eval_env, n_eval_episodes=2, deterministic=True)
    (mean, std), (wide, wide_std) = scores["ppo"], scores["always_wide"]
    print(f"mean_return={mean:.3f} std={std:.3f} always_wide={wide:.3f} std={wide_std:.3f} "
          f"cycles_per_episode={cycles}")
    return mean


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timesteps", type=int, default=20_000, help="training cycles")
    parser.add_argument("--cycles", type=int, default=500, help="cycles per episode")
    parser.add_argument("--seed", type=int, default=0, help="training seed (evaluation: seed + 10000)")
    parser.add_argument("--neck-bins", type=int, default=0, help="0: the scripted neck; N >= 2: the agent picks it")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    a = parser.parse_args()
    main(a.timesteps, a.cycles, a.seed, progress=not a.no_progress, neck_bins=a.neck_bins)
