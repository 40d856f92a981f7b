"""The scripted fleet in the simulation core: one jitted loop over ticks."""

from __future__ import annotations

import numpy as np

from ccpp_env.config import ModelConfig
from ccpp_env.core.dirt import REMAINING, DirtState, arrive_dirt, init_dirt
from ccpp_env.core.graph import Graph, build_graph
from ccpp_env.core.jit import borrow, kernel
from ccpp_env.core.metrics import Metrics, accumulate_metrics, close_window, init_metrics
from ccpp_env.core.visit_order import VisitOrder, init_visit_order
from ccpp_env.core.world import Battery, World, init_world, step_world
from ccpp_env.maps import GridMap
from ccpp_env.planning.controller import plan_fleet, record_tick
from ccpp_env.planning.fleet import Fleet, PlanParams, init_fleet
from ccpp_env.planning.neighbourhood import ClassRows, build_class_rows


@kernel
def run_ticks(
    graph: Graph,
    rows: ClassRows,
    world: World,
    dirt: DirtState,
    order: VisitOrder,
    fleet: Fleet,
    params: PlanParams,
    battery: Battery,
    metrics: Metrics,
    rng: np.random.Generator,
    n_ticks: int,
) -> None:
    """Play ``n_ticks`` ticks: dirt arrives, all agents plan, the world steps, metrics add up."""
    graph, rows, world, dirt = borrow(graph), borrow(rows), borrow(world), borrow(dirt)
    order, fleet, metrics = borrow(order), borrow(fleet), borrow(metrics)
    n = world.agents.shape[0]
    kinds = np.empty(n, dtype=np.int64)
    nodes = np.empty(n, dtype=np.int64)
    choices = np.full(n, -1, dtype=np.int64)  # the scripted agents decide themselves
    planned = np.zeros(n, dtype=np.bool_)
    presets = np.full(n, -1, dtype=np.int64)
    for _ in range(n_ticks):
        t = world.clock[0] + 1
        arrive_dirt(dirt, t, rng)
        planned[:] = False
        plan_fleet(
            t, graph, rows, world, order, fleet, params, rng, kinds, nodes, choices, planned,
            presets, False,
        )  # fmt: skip
        energy = step_world(world, dirt, order, battery, kinds, nodes, t)
        record_tick(fleet, world, params)
        accumulate_metrics(metrics, dirt.counters[REMAINING], energy)


def initial_batteries(config: ModelConfig) -> np.ndarray:
    """b^i(0): all full, or staggered as B_max (n - i) / n [recon]."""
    n = config.n_agents
    if config.initial_battery == "full":
        return np.full(n, config.b_max)
    return config.b_max * (n - np.arange(n)) / n


class Simulation:
    """A seeded run of the paper's scripted agents on one map.

    Args:
        grid_map: the map.
        config: the model parameters.
        seed: seed of the run's only random generator.
        capacity: number of D/C windows kept (older ones are overwritten).

    Raises:
        ValueError: if the regime saves energy and neither the map nor the config has D_req.
    """

    def __init__(self, grid_map: GridMap, config: ModelConfig, seed: int, capacity: int) -> None:
        d_req = config.d_req if config.d_req is not None else grid_map.d_req
        if config.saves_energy and d_req is None:
            raise ValueError(
                f"regime={config.regime!r} needs a requirement: pass d_req=... (map "
                f"{grid_map.name!r} has none)"
            )
        self.config = config
        self.d_req = d_req
        self.rng = np.random.default_rng(seed)
        self.graph = build_graph(grid_map.floor, grid_map.p_grid, grid_map.base)
        self.rows = build_class_rows(self.graph)
        m = self.graph.p.shape[0]
        self.params = config.plan_params(d_req)
        self.battery = Battery(float(config.b_max), float(config.b_cons), float(config.k_charge))
        self.world = init_world(config.n_agents, m, self.graph.base, initial_batteries(config))
        self.dirt = init_dirt(self.graph.p, self.rng)
        self.order = init_visit_order(self.graph.p)
        self.fleet = init_fleet(config.n_agents, self.graph.base, self.params, config.q_init)
        self.metrics = init_metrics(config.window, capacity)

    @property
    def t(self) -> int:
        """The last completed tick."""
        return int(self.world.clock[0])

    def run(self, n_ticks: int) -> None:
        """Advance ``n_ticks`` ticks."""
        run_ticks(
            self.graph, self.rows, self.world, self.dirt, self.order, self.fleet, self.params,
            self.battery, self.metrics, self.rng, n_ticks,
        )  # fmt: skip

    def close(self) -> None:
        """Close a partly filled last window (eq. 7 divides by its own length)."""
        close_window(self.metrics)
