"""The episode type: ``Static`` (what a map and a config fix) and ``Episode`` (a reset's state).

``ccpp_env.simulation`` builds them (``build_static``, ``new_episode``) and plays them
(``advance``); the planners take them whole.
"""

from __future__ import annotations

from typing import NamedTuple

from ccpp_env.core.dirt import DirtState
from ccpp_env.core.graph import Graph
from ccpp_env.core.metrics import Metrics
from ccpp_env.core.visit_order import VisitOrder
from ccpp_env.core.world import World
from ccpp_env.planning.fleet import CheckLog, Control, Fleet, PlanParams
from ccpp_env.planning.neighbourhood import ClassRows
from ccpp_env.planning.presence import Events
from ccpp_env.planning.rates import Rates
from ccpp_env.planning.tours import Crews, Routes


class Static(NamedTuple):
    """The constants of an episode: one map, one config, one controller.

    Attributes:
        graph: the graph and its P_v.
        rows: the graph's nodes by dirt class and row (BNPS; one class when P is unknown).
        params: the planners' parameters (their ``controller`` says who decides).
        routes: the centralised planner's walks and slots (empty for other controllers).
        events: the robots' failures and repairs (none in the paper's setting).
    """

    graph: Graph
    rows: ClassRows
    params: PlanParams
    routes: Routes
    events: Events


class Episode(NamedTuple):
    """Everything a reset creates: the state of one running episode.

    Attributes:
        world: positions, batteries, visit times.
        dirt: the dirt on every node and its counters.
        order: the nodes by visit time, per dirt class (PGS).
        fleet: the planners' memory.
        metrics: D and C per window (eqs. 7-8).
        control: the step's inputs (choices) and outputs (planned actions, gains).
        checks: the energy-saving tests, when a caller asked to keep them.
        crews: the centralised planner's slots and roles (empty for other controllers).
        rates: the P_v the planners read: the map's, or the fleet's estimate (``known_p``).
    """

    world: World
    dirt: DirtState
    order: VisitOrder
    fleet: Fleet
    metrics: Metrics
    control: Control
    checks: CheckLog
    crews: Crews
    rates: Rates
