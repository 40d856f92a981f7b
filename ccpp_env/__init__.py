"""ccpp-env: the continuous cooperative patrolling problem as a fast simulator and RL env.

Reproduces Wu, Sugiyama & Sugawara, "Strategies for Energy-Efficient Multi-Agent Continuous
Patrolling Tasks" (2019). ``run_trial`` runs the paper's scripted agents; ``get_map`` returns
its maps (a)-(d); ``energy_lower_bound`` the least energy that can keep a map within D_req
(``docs/bounds.md``); ``parallel_env`` (and ``env``, ``raw_env``) the PettingZoo environment
``ccpp_v0``, registered as ``ccpp/CCPP-v0`` in PettingZoo's registries; ``tasks`` the named,
versioned configurations (``parallel_env(task="tiny-v0")``, ``tasks.run_task``), each
registered as ``ccpp/<task>`` too.
"""

from ccpp_env import tasks
from ccpp_env.bounds import EnergyBound, energy_lower_bound
from ccpp_env.config import PAPER_STRATEGIES, REGIMES, STRATEGIES, ModelConfig
from ccpp_env.envs import EnvConfig, env, parallel_env, raw_env
from ccpp_env.maps import MAP_NAMES, GridMap, get_map, parse_map
from ccpp_env.trial import TrialResult, run_trial

__version__ = "0.1.0"

__all__ = [
    "MAP_NAMES",
    "PAPER_STRATEGIES",
    "REGIMES",
    "STRATEGIES",
    "EnergyBound",
    "EnvConfig",
    "GridMap",
    "ModelConfig",
    "TrialResult",
    "__version__",
    "energy_lower_bound",
    "env",
    "get_map",
    "parallel_env",
    "parse_map",
    "raw_env",
    "run_trial",
    "tasks",
]


def _register() -> None:
    """Register the env in PettingZoo's registries, which exist from PettingZoo 1.27 on.

    Each named task is there as ``ccpp/<task>`` too: ``ccpp_env.tasks.register_task`` puts
    it in the registries when it registers it.
    """
    import pettingzoo

    register = getattr(pettingzoo, "register", None)
    if register is None:  # PettingZoo 1.24-1.26: build the env with parallel_env() / env()
        return
    register("parallel", "ccpp/CCPP-v0", entry_point="ccpp_env.envs:parallel_env")
    register("aec", "ccpp/CCPP-v0", entry_point="ccpp_env.envs:env")


_register()
