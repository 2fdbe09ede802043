"""Imitation of a baseline view policy: behaviour cloning and DAgger (a PPO warm start)."""

from __future__ import annotations

import numpy as np

__all__ = ['teacher_rollouts', 'behaviour_clone', 'clone_actions', 'dagger']


def teacher_rollouts(kw: dict, teacher: str, cycles: int, seed: int, agent: int = 9, *, learner=None,
                     vec_normalize=None) -> tuple[np.ndarray, np.ndarray]:
    """Raw observations and the ``MultiDiscrete([3, N])`` actions a baseline policy takes in them.

    The teacher's neck angle is snapped to the nearest of the env's N neck bins (its scripted
    neck, NaN, to the middle bin). Episodes of ``kw``'s length, seeded from ``seed``. With
    ``learner`` (an SB3 model; ``vec_normalize`` for its inputs) the learner acts and the teacher
    only labels: the states are the learner's own (DAgger).
    """
    import gymnasium as gym

    from ...envs.common import neck_targets
    from ..policies import make_policy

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
