"""Learn where (neck) and how wide (view width) left_9 looks, with PPO (stable-baselines3).

CleanRL-style: one file, dataclass arguments, one seeding block, config beside the results.
Vectorised envs through ``make_vec_env`` (SubprocVecEnv with ``--n-envs > 1``) behind
``VecNormalize`` (observations and rewards), evaluations on fixed held-out games (seed + 10000),
CSV logs (TensorBoard too if installed), a progress bar, the best policy saved as
``best_model.zip`` + ``best_model.normalize.json``.
``--imitate wide_scan`` first imitates a baseline (DAgger: behaviour cloning of the actor plus
the states the clone reaches itself), then PPO fine-tunes it on the reward.
Tiny: ``python experiments/train_view_ppo.py --total-timesteps 512 --n-envs 1 --episode-cycles 128``.
Evaluate: ``ss2d view evaluate --policy RUN/best_model.zip,helios,wide`` (docs/view.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import tyro


@dataclass
class Args:
    """PPO on SS2DVision-v0."""

    out: str = "runs/view_ppo"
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
    """0: width only; N: also one of N neck angles in [-90, 90]"""
    estimator: str = "helios"
    """whose error the reward measures"""
    ball_weight: float = 2.0
    """reward weight of the ball"""
    near_ball_sigma: float = 20.0
    """[m] player weight exp(-d_ball^2/(2 s^2))"""
    n_steps: int = 512
    """PPO rollout length per env"""
    batch_size: int = 256
    """PPO minibatch"""
    gamma: float = 0.95
    """discount (a look pays off over ~20 cycles)"""
    gae_lambda: float = 0.9
    """GAE lambda"""
    ent_coef: float = 0.01
    """entropy bonus"""
    learning_rate: float = 3e-4
    """Adam step size"""
    clip_range: float = 0.2
    """PPO clip range"""
    n_epochs: int = 10
    """PPO epochs per rollout"""
    eval_freq: int = 25_000
    """evaluate every N steps (all envs together)"""
    eval_episodes: int = 2
    """held-out episodes per evaluation"""
    imitate: str = ""
    """pretrain by imitating a baseline policy (e.g. wide_scan)"""
    imitate_cycles: int = 20_000
    """teacher cycles for the imitation"""
    imitate_epochs: int = 5
    """imitation epochs"""
    imitate_rounds: int = 3
    """DAgger rounds (1: plain behaviour cloning)"""
    critic_warmup: int = 50_000
    """after imitation: steps with the actor frozen"""
    progress: bool = True
    """progress bar"""
    torch_threads: int = 1
    """torch CPU threads (1 is fastest for these small MLPs)"""


def main(args: Args) -> Path:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    import ss2d_env  # noqa: F401  (registers SS2DVision-v0)
    from ss2d_env.view.rl import actor_freeze_callback, dagger, env_kwargs, learn_and_save, new_run_dir

    torch.set_num_threads(args.torch_threads)
    run = new_run_dir(args.out, "ppo", args.seed, args)
    kw = env_kwargs(args.episode_cycles, args.neck_bins, args.estimator, ball_weight=args.ball_weight,
                    near_ball_sigma=args.near_ball_sigma)
    vec_cls = SubprocVecEnv if args.n_envs > 1 else DummyVecEnv
    envs = VecNormalize(make_vec_env("ss2d_env:SS2DVision-v0", n_envs=args.n_envs, seed=args.seed, env_kwargs=kw,
                                     vec_env_cls=vec_cls), gamma=args.gamma)
    eval_env = VecNormalize(make_vec_env("ss2d_env:SS2DVision-v0", n_envs=1, seed=args.seed + 10_000,
                                         env_kwargs=kw), training=False, norm_reward=False)
    model = PPO("MlpPolicy", envs, n_steps=args.n_steps, batch_size=min(args.batch_size, args.n_steps * args.n_envs),
                gamma=args.gamma, gae_lambda=args.gae_lambda, ent_coef=args.ent_coef,
                learning_rate=args.learning_rate, clip_range=args.clip_range, n_epochs=args.n_epochs, seed=args.seed,
                verbose=0)
    extra = []
    if args.imitate:  # a warm start: the RL phase then improves on the teacher
        dagger(model, envs, kw, args.imitate, cycles=args.imitate_cycles, rounds=args.imitate_rounds,
               epochs=args.imitate_epochs, seed=args.seed + 20_000)
        extra.append(actor_freeze_callback(args.critic_warmup))
    result = learn_and_save(model, run, eval_env, eval_seed=args.seed + 10_000, eval_freq=args.eval_freq,
                            eval_episodes=args.eval_episodes, total_timesteps=args.total_timesteps,
                            progress=args.progress, extra_callbacks=extra)
    envs.close()
    eval_env.close()
    print(f"saved {run} ({result['wall_s']:.0f} s, best eval reward {result['best_mean_reward']:.1f})")
    return run


if __name__ == "__main__":
    main(tyro.cli(Args))
