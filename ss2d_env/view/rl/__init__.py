"""RL pieces of the view-policy training scripts, one concern per module (as SB3's ``common/``).

``normalize`` (observation normaliser as JSON), ``save_util`` (atomic model saves), ``callbacks``
(fixed-seed evaluation, best-model save, actor freeze), ``runs`` (run folders, env arguments,
train-evaluate-save), ``wrappers`` (flattened actions for DQN), ``imitation`` (behaviour cloning,
DAgger), ``team_vec_env`` (a team as an SB3 VecEnv; imports SB3, so not re-exported here).
Importing this package loads neither SB3 nor torch.
"""

from .callbacks import SaveNormalizerOnBest, actor_freeze_callback, fixed_seed_eval_callback
from .imitation import behaviour_clone, clone_actions, dagger, teacher_rollouts
from .normalize import ObsNormalizer, normalizer_path, save_normalizer
from .runs import env_kwargs, learn_and_save, new_run_dir
from .save_util import save_model
from .wrappers import FlatViewNeck

__all__ = ["ObsNormalizer", "save_normalizer", "save_model", "normalizer_path", "env_kwargs", "SaveNormalizerOnBest",
           "fixed_seed_eval_callback", "new_run_dir", "learn_and_save", "FlatViewNeck", "teacher_rollouts",
           "behaviour_clone", "clone_actions", "dagger", "actor_freeze_callback"]
