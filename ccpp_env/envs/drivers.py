"""The two ways of driving the fleet behind the env: one move per tick, or strategy decisions.

A driver owns the dynamic state of an episode (world, dirt, visit order, metrics) and turns
the policy's actions into ticks. ``step`` returns, per agent, the dirt vacuumed, the energy
used and the summed excess max(0, D_t / D_req - 1) over the ticks it played.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ccpp_env.config import ModelConfig
from ccpp_env.core.dirt import init_dirt
from ccpp_env.core.graph import Graph
from ccpp_env.core.metrics import init_metrics
from ccpp_env.core.visit_order import init_visit_order
from ccpp_env.core.world import Battery, init_world
from ccpp_env.envs.moves import CHARGING as PILOT_CHARGING
from ccpp_env.envs.moves import (
    HOMING,
    N_ACTIONS,
    fill_action_masks,
    init_pilots,
    play_moves_and_observe,
)
from ccpp_env.envs.observations import CoarseMap, ObsParams, observe
from ccpp_env.envs.strategy import N_CHOICES, observe_fleet
from ccpp_env.planning.fleet import (
    EXTERNAL,
    HOME_BATTERY,
    TRAVEL,
    init_fleet,
)
from ccpp_env.planning.neighbourhood import build_class_rows
from ccpp_env.simulation import advance, initial_batteries


class Observer(NamedTuple):
    """Where and how a driver writes the observations of the robots.

    Attributes:
        params: the scalars of the observation.
        coarse_map: the running sums of the coarse EL map.
        rng: the generator of the sample of eq. (9) in strategy mode (not the simulation's,
            so that watching never changes the run); move mode uses the simulation's.
        observations: (n, k) float32, written in place.
        masks: (n, n_actions) int8, written in place.
    """

    params: ObsParams
    coarse_map: CoarseMap
    rng: np.random.Generator
    observations: np.ndarray
    masks: np.ndarray


class Driver:
    """Common state of both drivers.

    Args:
        graph: the graph.
        config: the model parameters.
        d_req: the requirement in force (0 for none).
        max_cycles: ticks per episode (sizes the ring of D/C windows).
    """

    n_actions = N_ACTIONS

    def __init__(self, graph: Graph, config: ModelConfig, d_req: float, max_cycles: int) -> None:
        self.graph, self.config, self.d_req = graph, config, d_req
        self.battery = Battery(float(config.b_max), float(config.b_cons), float(config.k_charge))
        self.capacity = math.ceil(max_cycles / config.window) + 1

    def reset(self, rng: np.random.Generator) -> None:
        """Tick 0 of a new episode."""
        cfg, m = self.config, self.graph.p.shape[0]
        self.rng = rng
        self.world = init_world(cfg.n_agents, m, self.graph.base, initial_batteries(cfg))
        self.dirt = init_dirt(self.graph.p, rng)
        self.order = init_visit_order(self.graph.p)
        self.metrics = init_metrics(cfg.window, self.capacity)

    @property
    def tick(self) -> int:
        """Ticks completed in this episode."""
        return int(self.world.clock[0])


class MoveDriver(Driver):
    """``action_mode="move"``: ``ccpp_env.envs.moves``."""

    def reset(self, rng: np.random.Generator) -> None:
        """Tick 0, every robot free."""
        super().reset(rng)
        n, t_l = self.config.n_agents, self.config.t_l
        self.pilots = init_pilots(n)
        self.recent = np.zeros((n, t_l), dtype=np.int64)
        self.recent_count = np.zeros(n, dtype=np.int64)

    def step(self, actions: np.ndarray, max_ticks: int, obs: Observer) -> tuple[np.ndarray, int]:
        """One tick, then the new observations; returns (gains, ticks played)."""
        gains = np.empty((self.config.n_agents, 3))
        play_moves_and_observe(
            self.graph, self.world, self.dirt, self.order, self.battery, self.metrics,
            self.pilots, self.recent, self.recent_count, actions, self.rng, obs.params,
            obs.coarse_map, obs.observations, obs.masks, gains, self.d_req,
        )  # fmt: skip
        return gains, 1

    def observe(self, obs: Observer) -> None:
        """Observations and masks of the current state."""
        modes = self.pilots["mode"]
        observe(
            self.graph, self.world, modes == PILOT_CHARGING, modes == HOMING, self.recent,
            self.recent_count, obs.params, obs.coarse_map, self.rng, obs.observations,
        )  # fmt: skip
        fill_action_masks(self.graph, self.world, self.pilots, self.battery, obs.masks)

    def forced(self) -> np.ndarray:
        """Whether the env took each robot home this tick."""
        return self.pilots["forced"].copy()


class StrategyDriver(Driver):
    """``action_mode="strategy"``: ``ccpp_env.envs.strategy``."""

    n_actions = N_CHOICES
    #: Ask one robot per step, in the scripted agents' order (see ``plan_fleet``).
    one_at_a_time = False

    def __init__(self, graph: Graph, config: ModelConfig, d_req: float, max_cycles: int) -> None:
        super().__init__(graph, config, d_req, max_cycles)
        self.rows = build_class_rows(graph)
        self.params = config.plan_params(d_req or None)._replace(
            controller=EXTERNAL, use_return=True, use_wait=False, dock=False
        )

    def reset(self, rng: np.random.Generator) -> None:
        """Tick 0; plays on to the first decisions (every robot decides at tick 1)."""
        super().reset(rng)
        n = self.config.n_agents
        self.fleet = init_fleet(n, self.graph.base, self.params)
        self.choices = np.full(n, -1, dtype=np.int64)
        self.presets = np.full(n, -1, dtype=np.int64)
        self.planned = np.zeros(n, dtype=np.bool_)
        self.kinds = np.zeros(n, dtype=np.int64)
        self.nodes = np.zeros(n, dtype=np.int64)
        self.tick_open = np.zeros(1, dtype=np.bool_)
        self.choices[:] = -1
        advance(
            self.graph, self.rows, self.world, self.dirt, self.order, self.fleet, self.params,
            self.battery, self.metrics, self.rng, self.choices, self.presets, self.planned,
            self.kinds, self.nodes, self.tick_open, np.zeros((n, 3)), 0.0, 1, self.one_at_a_time,
        )  # fmt: skip

    def step(self, actions: np.ndarray, max_ticks: int, obs: Observer) -> tuple[np.ndarray, int]:
        """Give the awaiting robots their choices, play to the next decision, observe."""
        awaiting = self.fleet.planners["awaiting"]
        self.choices[:] = np.where(awaiting, actions, -1)
        gains = np.zeros((self.config.n_agents, 3))
        played, _ = advance(
            self.graph, self.rows, self.world, self.dirt, self.order, self.fleet, self.params,
            self.battery, self.metrics, self.rng, self.choices, self.presets, self.planned,
            self.kinds, self.nodes, self.tick_open, gains, float(self.d_req or 0.0), max_ticks,
            self.one_at_a_time,
        )  # fmt: skip
        self.observe(obs)
        return gains, played

    def observe(self, obs: Observer) -> None:
        """Observations and masks of the current state."""
        observe_fleet(
            self.graph, self.world, self.fleet, obs.params, obs.coarse_map, obs.rng,
            obs.observations, obs.masks,
        )  # fmt: skip

    def preset_target(self, i: int, target: int) -> None:
        """Hand robot i's next strategy choice a target already chosen with that strategy.

        For scripted policies that, like the paper's agent, choose the target before testing
        Wait on it (U_f needs it): going there then spends no second choice.
        """
        self.presets[i] = target

    def forced(self) -> np.ndarray:
        """Whether a robot is on a trip home forced by the battery check."""
        planners = self.fleet.planners
        return (planners["mode"] == TRAVEL) & (planners["trip_kind"] == HOME_BATTERY)
