"""Path generation GPG and the battery check (Sec. 3.3.2).

GPG [recon, parameter-free like Table 1]: each tick the agent steps to the neighbour that stays
on a shortest path to its target (d decreases by 1) with the largest EL_t, ties at random. The
trip stays shortest and the agent "drops by" dirtier nodes on the way.
"""

from __future__ import annotations

import numpy as np

from ccpp_env.core.graph import Graph, distance
from ccpp_env.core.jit import inline_kernel, kernel
from ccpp_env.planning.codes import PathRule
from ccpp_env.planning.strategies import expected_dirt
from ccpp_env.planning.ties import offer


@inline_kernel
def next_step(
    graph: Graph,
    p: np.ndarray,
    t_visit: np.ndarray,
    t: int,
    pos: int,
    target: int,
    rule: int,
    rng: np.random.Generator,
) -> int:
    """The node an agent steps to from ``pos`` towards ``target`` (``pos`` if already there).

    EL is EL_t with ``p`` the planners' P_v (``Rates.p``): the planners pass the decision
    time, t - 1 for tick t.
    """
    d_here = distance(graph, pos, target)
    if d_here == 0:
        return pos
    choice, best, ties = pos, 0.0, 0
    for k in range(4):
        u = graph.neighbours[pos, k]
        if u < 0 or distance(graph, u, target) != d_here - 1:
            continue
        el = expected_dirt(p[u], t, t_visit[u]) if rule == PathRule.GPG else 0.0
        take, best, ties = offer(el, best, ties, rng)
        if take:
            choice = u
    return choice


@kernel
def planned_path_dirt(
    graph: Graph, p: np.ndarray, t_visit: np.ndarray, t_c: int, pos: int, target: int, rule: int
) -> float:
    """U_f, eq. (11): mean EL_t(v^i(t)) over t_c < t <= t_f along the planned path.

    The path is GPG's with ties broken by neighbour order (no randomness is spent on a plan),
    and EL is evaluated at the future tick each node would be reached.
    """
    d_total = distance(graph, pos, target)
    if d_total == 0:
        return 0.0
    total = 0.0
    v = pos
    for step in range(1, d_total + 1):
        d_here = distance(graph, v, target)
        choice, best = -1, -1.0
        for k in range(4):
            u = graph.neighbours[v, k]
            if u < 0 or distance(graph, u, target) != d_here - 1:
                continue
            el = expected_dirt(p[u], t_c + step, t_visit[u]) if rule == PathRule.GPG else 0.0
            if el > best:
                choice, best = u, el
        v = choice
        total += expected_dirt(p[v], t_c + step, t_visit[v])
    return total / d_total


@inline_kernel
def can_reach(graph: Graph, agent: np.record, pos: int, target: int) -> bool:
    """Battery check before every path: b >= B_cons (d(v, v_tar) + d(v_tar, v_base)) [recon].

    With the robot's own battery, B_cons and home base (``AGENT_DTYPE``).
    """
    need = distance(graph, pos, target) + distance(graph, target, agent.home)
    return agent.battery >= agent.b_cons * need


@inline_kernel
def check_trip(graph: Graph, agent: np.record, pos: int, target: int, nearest: bool) -> bool:
    """``can_reach``, choosing the robot's home first when it charges at the nearest base.

    With ``nearest`` (``charge_at="nearest"``) the home becomes the base nearest ``target``
    when the trip passes the check, else the base nearest ``pos`` (where a failed check sends
    it). Without, the home stays.
    """
    if not nearest:
        return can_reach(graph, agent, pos, target)
    agent.home = graph.nearest_base[target]
    if can_reach(graph, agent, pos, target):
        return True
    agent.home = graph.nearest_base[pos]
    return False
