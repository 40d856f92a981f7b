"""The episode's constructors, and ``Simulation``: a seeded run of the scripted agents.

``Static`` holds what one map and one config fix (shared by every copy of a batch),
``Episode`` everything a reset creates (``ccpp_env.planning.episode``). ``build_static`` and
``new_episode`` are the one pair of constructors: ``run_trial`` (through ``Simulation``), the
env and the vector env all build their episodes with them, and every tick of every
controller (``ccpp_env.controllers``) is played by the one tick loop ``advance``
(``ccpp_env.controllers.tick``).
"""

from __future__ import annotations

import warnings

import numpy as np

from ccpp_env.config import ModelConfig
from ccpp_env.controllers.registry import unit_for_mode, unit_named, unit_of
from ccpp_env.controllers.tick import advance
from ccpp_env.core.dirt import init_dirt
from ccpp_env.core.graph import Graph, build_graph, distances_from
from ccpp_env.core.metrics import close_window, init_metrics
from ccpp_env.core.visit_order import init_visit_order
from ccpp_env.core.world import Battery, init_world
from ccpp_env.maps import GridMap, resolve_requirement
from ccpp_env.planning.episode import Episode, Static
from ccpp_env.planning.fleet import init_check_log, init_control, init_fleet
from ccpp_env.planning.presence import Presence, build_events
from ccpp_env.planning.rates import Rates, estimated_rates, known_rates


def build_static(
    graph: Graph,
    config: ModelConfig,
    d_req: float | None,
    *,
    action_mode: str | None = None,
    sequential: bool = False,
) -> Static:
    """The constants of episodes on ``graph`` under ``config``.

    Args:
        graph: the graph.
        config: the model parameters.
        d_req: the requirement in force (None: none; refused here, the one place, for a
            regime or a controller that needs one: ``ModelConfig.needs_requirement``).
        action_mode: the env's action mode, whose controller plays instead of the config's
            strategy (``ccpp_env.controllers.registry.unit_for_mode``).
        sequential: plan robots that await a choice one at a time (see ``plan_fleet``).

    Raises:
        ValueError: for a run that needs a D_req without one, and whatever the controller's
            ``check`` refuses.
    """
    check_sizes(graph, config)
    params = config.plan_params(d_req)._replace(sequential=sequential)
    if action_mode is None:
        unit = unit_named(config.strategy)
    else:  # the caller decides: Return checks asked, no scripted saving
        unit = unit_for_mode(action_mode)
        params = params._replace(controller=int(unit.mode_code), use_return=True, use_wait=False,
                                 dock=False)  # fmt: skip
    needs = config.needs_requirement if action_mode is None else unit.needs_requirement
    if needs and d_req is None:
        what = f"strategy={config.strategy!r}"
        if not unit.needs_requirement:
            what = f"regime={config.regime!r}"
        raise ValueError(
            f"{what} needs a requirement: pass d_req=... (neither the map nor the config has one)"
        )
    unit.check(graph, config, d_req)
    events = build_events(config.failure_schedule, config.failure_rate, config.repair_time,
                          config.join_schedule)  # fmt: skip
    return Static(graph, params, events, controller=unit.build(graph, config, d_req))


#: The most robot-node pairs an episode holds (each robot's visited nodes: 5 bytes a pair).
MAX_ROBOT_NODES = 400_000_000


def check_sizes(graph: Graph, config: ModelConfig) -> None:
    """Refuse a fleet too large for the map's memory, and warn of floor no robot can clean.

    Raises:
        ValueError: if n_agents x nodes exceeds ``MAX_ROBOT_NODES``, or a move costs more than
            a full battery (b_cons > b_max).
    """
    n, m = config.n_agents, graph.p.shape[0]
    if n * m > MAX_ROBOT_NODES:
        raise ValueError(
            f"n_agents={n:,} is not valid on a map of {m:,} nodes: each robot keeps the nodes "
            f"it has visited ({5 * n * m / 2**30:,.1f} GiB for the fleet); at most "
            f"{MAX_ROBOT_NODES // m:,} robots on this map"
        )
    robot_homes(graph, config)  # every home base exists
    battery = robot_batteries(config)
    b_max, b_cons = np.asarray(battery.b_max), np.asarray(battery.b_cons)
    stuck = np.flatnonzero(b_cons > b_max)
    if stuck.size:
        i = int(stuck[0])
        batteries = config.robot_batteries()
        robot_b_max, robot_b_cons, _ = batteries[i]
        of_robot = f" for robot {i}" if len({b[:2] for b in batteries}) > 1 else ""
        raise ValueError(
            f"b_cons={robot_b_cons} is not valid with b_max={robot_b_max}{of_robot}: a single "
            "move would cost more than a full battery, so the robot could never leave the base"
        )
    reach = float((b_max / (2 * b_cons)).max())  # out and back on one charge, the best robot
    to_base = distances_from(graph, graph.base)
    for base in graph.bases[1:]:  # the nearest base's distance
        to_base = np.minimum(to_base, distances_from(graph, int(base)))
    beyond = int(((to_base > reach) & (graph.p > 0)).sum())
    if beyond:
        warnings.warn(
            f"{beyond} dirty nodes lie beyond half a battery's range from the base "
            f"(d(v, base) > b_max / (2 b_cons) = {reach:g}): no robot can clean them and "
            "their dirt counts in D",
            stacklevel=3,
        )


def robot_homes(graph: Graph, config: ModelConfig) -> np.ndarray:
    """(n,) int64 each robot's home base node (``ModelConfig.home_bases``).

    Raises:
        ValueError: for a base number the map does not have.
    """
    n, k = config.n_agents, len(graph.bases)
    rule = config.home_bases
    if rule == "first":
        numbers = np.zeros(n, dtype=np.int64)
    elif rule == "round_robin":
        numbers = np.arange(n, dtype=np.int64) % k
    else:
        numbers = np.asarray(rule, dtype=np.int64)
        if numbers.max() >= k:
            raise ValueError(
                f"home_bases={rule!r} is not valid: the map has {k} base(s), numbered "
                f"0..{k - 1} row-major"
            )
    return np.asarray(graph.bases, dtype=np.int64)[numbers]


def robot_batteries(config: ModelConfig) -> Battery:
    """B^i of every robot as (n,) float64 arrays (a fleet-wide value repeated)."""
    n = config.n_agents
    return Battery(*(
        np.broadcast_to(np.asarray(value, dtype=np.float64), (n,)).copy()
        for value in (config.b_max, config.b_cons, config.k_charge)
    ))  # fmt: skip


def initial_batteries(config: ModelConfig) -> np.ndarray:
    """b^i(0): all full, or staggered as B_max^i (n - i) / n [recon]."""
    n, b_max = config.n_agents, np.asarray(robot_batteries(config).b_max)
    if config.initial_battery == "full":
        return b_max
    return b_max * (n - np.arange(n)) / n


def new_episode(
    static: Static,
    config: ModelConfig,
    rng: np.random.Generator,
    capacity: int,
    check_capacity: int = 0,
) -> Episode:
    """Tick 0: every agent at the base, no dirt, every node last cleaned at tick 0.

    Args:
        static: the episode's constants.
        config: the model parameters (fleet size, batteries, window, Q(s) at the start).
        rng: the episode's random generator (it draws the first dirt gaps).
        capacity: number of D/C windows kept (older ones are overwritten).
        check_capacity: energy-saving tests to keep for diagnostics (0: none).
    """
    graph, n = static.graph, config.n_agents
    m, homes = graph.p.shape[0], robot_homes(graph, config)
    world = init_world(n, m, homes, initial_batteries(config), robot_batteries(config))
    for robot, tick in config.join_schedule:  # absent until it joins, at its home
        world.agents[robot]["status"] = Presence.ABSENT
        world.agents[robot]["resume_at"] = tick
    return Episode(
        world=world,
        dirt=init_dirt(graph.p, rng),
        order=init_visit_order(_pgs_weights(graph.p, config)),
        fleet=init_fleet(n, homes, static.params, config.q_init),
        metrics=init_metrics(config.window, capacity),
        control=init_control(n),
        checks=init_check_log(check_capacity),
        rates=_planner_rates(graph, config),
        controller=unit_of(static).init(static, config),
    )


def _planner_rates(graph: Graph, config: ModelConfig) -> Rates:
    """The P_v the planners read: the map's (``known_p``), or an estimate at tick 0."""
    if config.known_p:
        return known_rates(graph.p)
    return estimated_rates(graph.p.shape[0])


def _pgs_weights(p: np.ndarray, config: ModelConfig) -> np.ndarray:
    """What PGS's visit order ranks by: P_v or sqrt(P_v); one class when P is unknown."""
    if not config.known_p:  # PGS scans the estimate instead (``target_pgs_scan``)
        return np.ones_like(p)
    return np.sqrt(p) if config.pgs_weight == "sqrt_p" else p


def warm_start(
    scripted: Static,
    static: Static,
    episode: Episode,
    rng: np.random.Generator,
    ticks: int,
    config: ModelConfig,
    capacity: int,
) -> Episode:
    """``episode`` after ``ticks`` ticks of the scripted fleet of ``scripted``, handed on.

    The world, the dirt, the visit times and the planners (trips, charges, Q(s), theta) go
    on; the windows, the gains and the check log start afresh, so what is measured starts
    at the warm state. The controller of ``static`` keeps its state from ``episode`` and takes
    the fleet over as it says (``Unit.adopt``).
    """
    own = episode.controller
    warm = episode._replace(controller=unit_of(scripted).init(scripted, config))
    advance(scripted, warm, rng, ticks)
    handed = warm._replace(
        metrics=init_metrics(config.window, capacity),
        control=init_control(config.n_agents),
        checks=init_check_log(0),
        controller=own,
    )
    unit_of(static).adopt(static, handed)
    return handed


class Simulation:
    """A seeded run of the paper's scripted agents on one map.

    Args:
        grid_map: the map.
        config: the model parameters.
        seed: seed of the run's only random generator.
        capacity: number of D/C windows kept (older ones are overwritten).
        check_capacity: energy-saving tests to keep for diagnostics (0: none).

    Raises:
        ValueError: if the regime saves energy and neither the map nor the config has D_req.
    """

    def __init__(
        self,
        grid_map: GridMap,
        config: ModelConfig,
        seed: int,
        capacity: int,
        check_capacity: int = 0,
    ) -> None:
        d_req = resolve_requirement(config.d_req, grid_map)
        self.config = config
        self.d_req = d_req
        self.rng = np.random.default_rng(seed)
        graph = build_graph(grid_map.floor, grid_map.p_grid, grid_map.base, grid_map.bases,
                            robots=config.n_agents)  # fmt: skip
        self.static = build_static(graph, config, d_req)
        self.episode = new_episode(self.static, config, self.rng, capacity, check_capacity)

    @property
    def t(self) -> int:
        """The last completed tick."""
        return int(self.episode.world.clock[0])

    def run(self, n_ticks: int) -> None:
        """Advance ``n_ticks`` ticks (the scripted agents never wait for a choice)."""
        advance(self.static, self.episode, self.rng, n_ticks)

    def close(self) -> None:
        """Close a partly filled last window (eq. 7 divides by its own length)."""
        close_window(self.episode.metrics)
