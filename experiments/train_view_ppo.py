"""Learn the view width of left_9 with PPO (stable-baselines3) on SS2DVision-v0.

CleanRL-style: one file, dataclass arguments, one seeding block, config beside the results.
Vectorised envs through ``make_vec_env`` (SubprocVecEnv with ``--n-envs > 1``), an EvalCallback
on held-out seeds, CSV progress logs (TensorBoard too if installed), the best policy saved.
Tiny: ``python experiments/train_view_ppo.py --total-timesteps 512 --n-envs 1 --episode-cycles 128``.
The learned policy is evaluated against the baselines with ``ss2d view evaluate`` (docs/view.md).
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

from _args import parse


@dataclass
class Args:
    """PPO on SS2DVision-v0."""

    out: str = field(default="runs/view_ppo", metadata={"help": "output folder"})
    seed: int = field(default=0, metadata={"help": "training seed (evaluation uses seed + 10000)"})
    total_timesteps: int = field(default=200_000, metadata={"help": "environment steps (cycles)"})
    n_envs: int = field(default=2, metadata={"help": "parallel environments (SubprocVecEnv when > 1)"})
    episode_cycles: int = field(default=1000, metadata={"help": "cycles per episode"})
    neck_bins: int = field(default=0, metadata={"help": "0: width only; N: also pick one of N neck angles"})
    estimator: str = field(default="helios", metadata={"help": "whose error the reward measures"})
    n_steps: int = field(default=256, metadata={"help": "PPO rollout length per env"})
    eval_freq: int = field(default=5000, metadata={"help": "evaluate every N steps (per env)"})


def main(args: Args) -> None:
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import EvalCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    import ss2d_env  # noqa: F401  (registers SS2DVision-v0)

    run = Path(args.out) / f"SS2DVision-v0__ppo__{args.seed}__{int(time.time())}"
    run.mkdir(parents=True, exist_ok=True)
    (run / "args.json").write_text(json.dumps(asdict(args), indent=1))
    env_kwargs = {"config": {"match": {"max_cycles": args.episode_cycles}, "neck_bins": args.neck_bins,
                             "estimator": args.estimator}}
    vec_cls = SubprocVecEnv if args.n_envs > 1 else DummyVecEnv
    envs = make_vec_env("ss2d_env:SS2DVision-v0", n_envs=args.n_envs, seed=args.seed, env_kwargs=env_kwargs,
                        vec_env_cls=vec_cls)
    eval_env = make_vec_env("ss2d_env:SS2DVision-v0", n_envs=1, seed=args.seed + 10_000, env_kwargs=env_kwargs)
    model = PPO("MlpPolicy", envs, n_steps=args.n_steps, batch_size=min(256, args.n_steps * args.n_envs),
                seed=args.seed, verbose=0)
    formats = ["csv", "stdout"]
    try:
        import tensorboard  # noqa: F401

        formats.append("tensorboard")
    except ImportError:
        pass
    model.set_logger(configure(str(run / "logs"), formats))
    callback = EvalCallback(eval_env, best_model_save_path=str(run), log_path=str(run / "eval"),
                            eval_freq=max(1, args.eval_freq // args.n_envs), n_eval_episodes=1, deterministic=True)
    t0 = time.time()
    model.learn(total_timesteps=args.total_timesteps, callback=callback, progress_bar=False)
    model.save(run / "final_model")
    (run / "result.json").write_text(json.dumps({"wall_s": time.time() - t0,
                                                 "best_mean_reward": float(callback.best_mean_reward)}, indent=1))
    envs.close()
    eval_env.close()
    print(f"saved {run}")


if __name__ == "__main__":
    main(parse(Args))
