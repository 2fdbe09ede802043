"""Run folders, env arguments and the train-evaluate-save loop of the training scripts."""

from __future__ import annotations

import json
from pathlib import Path

from ...io.atomic import atomic_write_text
from .callbacks import SaveNormalizerOnBest, fixed_seed_eval_callback
from .normalize import normalizer_path, save_normalizer
from .save_util import save_model

__all__ = ['env_kwargs', 'new_run_dir', 'learn_and_save']


def env_kwargs(episode_cycles: int, neck_bins: int, estimator: str, *, ball_weight: float = 2.0,
               near_ball_sigma: float = 20.0) -> dict:
    """``gym.make`` keyword arguments of SS2DVision-v0 for the training scripts."""
    return {"config": {"match": {"max_cycles": episode_cycles}, "neck_bins": neck_bins, "estimator": estimator,
                       "ball_weight": ball_weight, "near_ball_sigma": near_ball_sigma}}


def new_run_dir(out: str | Path, algo: str, seed: int, args) -> Path:
    """``OUT/SS2DVision-v0__<algo>__<seed>__<time>`` with ``args.json`` (CleanRL's run naming)."""
    import dataclasses
    import time

    run = Path(out) / f"SS2DVision-v0__{algo}__{seed}__{int(time.time())}"
    run.mkdir(parents=True, exist_ok=True)
    atomic_write_text(run / "args.json", json.dumps(dataclasses.asdict(args), indent=1))
    return run


def learn_and_save(model, run: Path, eval_env, *, eval_seed: int, eval_freq: int, eval_episodes: int,
                   total_timesteps: int, progress: bool, extra_callbacks=()) -> dict:
    """Train with CSV (+TensorBoard if installed) logs and fixed-seed evaluations; save the policies.

    Writes (atomically) ``best_model.zip`` at each new best evaluation and ``final_model.zip`` at the
    end, each with its safe ``.safetensors`` + ``.policy.json`` and normaliser, ``eval/evaluations.npz``
    and ``result.json`` (wall time, steps, best mean evaluation reward = minus the summed weighted
    error of an episode).
    """
    import time

    from stable_baselines3.common.logger import configure

    formats = ["csv"]
    try:
        import tensorboard  # noqa: F401

        formats.append("tensorboard")
    except ImportError:
        pass
    model.set_logger(configure(str(run / "logs"), formats))
    callback = fixed_seed_eval_callback(eval_env, eval_seed, best_model_save_path=None,
                                        log_path=str(run / "eval"), eval_freq=max(1, eval_freq // model.n_envs),
                                        n_eval_episodes=eval_episodes, deterministic=True,
                                        callback_on_new_best=SaveNormalizerOnBest(run), verbose=0)
    t0 = time.time()
    model.learn(total_timesteps=total_timesteps, callback=[callback, *extra_callbacks], progress_bar=progress)
    save_model(model, run / "final_model.zip")
    vn = model.get_vec_normalize_env()
    if vn is not None:
        save_normalizer(vn, normalizer_path(run / "final_model.zip"))
    result = {"wall_s": time.time() - t0, "timesteps": int(model.num_timesteps),
              "best_mean_reward": float(callback.best_mean_reward)}
    atomic_write_text(run / "result.json", json.dumps(result, indent=1))
    return result
