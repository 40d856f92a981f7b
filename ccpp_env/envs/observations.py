"""What each robot observes: only what a robot of the paper may know (Sec. 3.2).

Its own position, battery and charging state; the expected dirt EL_t (visit times are shared,
P_v is given) and the other robots' positions in a local window; a coarse map of EL over the
whole floor; its requirement estimate (eq. 9) relative to D_req and its self-contribution Imp
(eq. 12, with U_f = 0 as a move-level agent has no planned path). Unbounded quantities x >= 0
are squashed to x / (1 + x), so every channel lies in [0, 1].
"""

from __future__ import annotations

import numpy as np

from ccpp_env.core.graph import Graph
from ccpp_env.core.jit import borrow, kernel
from ccpp_env.core.world import World
from ccpp_env.planning.energy_saving import estimate_requirement, importance, past_rates
from ccpp_env.planning.strategies import expected_dirt

#: Scalar channels, in order (see ``observation_size``).
SCALARS = (
    "row",  # r / (H - 1)
    "col",  # c / (W - 1)
    "battery",  # b / B_max
    "charging",  # 1 while charging at the base
    "at_base",  # 1 on the base node
    "homing",  # 1 while the robot is on its way home to charge (RETURN or the battery)
    "requirement",  # x / (1 + x) with x = |V| EV / D_req (eq. 9); 0 without a D_req
    "importance",  # Imp (eq. 12) from the last T_s and T_l moving ticks
)
#: Channels of the local window, each (2 radius + 1)^2 cells, row-major, centred on the robot.
WINDOW_CHANNELS = ("expected_dirt", "robots", "obstacle")


def observation_size(radius: int, coarse: int) -> int:
    """Length of the flat observation vector."""
    side = 2 * radius + 1
    return len(SCALARS) + len(WINDOW_CHANNELS) * side * side + coarse * coarse


@kernel
def _squash(x: float) -> float:
    return x / (1.0 + x)


@kernel
def observe(
    graph: Graph,
    world: World,
    charging: np.ndarray,
    homing: np.ndarray,
    recent: np.ndarray,
    recent_count: np.ndarray,
    b_max: float,
    d_req: float,
    n_range: int,
    t_s: int,
    radius: int,
    coarse: int,
    rng: np.random.Generator,
    out: np.ndarray,
) -> None:
    """Write every robot's observation into ``out`` (n, observation_size) float32."""
    graph, world = borrow(graph), borrow(world)
    height, width = graph.node_index.shape
    t = world.clock[0]
    n = world.agents.shape[0]
    side = 2 * radius + 1
    cells = side * side
    # Coarse EL map, shared by all robots: mean EL per block of the floor.
    block_sum = np.zeros((coarse, coarse))
    block_count = np.zeros((coarse, coarse))
    for v in range(graph.p.shape[0]):
        br = graph.rc[v, 0] * coarse // height
        bc = graph.rc[v, 1] * coarse // width
        block_sum[br, bc] += expected_dirt(graph.p[v], t, world.t_visit[v])
        block_count[br, bc] += 1.0
    occupancy = np.zeros((height, width))
    for j in range(n):
        v = world.agents[j].position
        occupancy[graph.rc[v, 0], graph.rc[v, 1]] += 1.0
    m = graph.p.shape[0]
    for i in range(n):
        agent, row = world.agents[i], out[i]
        pos = agent.position
        r0, c0 = graph.rc[pos, 0], graph.rc[pos, 1]
        row[0] = r0 / max(height - 1, 1)
        row[1] = c0 / max(width - 1, 1)
        row[2] = agent.battery / b_max
        row[3] = charging[i]
        row[4] = pos == graph.base
        row[5] = homing[i]
        ev = estimate_requirement(
            world.visited_list[i], agent.n_visited, graph.p, world.t_visit, t, n_range, rng,
            True, True,
        )  # fmt: skip
        row[6] = _squash(m * ev / d_req) if d_req > 0.0 else 0.0
        u_s, u_l = past_rates(recent[i], recent_count[i], t_s, recent.shape[1])
        row[7] = importance(u_s, 0.0, u_l)
        k = 8
        for dr in range(-radius, radius + 1):
            for dc in range(-radius, radius + 1):
                r, c = r0 + dr, c0 + dc
                inside = 0 <= r < height and 0 <= c < width
                u = graph.node_index[r, c] if inside else -1
                if u >= 0:
                    el = expected_dirt(graph.p[u], t, world.t_visit[u])
                    row[k] = _squash(el)
                    row[k + cells] = (occupancy[r, c] - (u == pos)) / max(n - 1, 1)
                    row[k + 2 * cells] = 0.0
                else:
                    row[k] = 0.0
                    row[k + cells] = 0.0
                    row[k + 2 * cells] = 1.0
                k += 1
        k += 2 * cells
        for br in range(coarse):
            for bc in range(coarse):
                count = block_count[br, bc]
                row[k] = _squash(block_sum[br, bc] / count) if count > 0 else 0.0
                k += 1
