"""The episode type: ``Static`` (what a map and a config fix) and ``Episode`` (a reset's state).

``ccpp_env.simulation`` builds them (``build_static``, ``new_episode``) and plays them
(``advance``); the planners take them whole. Each holds one part that belongs to the
controller (``controller``): its constants in ``Static``, its state in ``Episode``, each a
NamedTuple of the controller's own class (``ccpp_env.controllers``).
"""

from __future__ import annotations

from typing import Any, NamedTuple

from ccpp_env.core.dirt import DirtState
from ccpp_env.core.graph import Graph
from ccpp_env.core.metrics import Metrics
from ccpp_env.core.visit_order import VisitOrder
from ccpp_env.core.world import World
from ccpp_env.planning.fleet import CheckLog, Control, Fleet, PlanParams
from ccpp_env.planning.presence import Events
from ccpp_env.planning.rates import Rates


class Static(NamedTuple):
    """The constants of an episode: one map, one config, one controller.

    Attributes:
        graph: the graph and its P_v.
        params: the planners' parameters (``controller``: the scripted agents' code).
        events: the robots' failures and repairs (none in the paper's setting).
        controller: the controller's constants; their class says which controller plans.
    """

    graph: Graph
    params: PlanParams
    events: Events
    controller: Any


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
        rates: the P_v the planners read: the map's, or the fleet's estimate (``known_p``).
        controller: the controller's state.
    """

    world: World
    dirt: DirtState
    order: VisitOrder
    fleet: Fleet
    metrics: Metrics
    control: Control
    checks: CheckLog
    rates: Rates
    controller: Any
