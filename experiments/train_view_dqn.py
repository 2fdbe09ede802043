"""Learn left_9's view width and neck with DQN (stable-baselines3) on SS2DVision-v0.

CleanRL-style: one file, dataclass arguments. DQN needs one Discrete action, so the
``MultiDiscrete([3, N])`` (width, neck bin) action is flattened to ``Discrete(3 N)``
(``ss2d_env.view.rl.FlatViewNeck``); observations are normalised (VecNormalize), evaluations replay
fixed held-out games (seed + 10000), the best policy is saved as ``best_model.zip`` +
``best_model.normalize.json`` (``ss2d view evaluate --policy RUN/best_model.zip`` reads both).
Tiny: ``python experiments/train_view_dqn.py --total-timesteps 512 --episode-cycles 128``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import tyro


@dataclass
class Args:
    """DQN on SS2DVision-v0."""

    out: str = "runs/view_dqn"
    """output folder"""
    seed: int = 0
    """training seed (evaluation uses seed + 10000)"""
    total_timesteps: int = 500_000
    """environment steps (cycles)"""
    n_envs: int = 1
    """parallel environments (SubprocVecEnv when > 1)"""
    episode_cycles: int = 1000
    """cycles per episode"""
    neck_bins: int = 3
    """N neck angles in [-90, 90] (actions: 3 N)"""
    estimator: str = "helios"
    """whose error the reward measures"""
    gamma: float = 0.95
    """discount"""
    learning_rate: float = 5e-4
    """Adam step size"""
    buffer_size: int = 100_000
    """replay buffer (transitions)"""
    learning_starts: int = 5_000
    """random steps before learning"""
    exploration_fraction: float = 0.2
    """share of training with decaying epsilon"""
    target_update_interval: int = 2_000
    """steps between target-net copies"""
    eval_freq: int = 25_000
    """evaluate every N steps"""
    eval_episodes: int = 2
    """held-out episodes per evaluation"""
    progress: bool = True
    """progress bar"""
    torch_threads: int = 1
    """torch CPU threads (1 is fastest for these small MLPs)"""


def main(args: Args) -> Path:
    import torch
    from stable_baselines3 import DQN
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    import ss2d_env  # noqa: F401  (registers SS2DVision-v0)
    from ss2d_env.view.rl import FlatViewNeck, env_kwargs, learn_and_save, new_run_dir

    if args.neck_bins < 2:
        raise SystemExit("--neck-bins must be >= 2 (the neck is part of the DQN action)")
    torch.set_num_threads(args.torch_threads)
    run = new_run_dir(args.out, "dqn", args.seed, args)
    kw = env_kwargs(args.episode_cycles, args.neck_bins, args.estimator)
    vec_cls = SubprocVecEnv if args.n_envs > 1 else DummyVecEnv
    envs = VecNormalize(make_vec_env("ss2d_env:SS2DVision-v0", n_envs=args.n_envs, seed=args.seed, env_kwargs=kw,
                                     wrapper_class=FlatViewNeck, vec_env_cls=vec_cls), gamma=args.gamma)
    eval_env = VecNormalize(make_vec_env("ss2d_env:SS2DVision-v0", n_envs=1, seed=args.seed + 10_000, env_kwargs=kw,
                                         wrapper_class=FlatViewNeck), training=False, norm_reward=False)
    model = DQN("MlpPolicy", envs, gamma=args.gamma, learning_rate=args.learning_rate, buffer_size=args.buffer_size,
                learning_starts=min(args.learning_starts, args.total_timesteps // 2),
                exploration_fraction=args.exploration_fraction, target_update_interval=args.target_update_interval,
                seed=args.seed, verbose=0)
    result = learn_and_save(model, run, eval_env, eval_seed=args.seed + 10_000, eval_freq=args.eval_freq,
                            eval_episodes=args.eval_episodes, total_timesteps=args.total_timesteps,
                            progress=args.progress)
    envs.close()
    eval_env.close()
    print(f"saved {run} ({result['wall_s']:.0f} s, best eval reward {result['best_mean_reward']:.1f})")
    return run


if __name__ == "__main__":
    main(tyro.cli(Args))
