"""ccpp-env: the continuous cooperative patrolling problem as a fast simulator and RL env.

Reproduces Wu, Sugiyama & Sugawara, "Strategies for Energy-Efficient Multi-Agent Continuous
Patrolling Tasks" (2019). ``run_trial`` runs the paper's scripted agents; ``get_map`` returns
its maps (a)-(d).
"""

from ccpp_env.config import REGIMES, STRATEGIES, ModelConfig
from ccpp_env.maps import MAP_NAMES, GridMap, get_map, parse_map
from ccpp_env.trial import TrialResult, run_trial

__version__ = "0.1.0"

__all__ = [
    "MAP_NAMES",
    "REGIMES",
    "STRATEGIES",
    "GridMap",
    "ModelConfig",
    "TrialResult",
    "__version__",
    "get_map",
    "parse_map",
    "run_trial",
]
