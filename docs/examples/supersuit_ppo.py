"""One shared stable-baselines3 PPO for the 11 left players, through SuperSuit's vector wrappers.

The PettingZoo env with ``parallel_action="multidiscrete"`` (``MultiDiscrete([3, 5])`` per
agent: view width, neck bin) and ``parallel_agents="left"`` becomes a vector env of 11 slots
(``pettingzoo_env_to_vec_env_v1``); ``concat_vec_envs_v1`` stacks ``--copies`` matches of it.

    python docs/examples/supersuit_ppo.py                           # 2 matches x 11 players
    python docs/examples/supersuit_ppo.py --timesteps 64 --cycles 32 --copies 1   # smoke run

Seeding: SuperSuit's SB3 wrapper cannot seed (its ``seed()`` calls ``ConcatVecEnv.seed``, which
SuperSuit 3.11 does not have), so do not pass ``seed=`` to PPO. Seed the concatenated env
instead: ``reset(seed=s)`` plays copy *i* from ``s + i``, and each copy's later resets continue
its own stream. Do seed it: the copies are pickles of one env, and a pickle of this env is an
exact copy, so unseeded copies would all play the same game.

Needs ``pip install 'ss2d-vision[rl]' supersuit``.
"""

from __future__ import annotations

import argparse

import supersuit as ss
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.utils import set_random_seed
from stable_baselines3.common.vec_env import VecMonitor

import ss2d_env


def main(timesteps: int, cycles: int, copies: int, seed: int) -> float:
    """Train for ``timesteps`` steps of all slots together; the mean evaluation return per player."""
    torch.set_num_threads(1)
    set_random_seed(seed)  # torch and numpy of the learner (the envs are seeded below)
    env = ss2d_env.parallel_env(match={"max_cycles": cycles}, parallel_agents="left",
                                parallel_action="multidiscrete", neck_bins=5)
    venv = ss.pettingzoo_env_to_vec_env_v1(env)
    venv = ss.concat_vec_envs_v1(venv, copies, num_cpus=0, base_class="stable_baselines3")
    venv.venv.reset(seed=seed)  # the inner ConcatVecEnv: copy i plays seed + i
    venv = VecMonitor(venv)
    n_steps = max(8, min(256, timesteps // venv.num_envs))
    model = PPO("MlpPolicy", venv, n_steps=n_steps, batch_size=n_steps * venv.num_envs // 4, n_epochs=2,
                gamma=0.95, verbose=0)
    model.learn(total_timesteps=timesteps)
    mean, std = evaluate_policy(model, venv, n_eval_episodes=venv.num_envs, deterministic=True)
    print(f"mean_return={mean:.3f} std={std:.3f} slots={venv.num_envs} cycles_per_episode={cycles}")
    return mean


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timesteps", type=int, default=20_000, help="training steps (all slots together)")
    parser.add_argument("--cycles", type=int, default=300, help="cycles per episode")
    parser.add_argument("--copies", type=int, default=2, help="matches stacked by concat_vec_envs_v1")
    parser.add_argument("--seed", type=int, default=0, help="seed (copy i of the matches plays seed + i)")
    a = parser.parse_args()
    main(a.timesteps, a.cycles, a.copies, a.seed)
