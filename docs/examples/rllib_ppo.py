"""RLlib multi-agent PPO on the PettingZoo env: one shared policy for the 11 left players.

The ParallelEnv goes into RLlib through ``ray.rllib.env.wrappers.pettingzoo_env.ParallelPettingZooEnv``;
every agent maps to the policy ``"shared"``. The action is the ``MultiDiscrete([3, 5])`` option
(view width, neck bin); RLlib would take the Dict action too.

    python docs/examples/rllib_ppo.py                                  # 5 iterations
    python docs/examples/rllib_ppo.py --iterations 1 --cycles 32 --batch 64   # smoke run

Needs ``pip install "ray[rllib]"`` (ray 2.61 pins ``gymnasium==1.2.2``: install it in an
environment of its own if yours has another Gymnasium). Runs in this process
(``num_env_runners=0``, ``local_mode``-like), on the CPU.
"""

from __future__ import annotations

import argparse

import ray
from ray.rllib.algorithms.ppo import PPOConfig
from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv
from ray.tune.registry import register_env

import ss2d_env


def make_env(env_config: dict) -> ParallelPettingZooEnv:
    """The RLlib env: the left team of the PettingZoo env, MultiDiscrete action."""
    return ParallelPettingZooEnv(ss2d_env.parallel_env(
        match={"max_cycles": env_config["cycles"]}, parallel_agents="left",
        parallel_action="multidiscrete", neck_bins=5))


def main(iterations: int, cycles: int, batch: int, seed: int) -> float:
    """Train ``iterations`` PPO iterations of ``batch`` agent steps; the last mean episode return."""
    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False, ignore_reinit_error=True)
    register_env("ss2d_left", make_env)
    config = (
        PPOConfig()
        .environment("ss2d_left", env_config={"cycles": cycles})
        .env_runners(num_env_runners=0, num_envs_per_env_runner=1)
        .multi_agent(policies={"shared"}, policy_mapping_fn=lambda agent_id, episode, **kw: "shared")
        .training(train_batch_size_per_learner=batch, minibatch_size=max(16, batch // 4), num_epochs=1,
                  gamma=0.95)
        .debugging(seed=seed)
    )
    algo = config.build_algo()
    ret = float("nan")
    for i in range(iterations):
        result = algo.train()
        ret = float(result["env_runners"].get("episode_return_mean", float("nan")))
        print(f"iteration={i + 1} episode_return_mean={ret:.3f} "
              f"env_steps={result['env_runners'].get('num_env_steps_sampled_lifetime')}")
    algo.stop()
    ray.shutdown()
    return ret


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=5, help="PPO training iterations")
    parser.add_argument("--cycles", type=int, default=300, help="cycles per episode")
    parser.add_argument("--batch", type=int, default=4000, help="agent steps per iteration")
    parser.add_argument("--seed", type=int, default=0, help="RLlib seed (envs, torch)")
    a = parser.parse_args()
    main(a.iterations, a.cycles, a.batch, a.seed)
