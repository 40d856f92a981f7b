"""The tick loop (``advance``) and ``Simulation``, a seeded run of the scripted agents."""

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
def advance(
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
    choices: np.ndarray,
    presets: np.ndarray,
    planned: np.ndarray,
    kinds: np.ndarray,
    nodes: np.ndarray,
    tick_open: np.ndarray,
    gains: np.ndarray,
    d_req: float,
    max_ticks: int,
    one_at_a_time: bool,
) -> tuple[int, int]:
    """Play ticks until an agent awaits a choice or ``max_ticks`` ticks are complete.

    A tick whose planning waits for choices stays open (``tick_open[0]``): the next call
    plans the awaiting agents with ``choices`` and completes it. ``gains`` (n, 3) adds up,
    per agent, the dirt vacuumed, the energy used and the excess max(0, D_t / D_req - 1).

    Returns:
        (ticks completed, agents awaiting a choice).
    """
    graph, rows, world, dirt = borrow(graph), borrow(rows), borrow(world), borrow(dirt)
    order, fleet, metrics = borrow(order), borrow(fleet), borrow(metrics)
    played = 0
    while True:
        t = world.clock[0] + 1
        if not tick_open[0]:
            if played >= max_ticks:
                return played, 0
            arrive_dirt(dirt, t, rng)
            planned[:] = False
            tick_open[0] = True
        waiting = plan_fleet(
            t, graph, rows, world, order, fleet, params, rng, kinds, nodes, choices, planned,
            presets, one_at_a_time,
        )  # fmt: skip
        if waiting > 0:
            return played, waiting
        energy = step_world(world, dirt, order, battery, kinds, nodes, t)
        record_tick(fleet, world, params)
        accumulate_metrics(metrics, dirt.counters[REMAINING], energy)
        excess = max(0.0, dirt.counters[REMAINING] / d_req - 1.0) if d_req > 0.0 else 0.0
        for i in range(world.agents.shape[0]):
            gains[i, 0] += world.agents[i].vacuumed
            gains[i, 1] += world.agents[i].energy
            gains[i, 2] += excess
        tick_open[0] = False
        played += 1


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
        """Advance ``n_ticks`` ticks (the scripted agents never wait for a choice)."""
        n = self.config.n_agents
        advance(
            self.graph, self.rows, self.world, self.dirt, self.order, self.fleet, self.params,
            self.battery, self.metrics, self.rng, np.full(n, -1), np.full(n, -1),
            np.zeros(n, dtype=np.bool_), np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64),
            np.zeros(1, dtype=np.bool_), np.zeros((n, 3)), 0.0, n_ticks, False,
        )  # fmt: skip

    def close(self) -> None:
        """Close a partly filled last window (eq. 7 divides by its own length)."""
        close_window(self.metrics)
