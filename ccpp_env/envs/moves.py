"""Move-level control of the fleet: one action per agent and tick (``action_mode="move"``).

Actions: STAY (and clean, free), NORTH/SOUTH/WEST/EAST (one edge, B_cons), RETURN (the env
drives the agent home along a GPG path, then charges it to full), WAIT (rest at the base this
tick: no cleaning, no energy). An agent cannot strand itself: a move is legal only if the
battery left after it still reaches the base, and when the battery just suffices
(b <= B_cons d(v, v_base)) the env takes the agent home itself (a forced return).
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np

from ccpp_env.core.dirt import REMAINING, DirtState, arrive_dirt
from ccpp_env.core.graph import Graph, distance
from ccpp_env.core.jit import borrow, kernel, record_dtype
from ccpp_env.core.metrics import Metrics, accumulate_metrics
from ccpp_env.core.visit_order import VisitOrder
from ccpp_env.core.world import CHARGE, MOVE, REST, Battery, World, step_world
from ccpp_env.envs.observations import CoarseMap, ObsParams, observe
from ccpp_env.planning.paths import GPG, next_step


class Action(IntEnum):
    """The actions of ``action_mode="move"``; moves follow the graph's neighbour slots."""

    STAY = 0
    NORTH = 1
    SOUTH = 2
    WEST = 3
    EAST = 4
    RETURN = 5
    WAIT = 6


N_ACTIONS = len(Action)

# Pilot modes.
FREE = 0  #: the policy's action applies
HOMING = 1  #: driven home by the env (RETURN or a forced return)
CHARGING = 2  #: charging at the base until full

#: Per agent: who drives it, whether this tick's return was forced.
PILOT_DTYPE = record_dtype([("mode", np.int64), ("forced", np.bool_)])


@kernel
def _move_is_safe(graph: Graph, battery: float, b_cons: float, u: int) -> bool:
    return battery - b_cons >= b_cons * distance(graph, u, graph.base)


@kernel
def fill_action_masks(
    graph: Graph, world: World, pilots: np.ndarray, battery: Battery, masks: np.ndarray
) -> None:
    """Write each agent's legal actions (1) into ``masks`` (n, N_ACTIONS) int8."""
    masks[:] = 0
    for i in range(world.agents.shape[0]):
        agent = world.agents[i]
        masks[i, 0] = 1  # STAY is always legal (and the only action while the env drives)
        if pilots[i].mode != FREE:
            continue
        pos = agent.position
        for k in range(4):
            u = graph.neighbours[pos, k]
            if u >= 0 and _move_is_safe(graph, agent.battery, battery.b_cons, u):
                masks[i, 1 + k] = 1
        masks[i, 5] = pos != graph.base or agent.battery < battery.b_max
        masks[i, 6] = pos == graph.base


@kernel
def play_moves(
    graph: Graph,
    world: World,
    dirt: DirtState,
    order: VisitOrder,
    battery: Battery,
    metrics: Metrics,
    pilots: np.ndarray,
    recent: np.ndarray,
    recent_count: np.ndarray,
    actions: np.ndarray,
    rng: np.random.Generator,
) -> bool:
    """Play one tick with one action per agent; illegal actions count as STAY.

    ``recent`` (n, T_l) and ``recent_count`` (n,) keep each agent's vacuumed dirt over its
    last moving ticks, for U_s and U_l (eq. 10).

    Returns:
        Whether a measurement window closed at this tick.
    """
    graph, world, dirt, order, metrics = (
        borrow(graph), borrow(world), borrow(dirt), borrow(order), borrow(metrics)
    )  # fmt: skip
    n = world.agents.shape[0]
    kinds = np.full(n, MOVE, dtype=np.int64)
    targets = np.empty(n, dtype=np.int64)
    t = world.clock[0] + 1
    arrive_dirt(dirt, t, rng)
    base = graph.base
    for i in range(n):
        agent, pilot, action = world.agents[i], pilots[i], actions[i]
        pos = agent.position
        targets[i] = pos
        pilot.forced = False
        if pilot.mode == FREE:
            if pos != base and agent.battery <= battery.b_cons * distance(graph, pos, base):
                pilot.mode, pilot.forced = HOMING, True
            elif action == Action.RETURN:
                pilot.mode = HOMING if pos != base else CHARGING
        if pilot.mode == HOMING and pos == base:
            pilot.mode = CHARGING
        if pilot.mode == CHARGING:
            if agent.battery < battery.b_max:
                kinds[i] = CHARGE
                continue
            pilot.mode = FREE  # full: the policy drives again from the next tick
            continue
        if pilot.mode == HOMING:
            targets[i] = next_step(graph, world.t_visit, t - 1, pos, base, GPG, rng)
            continue
        if Action.NORTH <= action <= Action.EAST:
            u = graph.neighbours[pos, action - 1]
            if u >= 0 and _move_is_safe(graph, agent.battery, battery.b_cons, u):
                targets[i] = u
        elif action == Action.WAIT and pos == base:
            kinds[i] = REST
    energy = step_world(world, dirt, order, battery, kinds, targets, t)
    for i in range(n):
        if world.agents[i].energy > 0.0:
            recent[i, recent_count[i] % recent.shape[1]] = world.agents[i].vacuumed
            recent_count[i] += 1
    return accumulate_metrics(metrics, dirt.counters[REMAINING], energy)


def init_pilots(n_agents: int) -> np.ndarray:
    """Every agent free at tick 0."""
    return np.zeros(n_agents, dtype=PILOT_DTYPE)


@kernel
def play_moves_and_observe(
    graph: Graph,
    world: World,
    dirt: DirtState,
    order: VisitOrder,
    battery: Battery,
    metrics: Metrics,
    pilots: np.ndarray,
    recent: np.ndarray,
    recent_count: np.ndarray,
    actions: np.ndarray,
    rng: np.random.Generator,
    obs_params: ObsParams,
    coarse_map: CoarseMap,
    observations: np.ndarray,
    masks: np.ndarray,
    gains: np.ndarray,
    d_req: float,
) -> bool:
    """``play_moves``, then the gains, masks and observations of the new state, in one call.

    ``gains`` (n, 3) gets each robot's vacuumed dirt, its energy and the shared excess
    max(0, D_t / D_req - 1). The observations draw from ``rng`` too (in move mode no
    decision of the env depends on their draws). Returns whether a window closed.
    """
    closed = play_moves(
        graph, world, dirt, order, battery, metrics, pilots, recent, recent_count, actions, rng
    )
    excess = max(0.0, dirt.counters[REMAINING] / d_req - 1.0) if d_req > 0.0 else 0.0
    n = world.agents.shape[0]
    charging = np.empty(n, dtype=np.bool_)
    homing = np.empty(n, dtype=np.bool_)
    for i in range(n):
        gains[i, 0] = world.agents[i].vacuumed
        gains[i, 1] = world.agents[i].energy
        gains[i, 2] = excess
        charging[i] = pilots[i].mode == CHARGING
        homing[i] = pilots[i].mode == HOMING
    fill_action_masks(graph, world, pilots, battery, masks)
    observe(graph, world, charging, homing, recent, recent_count, obs_params, coarse_map,
            rng, observations, True)  # fmt: skip
    return closed
