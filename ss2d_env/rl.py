"""Pieces shared by the view-policy training scripts (experiments/train_view_*.py).

Observation normalisation: the scripts train behind SB3's ``VecNormalize``; the running mean
and variance of the observation are written beside the policy ``X.zip`` as ``X.normalize.json``
(plain numbers, no pickle), so that a saved policy acts on raw observations of ``SS2DVision-v0``
(``ss2d_env.policies.SB3Policy`` applies them).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .io.atomic import atomic_write_text

__all__ = ["ObsNormalizer", "save_normalizer", "save_model", "normalizer_path", "env_kwargs", "SaveNormalizerOnBest",
           "fixed_seed_eval_callback", "new_run_dir", "learn_and_save", "FlatViewNeck", "teacher_rollouts",
           "behaviour_clone", "clone_actions", "dagger", "actor_freeze_callback"]


def normalizer_path(policy_zip: str | Path) -> Path:
    """Where the normaliser of ``X.zip`` lives: ``X.normalize.json``."""
    return Path(policy_zip).with_suffix(".normalize.json")


class ObsNormalizer:
    """``clip((obs - mean) / sqrt(var + eps), -clip, clip)``, as VecNormalize does it."""

    def __init__(self, mean, var, clip_obs: float = 10.0, epsilon: float = 1e-8) -> None:
        self.mean = np.asarray(mean, dtype=np.float64)
        self.var = np.asarray(var, dtype=np.float64)
        if self.mean.shape != self.var.shape or self.mean.ndim != 1:
            raise ValueError(f"normaliser mean/var must be equal 1-D arrays, got {self.mean.shape}, {self.var.shape}")
        if not (np.isfinite(self.mean).all() and np.isfinite(self.var).all() and (self.var >= 0).all()):
            raise ValueError("normaliser mean/var must be finite, var >= 0")
        self.clip_obs, self.epsilon = float(clip_obs), float(epsilon)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Normalised float32 observation(s)."""
        z = (np.asarray(obs, dtype=np.float64) - self.mean) / np.sqrt(self.var + self.epsilon)
        return np.clip(z, -self.clip_obs, self.clip_obs).astype(np.float32)

    @classmethod
    def load(cls, path: str | Path) -> ObsNormalizer:
        """From a ``.normalize.json`` file; a clear error if it is missing or corrupt."""
        path = Path(path)
        try:
            d = json.loads(path.read_text())
            return cls(d["mean"], d["var"], d.get("clip_obs", 10.0), d.get("epsilon", 1e-8))
        except FileNotFoundError:
            raise
        except (json.JSONDecodeError, KeyError, TypeError) as exc:
            raise ValueError(f"{path}: corrupt observation normaliser ({exc})") from None


def save_normalizer(vec_normalize, path: str | Path) -> None:
    """Write a VecNormalize's observation statistics as JSON (atomically)."""
    rms = vec_normalize.obs_rms
    atomic_write_text(Path(path), json.dumps({"mean": rms.mean.tolist(), "var": rms.var.tolist(),
                                              "clip_obs": float(vec_normalize.clip_obs),
                                              "epsilon": float(vec_normalize.epsilon)}))


def env_kwargs(episode_cycles: int, neck_bins: int, estimator: str, *, ball_weight: float = 2.0,
               near_ball_sigma: float = 20.0) -> dict:
    """``gym.make`` keyword arguments of SS2DVision-v0 for the training scripts."""
    return {"config": {"match": {"max_cycles": episode_cycles}, "neck_bins": neck_bins, "estimator": estimator,
                       "ball_weight": ball_weight, "near_ball_sigma": near_ball_sigma}}


def save_model(model, path: str | Path) -> None:
    """``model.save`` to ``path`` (a ``.zip``) through a temp file and a rename: never half-written."""
    from .io.atomic import atomic_write

    atomic_write(Path(path), model.save)


def SaveNormalizerOnBest(run: Path):  # noqa: N802  (a factory of an SB3 callback class instance)
    """An SB3 callback for EvalCallback(callback_on_new_best=...): the best model, atomically.

    Writes ``best_model.zip`` and its normaliser (SB3's own best-model save writes in place).
    """
    from stable_baselines3.common.callbacks import BaseCallback

    class _Save(BaseCallback):
        def _on_step(self) -> bool:
            save_model(self.model, run / "best_model.zip")
            vn = self.model.get_vec_normalize_env()
            if vn is not None:
                save_normalizer(vn, normalizer_path(run / "best_model.zip"))
            return True

    return _Save()


def fixed_seed_eval_callback(eval_env, seed: int, **kwargs):
    """An SB3 EvalCallback that replays the same held-out games (``seed``) at every evaluation.

    SB3's own callback resets the eval env without a seed, so each evaluation would score other
    games and the "best" model would be the luckiest draw, not the best policy.
    """
    from stable_baselines3.common.callbacks import EvalCallback

    class _FixedSeedEval(EvalCallback):
        def _on_step(self) -> bool:
            if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
                self.eval_env.seed(seed)
            return super()._on_step()

    return _FixedSeedEval(eval_env, **kwargs)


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

    Writes (atomically) ``best_model.zip`` (+ normaliser) at each new best evaluation, ``final_model.zip``
    (+ normaliser) at the end, ``eval/evaluations.npz`` and ``result.json`` (wall time, steps,
    best mean evaluation reward = minus the summed weighted error of an episode).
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


def FlatViewNeck(env):  # noqa: N802  (a wrapper factory: gymnasium is imported lazily)
    """Wrap a ``MultiDiscrete([3, N])`` SS2DVision-v0 as ``Discrete(3 N)`` (DQN needs one Discrete).

    Action ``a`` means width ``a // N`` and neck bin ``a % N``.
    """
    import gymnasium as gym

    class _Flat(gym.ActionWrapper):
        def __init__(self, env):
            super().__init__(env)
            nvec = getattr(env.action_space, "nvec", ())
            if len(nvec) != 2 or nvec[0] != 3:
                raise ValueError(f"FlatViewNeck needs MultiDiscrete([3, N]), got {env.action_space}")
            self.n_neck = int(nvec[1])
            self.action_space = gym.spaces.Discrete(3 * self.n_neck)

        def action(self, action):
            return np.array(divmod(int(action), self.n_neck), dtype=np.int64)

    return _Flat(env)


def teacher_rollouts(kw: dict, teacher: str, cycles: int, seed: int, agent: int = 9, *, learner=None,
                     vec_normalize=None) -> tuple[np.ndarray, np.ndarray]:
    """Raw observations and the ``MultiDiscrete([3, N])`` actions a baseline policy takes in them.

    The teacher's neck angle is snapped to the nearest of the env's N neck bins (its scripted
    neck, NaN, to the middle bin). Episodes of ``kw``'s length, seeded from ``seed``. With
    ``learner`` (an SB3 model; ``vec_normalize`` for its inputs) the learner acts and the teacher
    only labels: the states are the learner's own (DAgger).
    """
    import gymnasium as gym

    from .envs.common import neck_targets
    from .policies import make_policy

    env = gym.make("SS2DVision-v0", disable_env_checker=True, **kw)
    n = env.unwrapped.config.neck_bins
    if n < 2:
        raise ValueError("imitation needs neck_bins >= 2")
    necks = neck_targets(n)
    pol = make_policy(teacher)
    obs_l, act_l = [], []
    obs, _ = env.reset(seed=seed)
    pol.reset(seed)
    for _ in range(cycles):
        w, neck = pol.act(env.unwrapped.match, agent)
        a = np.array([w, n // 2 if np.isnan(neck) else int(np.argmin(np.abs(necks - neck)))])
        obs_l.append(obs)
        act_l.append(a)
        if learner is not None:
            x = vec_normalize.normalize_obs(obs[None]) if vec_normalize is not None else obs[None]
            a = np.asarray(learner.predict(x, deterministic=True)[0]).reshape(-1)
        obs, _, term, trunc, _ = env.step(a)
        if term or trunc:
            obs, _ = env.reset()
    env.close()
    return np.array(obs_l, dtype=np.float32), np.array(act_l, dtype=np.int64)


def behaviour_clone(model, vec_normalize, obs: np.ndarray, actions: np.ndarray, *, epochs: int = 5,
                    batch: int = 256, lr: float = 1e-3, seed: int = 0, fit_normalizer: bool = True) -> float:
    """Pretrain an SB3 policy to imitate ``actions`` (cross-entropy); returns the final accuracy.

    The VecNormalize observation statistics are first fitted on ``obs`` (``fit_normalizer``) so that the policy sees
    the same normalised inputs during imitation and afterwards. Only the actor is trained.
    """
    import torch

    if fit_normalizer:
        vec_normalize.obs_rms.update(obs)
    x = torch.as_tensor(vec_normalize.normalize_obs(obs), dtype=torch.float32)
    y = torch.as_tensor(actions)
    pol = model.policy
    opt = torch.optim.Adam(pol.parameters(), lr=lr)
    g = torch.Generator().manual_seed(seed)
    for _ in range(epochs):
        for idx in torch.randperm(len(x), generator=g).split(batch):
            dist = pol.get_distribution(x[idx])
            loss = -dist.log_prob(y[idx]).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
    return float((clone_actions(model, vec_normalize, obs) == actions).all(axis=1).mean())


def clone_actions(model, vec_normalize, obs: np.ndarray) -> np.ndarray:
    """The SB3 policy's deterministic actions (n, k) for raw observations (n, d)."""
    import torch

    with torch.no_grad():
        x = torch.as_tensor(vec_normalize.normalize_obs(obs), dtype=torch.float32)
        a = model.policy.get_distribution(x).get_actions(deterministic=True).numpy()
    return a.reshape(len(obs), -1)


def dagger(model, vec_normalize, kw: dict, teacher: str, *, cycles: int = 20_000, rounds: int = 3,
           epochs: int = 5, seed: int = 0, log=print) -> float:
    """Imitation with DAgger: clone the teacher, then add the states the clone itself reaches.

    Plain behaviour cloning drifts: one wrong width puts the clone in states the teacher never
    visits (e.g. narrow) and it stays there. Each further round rolls the current clone out for
    ``cycles // 2`` cycles, labels those states with the teacher and retrains on all data.
    Returns the accuracy on the last round's own-state data before its retraining.
    """
    obs, act = teacher_rollouts(kw, teacher, cycles, seed=seed)
    acc = behaviour_clone(model, vec_normalize, obs, act, epochs=epochs, seed=seed)
    log(f"imitation round 0: {len(obs)} teacher cycles, accuracy {acc:.3f}")
    for r in range(1, rounds):
        o, a = teacher_rollouts(kw, teacher, cycles // 2, seed=seed + r, learner=model, vec_normalize=vec_normalize)
        acc = float((clone_actions(model, vec_normalize, o) == a).all(axis=1).mean())
        obs, act = np.concatenate([obs, o]), np.concatenate([act, a])
        behaviour_clone(model, vec_normalize, obs, act, epochs=epochs, seed=seed + r, fit_normalizer=False)
        log(f"imitation round {r}: accuracy on its own states {acc:.3f}, {len(obs)} cycles in all")
    return acc


def actor_freeze_callback(steps: int):
    """An SB3 callback that keeps a PPO actor fixed for the first ``steps`` steps (critic warm-up).

    After imitation the actor is good but the critic is random: PPO's first advantages are noise
    and would undo the imitation. Freezing ``mlp_extractor.policy_net`` and ``action_net`` lets the
    value function learn the imitated policy's returns first.
    """
    from stable_baselines3.common.callbacks import BaseCallback

    class _Freeze(BaseCallback):
        def _actor_params(self):
            pol = self.model.policy
            return list(pol.mlp_extractor.policy_net.parameters()) + list(pol.action_net.parameters())

        def _on_training_start(self) -> None:
            for p in self._actor_params():
                p.requires_grad_(steps <= 0)

        def _on_step(self) -> bool:
            if self.num_timesteps >= steps:
                for p in self._actor_params():
                    p.requires_grad_(True)
            return True

    return _Freeze()
