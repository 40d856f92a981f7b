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


#: Per agent: v^i(t), b^i(t), L_t(i) and E_t(i) of the last tick, distinct nodes visited, and
#: the robot's own B^i = (B_max, B_cons, k_charge) and home base (Sec. 3.2: "can be
#: independent of i").
AGENT_DTYPE = record_dtype(
    [
        ("position", np.int64),
        ("battery", np.float64),
        ("vacuumed", np.int64),
        ("energy", np.float64),
        ("n_visited", np.int64),
        ("b_max", np.float64),
        ("b_cons", np.float64),
        ("k_charge", np.float64),
        ("home", np.int64),
        ("status", np.int64),  # ccpp_env.planning.presence.Presence (0: active)
        ("resume_at", np.int64),  # the tick an absent robot joins or a failed one is repaired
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
    """B^i = (B_max, B_cons, k_charge): one value for the fleet or an (n,) array, one per robot.

    The paper's are the same for every agent (Sec. 3.2: 2700, 3, 1).
    """

    b_max: float | np.ndarray
    b_cons: float | np.ndarray
    k_charge: float | np.ndarray


#: The paper's battery (Sec. 3.2).
PAPER_BATTERY = Battery(2700.0, 3.0, 1.0)


@inline_kernel
def _note_visit(
    visited: np.ndarray, visited_list: np.ndarray, agent: np.record, i: int, v: int
) -> None:
    if not visited[i, v]:
        visited[i, v] = True
        visited_list[i, agent.n_visited] = v
        agent.n_visited += 1


def init_world(
    n_agents: int,
    n_nodes: int,
    home: int | np.ndarray,
    initial_battery: np.ndarray,
    battery: Battery = PAPER_BATTERY,
) -> World:
    """Return tick 0: every agent at its home base with the given charge, nothing cleaned yet.

    ``home`` is one base for the fleet or an (n,) array; ``battery`` the robots' B^i.
    """
    agents = np.zeros(n_agents, dtype=AGENT_DTYPE)
    agents["home"] = home
    agents["position"] = agents["home"]
    agents["battery"] = initial_battery
    agents["b_max"], agents["b_cons"], agents["k_charge"] = battery
    world = World(
        clock=np.zeros(1, dtype=np.int64),
        agents=agents,
        t_visit=np.zeros(n_nodes, dtype=np.int64),
        visited=np.zeros((n_agents, n_nodes), dtype=np.bool_),
        visited_list=np.zeros((n_agents, n_nodes), dtype=np.int32),
    )
    for i in range(n_agents):
        _note_visit(world.visited, world.visited_list, world.agents[i], i, agents[i]["home"])
    return world


@inline_kernel
def step_world(
    world: World,
    dirt: DirtState,
    order: VisitOrder,
    kinds: np.ndarray,
    targets: np.ndarray,
    t: int,
) -> float:
    """Apply one tick of agent actions after the dirt of tick t has arrived.

    Args:
        world: the world, updated in place; ``world.clock`` becomes t.
        dirt: the dirt, cleaned in place.
        order: the visit order, updated for every cleaned node.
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
                agent.battery -= agent.b_cons  # eq. (3), with the robot's own B_cons
                agent.energy = agent.b_cons  # eq. (5): moving costs B_cons
                total_energy += agent.b_cons
        elif kind == Act.CHARGE:
            # eq. (4): a full charge from b takes k_charge (B_max - b) ticks.
            agent.battery = min(agent.b_max, agent.battery + 1.0 / agent.k_charge)
        if kind != Act.REST:
            v = agent.position
            _note_visit(visited, visited_list, agent, i, v)
            if t_visit[v] != t:  # the first agent on v this tick gets the dirt
                agent.vacuumed = vacuum(dirt.amount, dirt.counters, v)
                t_visit[v] = t
                record_visit(order.nodes, order.classes, order.pool, v)
    world.clock[0] = t
    return total_energy
