"""The simulation core: graph, dirt (eq. 1), visit times (eq. 2), batteries (eqs. 3-5), metrics.

Imports numpy and numba only.
"""

from ccpp_env.core.dirt import DirtState, arrive_dirt, init_dirt, sample_gap, vacuum
from ccpp_env.core.graph import Graph, build_graph, distance
from ccpp_env.core.metrics import Metrics, accumulate_metrics, close_window, init_metrics
from ccpp_env.core.visit_order import VisitOrder, init_visit_order, record_visit
from ccpp_env.core.world import Act, Battery, World, init_world, step_world

__all__ = [
    "Act",
    "Battery",
    "DirtState",
    "Graph",
    "Metrics",
    "VisitOrder",
    "World",
    "accumulate_metrics",
    "arrive_dirt",
    "build_graph",
    "close_window",
    "distance",
    "init_dirt",
    "init_metrics",
    "init_visit_order",
    "init_world",
    "record_visit",
    "sample_gap",
    "step_world",
    "vacuum",
]
