"""Where and how wide to look: view policies, their RL training pieces, evaluation and goals.

``policies`` (one interface: fixed widths, round robin, random, HELIOS, wide_scan, trained SB3
policies), ``rl/`` (split by concern as SB3's ``common/``), ``evaluate`` (estimation error per
policy), ``goals`` (goals of a belief team per policy). May import ``core``, ``envs``, ``io``,
``estimators`` and ``study``; nothing imports ``view`` but the CLI and experiments.
"""

from .policies import POLICIES, ViewPolicy, make_policy

__all__ = ["POLICIES", "ViewPolicy", "make_policy"]
