"""Baselines on the env: the paper's scripted agents and shared-parameter PPO.

- ``baselines.policies.ScriptedPolicy``: R, PGS, RS, BNPS and AMTDS/ESC as env policies;
  ``python -m baselines.benchmark`` runs them on a map and prints the paper's measures.
- ``baselines.recipes`` / ``baselines.learning``: training recipes, ``train`` and
  ``load_policy``, which turns a saved ``model.zip`` into a policy for ``parallel_env``.
- ``baselines.evaluation``: scores of any policy on D, C, D <= D_req and the reward.
"""

from baselines.learning import LearnedPolicy, load_policy, train
from baselines.recipes import Recipe, default_recipe

__all__ = ["LearnedPolicy", "Recipe", "default_recipe", "load_policy", "train"]
