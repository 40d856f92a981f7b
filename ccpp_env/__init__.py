"""ccpp-env: the continuous cooperative patrolling problem as a fast simulator and RL env.

Reproduces Wu, Sugiyama & Sugawara, "Strategies for Energy-Efficient Multi-Agent Continuous
Patrolling Tasks" (2019). ``run_trial`` runs the paper's scripted agents; ``get_map`` returns
its maps (a)-(d); ``energy_lower_bound`` the least energy that can keep a map within D_req
(``docs/bounds.md``); ``parallel_env`` (and ``env``, ``raw_env``) the PettingZoo environment
``ccpp_v0``, registered as ``ccpp/CCPP-v0`` in PettingZoo's registries; ``tasks`` the named,
versioned configurations (``parallel_env(task="tiny-v0")``, ``tasks.run_task``), each
registered as ``ccpp/<task>`` too.

Every name loads on first use: ``import ccpp_env`` imports neither numba nor PettingZoo, and
``run_trial`` loads no PettingZoo or Gymnasium. The env and the tasks enter PettingZoo's
registries when PettingZoo is imported (at once if it is imported already).
"""

from __future__ import annotations

import importlib.abc
import importlib.util
import sys
from types import ModuleType
from typing import TYPE_CHECKING, Any

from ccpp_env.extras import lazy_attributes

if TYPE_CHECKING:
    from ccpp_env import tasks
    from ccpp_env.bounds import EnergyBound, energy_lower_bound
    from ccpp_env.ccpp_v0 import env, parallel_env, raw_env
    from ccpp_env.config import PAPER_STRATEGIES, REGIMES, STRATEGIES, ModelConfig
    from ccpp_env.envs.config import EnvConfig
    from ccpp_env.maps import MAP_NAMES, GridMap, MapSpec, get_map, parse_map
    from ccpp_env.trial import TrialResult, run_trial

__version__ = "0.1.0"

_SOURCES = {
    "EnergyBound": "ccpp_env.bounds",
    "EnvConfig": "ccpp_env.envs.config",
    "GridMap": "ccpp_env.maps",
    "MAP_NAMES": "ccpp_env.maps",
    "MapSpec": "ccpp_env.maps",
    "ModelConfig": "ccpp_env.config",
    "PAPER_STRATEGIES": "ccpp_env.config",
    "REGIMES": "ccpp_env.config",
    "STRATEGIES": "ccpp_env.config",
    "TrialResult": "ccpp_env.trial",
    "energy_lower_bound": "ccpp_env.bounds",
    "env": "ccpp_env.ccpp_v0",
    "get_map": "ccpp_env.maps",
    "parallel_env": "ccpp_env.ccpp_v0",
    "parse_map": "ccpp_env.maps",
    "raw_env": "ccpp_env.ccpp_v0",
    "run_trial": "ccpp_env.trial",
    "tasks": "ccpp_env.tasks",
}
__getattr__, __dir__ = lazy_attributes(__name__, _SOURCES)

__all__ = [
    "MAP_NAMES",
    "PAPER_STRATEGIES",
    "REGIMES",
    "STRATEGIES",
    "EnergyBound",
    "EnvConfig",
    "GridMap",
    "MapSpec",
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

    Each named task is there as ``ccpp/<task>`` too (``ccpp_env.tasks.register_in_pettingzoo``).
    """
    import pettingzoo

    register = getattr(pettingzoo, "register", None)
    if register is None:  # PettingZoo 1.24-1.26: build the env with parallel_env() / env()
        return
    register("parallel", "ccpp/CCPP-v0", entry_point="ccpp_env.ccpp_v0:parallel_env")
    register("aec", "ccpp/CCPP-v0", entry_point="ccpp_env.ccpp_v0:env")
    from ccpp_env.tasks import register_in_pettingzoo

    register_in_pettingzoo()


class _RegisterWhenImported(importlib.abc.MetaPathFinder):
    """Run ``_register`` right after PettingZoo's package has been executed (once)."""

    def find_spec(self, fullname: str, path: Any = None, target: Any = None) -> Any:
        if fullname != "pettingzoo":
            return None
        sys.meta_path.remove(self)  # the finders after it find the package
        spec = importlib.util.find_spec(fullname)
        loader = spec.loader if spec is not None else None
        if loader is None or not hasattr(loader, "exec_module"):
            return spec
        execute = loader.exec_module

        def exec_module(module: ModuleType) -> None:
            execute(module)
            _register()

        loader.exec_module = exec_module  # type: ignore[method-assign]  # this spec's loader only
        return spec


if "pettingzoo" in sys.modules:
    _register()
else:
    sys.meta_path.insert(0, _RegisterWhenImported())
