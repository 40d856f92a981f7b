"""K copies of the env stepped by one compiled call: the vector env's fast path.

A compiled call pays a fixed price to take in its arguments (about 20 us for the few dozen
state arrays of one copy, measured on map b), more than the tick itself costs for 20 robots.
``DriverBatch`` keeps the state of every copy in numba typed lists, so one call steps all K
copies and pays that price once. The copies' own drivers and observers hold the same arrays,
so each ``CCPPEnv`` stays exactly as a plain ``step`` would leave it (its observation arrays
included); only the env-level bookkeeping (steps, rewards, infos) is left to the caller.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from numba.typed import List

from ccpp_env.core.dirt import DirtState
from ccpp_env.core.graph import Graph
from ccpp_env.core.jit import kernel
from ccpp_env.core.metrics import Metrics
from ccpp_env.core.visit_order import VisitOrder
from ccpp_env.core.world import Battery, World
from ccpp_env.envs.drivers import Driver, MoveDriver, Observer, StrategyDriver
from ccpp_env.envs.moves import play_moves_and_observe
from ccpp_env.envs.observations import CoarseMap, ObsParams
from ccpp_env.envs.strategy import observe_fleet
from ccpp_env.planning.fleet import Fleet, PlanParams
from ccpp_env.planning.neighbourhood import ClassRows, build_class_rows
from ccpp_env.simulation import advance


class MoveCopy(NamedTuple):
    """The state of one copy in move mode, as ``play_moves_and_observe`` takes it."""

    world: World
    dirt: DirtState
    order: VisitOrder
    metrics: Metrics
    pilots: np.ndarray
    recent: np.ndarray
    recent_count: np.ndarray
    rng: np.random.Generator
    coarse_map: CoarseMap
    observations: np.ndarray
    masks: np.ndarray


class StrategyCopy(NamedTuple):
    """The state of one copy in strategy mode, as ``StrategyDriver.step`` uses it."""

    world: World
    dirt: DirtState
    order: VisitOrder
    fleet: Fleet
    metrics: Metrics
    rng: np.random.Generator
    choices: np.ndarray
    presets: np.ndarray
    planned: np.ndarray
    kinds: np.ndarray
    nodes: np.ndarray
    tick_open: np.ndarray
    coarse_map: CoarseMap
    obs_rng: np.random.Generator
    observations: np.ndarray
    masks: np.ndarray


class Shared(NamedTuple):
    """What every copy of a batch shares (one map, one config)."""

    graph: Graph
    rows: ClassRows
    params: PlanParams
    battery: Battery
    obs_params: ObsParams
    d_req: float
    one_at_a_time: bool


@kernel
def play_moves_batch(
    shared: Sequence[Shared],
    copies: Sequence[MoveCopy],
    actions: np.ndarray,
    gains: np.ndarray,
) -> None:
    """``play_moves_and_observe`` on every copy k: ``actions[k]`` (n,), ``gains[k]`` (n, 3).

    ``shared`` is a typed list holding one ``Shared``: numba types a list by a tag, a
    namedtuple of arrays by walking it in Python at every call.
    """
    graph, _, _, battery, obs_params, d_req, _ = shared[0]
    for k in range(len(copies)):
        c = copies[k]
        play_moves_and_observe(
            graph, c.world, c.dirt, c.order, battery, c.metrics, c.pilots, c.recent,
            c.recent_count, actions[k], c.rng, obs_params, c.coarse_map, c.observations,
            c.masks, gains[k], d_req,
        )  # fmt: skip


@kernel
def advance_batch(
    shared: Sequence[Shared],
    copies: Sequence[StrategyCopy],
    actions: np.ndarray,
    max_ticks: np.ndarray,
    gains: np.ndarray,
    played: np.ndarray,
) -> None:
    """``StrategyDriver.step`` on every copy k, each playing at most ``max_ticks[k]`` ticks."""
    graph, rows, params, battery, obs_params, d_req, one_at_a_time = shared[0]
    for k in range(len(copies)):
        c = copies[k]
        planners = c.fleet.planners
        for i in range(planners.shape[0]):
            c.choices[i] = actions[k, i] if planners[i].awaiting else -1
        gains[k] = 0.0
        played[k] = advance(
            graph, rows, c.world, c.dirt, c.order, c.fleet, params, battery, c.metrics, c.rng,
            c.choices, c.presets, c.planned, c.kinds, c.nodes, c.tick_open, gains[k], d_req,
            max_ticks[k], one_at_a_time,
        )[0]  # fmt: skip
        observe_fleet(
            graph, c.world, c.fleet, obs_params, c.coarse_map, c.obs_rng, c.observations,
            c.masks,
        )  # fmt: skip


def _move_copy(driver: MoveDriver, observer: Observer) -> MoveCopy:
    return MoveCopy(
        driver.world, driver.dirt, driver.order, driver.metrics, driver.pilots, driver.recent,
        driver.recent_count, driver.rng, observer.coarse_map, observer.observations,
        observer.masks,
    )  # fmt: skip


def _strategy_copy(driver: StrategyDriver, observer: Observer) -> StrategyCopy:
    return StrategyCopy(
        driver.world, driver.dirt, driver.order, driver.fleet, driver.metrics, driver.rng,
        driver.choices, driver.presets, driver.planned, driver.kinds, driver.nodes,
        driver.tick_open, observer.coarse_map, observer.rng, observer.observations,
        observer.masks,
    )  # fmt: skip


class DriverBatch:
    """The running episodes of K drivers of one mode, stepped together.

    Args:
        drivers: the K drivers (all ``MoveDriver`` or all ``StrategyDriver``, on one graph
            with one config).
        observers: their observers.

    Call ``refresh(k, observer)`` after copy k starts a new episode (its driver and observer
    then hold new arrays).
    """

    def __init__(self, drivers: Sequence[Driver], observers: Sequence[Observer]) -> None:
        first = drivers[0]
        self.drivers = list(drivers)
        self.observers = list(observers)
        self.moves = isinstance(first, MoveDriver)
        if any(type(driver) is not type(first) for driver in drivers):
            raise ValueError("drivers must all be of one action mode")
        self._copy_of: Any = _move_copy
        if not self.moves:
            self._copy_of = _strategy_copy
        self._copies = List([self._copy_of(d, o) for d, o in zip(drivers, observers, strict=True)])
        strategic = first if isinstance(first, StrategyDriver) else None
        rows = strategic.rows if strategic else build_class_rows(first.graph)
        params = strategic.params if strategic else first.config.plan_params(None)
        self._shared = List([Shared(
            first.graph, rows, params, first.battery, observers[0].params,
            float(first.d_req or 0.0), bool(strategic and strategic.one_at_a_time),
        )])  # fmt: skip
        n = first.config.n_agents
        self._gains = np.zeros((len(drivers), n, 3))
        self._played = np.zeros(len(drivers), dtype=np.int64)

    def refresh(self, k: int, observer: Observer) -> None:
        """Take in copy k's new episode."""
        self.observers[k] = observer
        self._copies[k] = self._copy_of(self.drivers[k], observer)

    def step(self, actions: np.ndarray, max_ticks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Step every copy: ``actions`` (K, n) in range, ``max_ticks`` (K,) ticks allowed.

        Returns:
            (gains (K, n, 3), ticks played (K,)), arrays reused by the next call.
        """
        if self.moves:
            play_moves_batch(self._shared, self._copies, actions, self._gains)
            self._played[:] = 1
        else:
            advance_batch(self._shared, self._copies, actions, max_ticks, self._gains, self._played)
        return self._gains, self._played

    def observations(self) -> np.ndarray:
        """(K * n, k) float32, a fresh copy of every copy's observations."""
        return np.concatenate([o.observations for o in self.observers])

    def masks(self) -> np.ndarray:
        """(K * n, n_actions) bool, every copy's action masks."""
        return np.concatenate([o.masks for o in self.observers]).astype(bool)
