"""A shared view policy for a whole team, learned with PPO on the PettingZoo env.

CleanRL-style: one file, dataclass arguments. Every player of the team (default left) is one
slot of an SB3 VecEnv (``ss2d_env.view.rl.team_vec_env.TeamVecEnv``, our small stand-in for
SuperSuit), so one policy learns from 11 players' experience at once; the other team looks
with the scripted behaviour. Reward per player: minus its own estimator's weighted error.
Observations and action space (``MultiDiscrete([3, N])``) are those of SS2DVision-v0, so the
saved ``best_model.zip`` runs there, in ``ss2d view evaluate`` and in ``ss2d view goals``.
For clusters, RLlib's multi-agent PPO on the same ParallelEnv (``ParallelPettingZooEnv``) is the
documented path (docs/view.md); Ray is not needed here.
Tiny: ``python experiments/train_view_team.py --total-timesteps 1100 --episode-cycles 64``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import tyro


@dataclass
class Args:
    """Shared-policy PPO for one team on the PettingZoo env."""

    out: str = "runs/view_team"
    """output folder"""
    seed: int = 0
    """training seed (evaluation uses seed + 10000)"""
    total_timesteps: int = 1_000_000
    """player steps (11 per cycle)"""
    team: str = "left"
    """left or right"""
    episode_cycles: int = 1000
    """cycles per episode"""
    neck_bins: int = 3
    """N neck angles in [-90, 90]"""
    estimator: str = "helios"
    """whose error the reward measures"""
    ball_weight: float = 2.0
    """reward weight of the ball"""
    belief: bool = False
    """the team plays on its beliefs while it learns to look"""
    n_steps: int = 128
    """PPO rollout length per player"""
    batch_size: int = 352
    """PPO minibatch"""
    gamma: float = 0.95
    """discount"""
    gae_lambda: float = 0.9
    """GAE lambda"""
    ent_coef: float = 0.01
    """entropy bonus"""
    learning_rate: float = 3e-4
    """Adam step size"""
    eval_freq: int = 110_000
    """evaluate every N player steps"""
    progress: bool = True
    """progress bar"""
    torch_threads: int = 1
    """torch CPU threads (1 is fastest for these small MLPs)"""


def main(args: Args) -> Path:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from ss2d_env.view.rl import env_kwargs, learn_and_save, new_run_dir
    from ss2d_env.view.rl.team_vec_env import TeamVecEnv

    torch.set_num_threads(args.torch_threads)
    run = new_run_dir(args.out, "team_ppo", args.seed, args)
    cfg = env_kwargs(args.episode_cycles, 0, args.estimator, ball_weight=args.ball_weight)["config"]
    if args.belief:
        cfg["belief_sides"] = [args.team]
        cfg["belief_estimator"] = args.estimator
    envs = VecNormalize(VecMonitor(TeamVecEnv(cfg, team=args.team, neck_bins=args.neck_bins, seed=args.seed)),
                        gamma=args.gamma)
    eval_env = VecNormalize(VecMonitor(TeamVecEnv(cfg, team=args.team, neck_bins=args.neck_bins,
                                                  seed=args.seed + 10_000)), training=False, norm_reward=False)
    model = PPO("MlpPolicy", envs, n_steps=args.n_steps, batch_size=min(args.batch_size, args.n_steps * 11),
                gamma=args.gamma, gae_lambda=args.gae_lambda, ent_coef=args.ent_coef,
                learning_rate=args.learning_rate, seed=args.seed, verbose=0)
    # one evaluation episode per slot = one held-out match of the whole team
    result = learn_and_save(model, run, eval_env, eval_seed=args.seed + 10_000, eval_freq=args.eval_freq,
                            eval_episodes=11, total_timesteps=args.total_timesteps, progress=args.progress)
    envs.close()
    eval_env.close()
    print(f"saved {run} ({result['wall_s']:.0f} s, best eval reward {result['best_mean_reward']:.1f})")
    return run


if __name__ == "__main__":
    main(tyro.cli(Args))
