"""Agents on the graph: moves, cleaning, batteries and energy for one tick (eqs. 1, 3-5).

Tick order (``docs/model.md``, [recon]): dirt arrives -> agents act (move, stay, charge or rest)
-> every node occupied by an agent that is not resting is cleaned (several agents on one node
share one cleaning, credited to the lowest index) -> batteries and energy -> metrics.
"""

from __future__ import annotations

from enum import IntEnum
from typing import NamedTuple

import numpy as np

from ccpp_env.core.dirt import DirtState, vacuum
from ccpp_env.core.jit import inline_kernel, record_dtype
from ccpp_env.core.visit_order import VisitOrder, record_visit


class Act(IntEnum):
    """What an agent does in a tick (the per-agent kind given to ``step_world``)."""

    MOVE = 0  #: go to the given node: a neighbour (costs B_cons), or the same node (stay, free)
    CHARGE = 1  #: charge at the base: b += 1 / k_charge up to B_max (eq. 4); cleans the base
    REST = 2  #: stay without cleaning and without energy (Wait, docking)


#: Per agent: v^i(t), b^i(t), L_t(i) and E_t(i) of the last tick, distinct nodes visited.
AGENT_DTYPE = record_dtype(
    [
        ("position", np.int64),
        ("battery", np.float64),
        ("vacuumed", np.int64),
        ("energy", np.float64),
        ("n_visited", np.int64),
    ]
)


class World(NamedTuple):
    """Positions, batteries and shared visit times.

    Attributes:
        clock: (1,) int64 the last completed tick t.
        agents: (n,) ``AGENT_DTYPE``.
        t_visit: (m,) int64 t_visit^v, the last tick any agent cleaned v (eq. 2).
        visited: (n, m) bool whether agent i has ever been on node v.
        visited_list: (n, m) int32 the first ``n_visited`` entries of row i are those nodes.
    """

    clock: np.ndarray
    agents: np.ndarray
    t_visit: np.ndarray
    visited: np.ndarray
    visited_list: np.ndarray


class Battery(NamedTuple):
    """B^i = (B_max, B_cons, k_charge), the same for every agent (Sec. 3.2, Table: 2700, 3, 1)."""

    b_max: float
    b_cons: float
    k_charge: float


@inline_kernel
def _note_visit(
    visited: np.ndarray, visited_list: np.ndarray, agent: np.record, i: int, v: int
) -> None:
    if not visited[i, v]:
        visited[i, v] = True
        visited_list[i, agent.n_visited] = v
        agent.n_visited += 1


def init_world(n_agents: int, n_nodes: int, base: int, initial_battery: np.ndarray) -> World:
    """Return tick 0: every agent at the base with the given batteries, nothing cleaned yet."""
    agents = np.zeros(n_agents, dtype=AGENT_DTYPE)
    agents["position"] = base
    agents["battery"] = initial_battery
    world = World(
        clock=np.zeros(1, dtype=np.int64),
        agents=agents,
        t_visit=np.zeros(n_nodes, dtype=np.int64),
        visited=np.zeros((n_agents, n_nodes), dtype=np.bool_),
        visited_list=np.zeros((n_agents, n_nodes), dtype=np.int32),
    )
    for i in range(n_agents):
        _note_visit(world.visited, world.visited_list, world.agents[i], i, base)
    return world


@inline_kernel
def step_world(
    world: World,
    dirt: DirtState,
    order: VisitOrder,
    battery: Battery,
    kinds: np.ndarray,
    targets: np.ndarray,
    t: int,
) -> float:
    """Apply one tick of agent actions after the dirt of tick t has arrived.

    Args:
        world: the world, updated in place; ``world.clock`` becomes t.
        dirt: the dirt, cleaned in place.
        order: the visit order, updated for every cleaned node.
        battery: the battery parameters.
        kinds: (n,) ``Act`` per agent.
        targets: (n,) the node each ``Act.MOVE`` goes to (a neighbour or the agent's own node).
        t: the tick being played.

    Returns:
        The fleet's energy at this tick, sum_i E_t(i).
    """
    agents, t_visit, visited, visited_list = (
        world.agents,
        world.t_visit,
        world.visited,
        world.visited_list,
    )
    total_energy = 0.0
    for i in range(agents.shape[0]):
        agent = agents[i]
        kind = kinds[i]
        agent.vacuumed = 0
        agent.energy = 0.0
        if kind == Act.MOVE:
            if targets[i] != agent.position:
                agent.position = targets[i]
                agent.battery -= battery.b_cons  # eq. (3)
                agent.energy = battery.b_cons  # eq. (5): moving costs B_cons
                total_energy += battery.b_cons
        elif kind == Act.CHARGE:
            # eq. (4): a full charge from b takes k_charge (B_max - b) ticks.
            agent.battery = min(battery.b_max, agent.battery + 1.0 / battery.k_charge)
        if kind != Act.REST:
            v = agent.position
            _note_visit(visited, visited_list, agent, i, v)
            if t_visit[v] != t:  # the first agent on v this tick gets the dirt
                agent.vacuumed = vacuum(dirt.amount, dirt.counters, v)
                t_visit[v] = t
                record_visit(order.nodes, order.classes, order.pool, v)
    world.clock[0] = t
    return total_energy
