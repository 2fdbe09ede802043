"""SB3 callbacks of the view-policy training scripts (imported lazily: SB3 is an extra)."""

from __future__ import annotations

from pathlib import Path

from .normalize import normalizer_path, save_normalizer
from .save_util import save_model

__all__ = ['SaveNormalizerOnBest', 'fixed_seed_eval_callback', 'actor_freeze_callback']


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
