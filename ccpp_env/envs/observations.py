"""What each robot observes: only what a robot of the paper may know (Sec. 3.2).

Its own position, battery and charging state; the expected dirt EL_t (visit times are shared,
P_v is given) and the other robots' positions in a local window; a coarse map of EL over the
whole floor; its requirement estimate (eq. 9) relative to D_req and its self-contribution Imp
(eq. 12, with U_f = 0 as a move-level agent has no planned path). Unbounded quantities x >= 0
are squashed to x / (1 + x), so every channel lies in [0, 1].
"""

from __future__ import annotations

from typing import NamedTuple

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


class ObsParams(NamedTuple):
    """Scalars of the observation: B_max, D_req (0: none), N_range, T_s, the window radius."""

    b_max: float
    d_req: float
    n_range: int
    t_s: int
    radius: int


class CoarseMap(NamedTuple):
    """Running sums behind the coarse EL map, updated only where visit times changed.

    The mean EL of a block is (t sum_v P_v - sum_v P_v t_visit^v) / |block| (eq. 2).

    Attributes:
        node_block: (m,) int64 block of each node.
        block_p: (c*c,) float64 sum of P_v over the block.
        block_count: (c*c,) float64 nodes in the block.
        block_p_visit: (c*c,) float64 sum of P_v t_visit^v over the block.
        seen_visit: (m,) int64 the t_visit values already in ``block_p_visit``.
    """

    node_block: np.ndarray
    block_p: np.ndarray
    block_count: np.ndarray
    block_p_visit: np.ndarray
    seen_visit: np.ndarray


def init_coarse_map(graph: Graph, coarse: int) -> CoarseMap:
    """The sums at tick 0 (every node last cleaned at tick 0)."""
    height, width = graph.node_index.shape
    node_block = (graph.rc[:, 0] * coarse // height) * coarse + graph.rc[:, 1] * coarse // width
    blocks = coarse * coarse
    return CoarseMap(
        node_block=node_block.astype(np.int64),
        block_p=np.bincount(node_block, weights=graph.p, minlength=blocks),
        block_count=np.bincount(node_block, minlength=blocks).astype(np.float64),
        block_p_visit=np.zeros(blocks),
        seen_visit=np.zeros(graph.p.shape[0], dtype=np.int64),
    )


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
    params: ObsParams,
    coarse_map: CoarseMap,
    rng: np.random.Generator,
    out: np.ndarray,
    one_tick: bool = False,
) -> None:
    """Write every robot's observation into ``out`` (n, observation_size) float32.

    With ``one_tick`` the caller promises one tick passed since the last call, so only the
    robots' nodes can have been cleaned; else every node's visit time is compared.
    """
    graph, world, coarse_map = borrow(graph), borrow(world), borrow(coarse_map)
    b_max, d_req, n_range, t_s, radius = params
    height, width = graph.node_index.shape
    t = world.clock[0]
    n = world.agents.shape[0]
    m = graph.p.shape[0]
    side = 2 * radius + 1
    cells = side * side
    seen = coarse_map.seen_visit
    for k in range(n if one_tick else m):  # fold in the nodes cleaned since the last call
        v = world.agents[k].position if one_tick else k
        if world.t_visit[v] != seen[v]:
            block = coarse_map.node_block[v]
            coarse_map.block_p_visit[block] += graph.p[v] * (world.t_visit[v] - seen[v])
            seen[v] = world.t_visit[v]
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
                row[k + cells] = 0.0
                if u >= 0:
                    row[k] = _squash(expected_dirt(graph.p[u], t, world.t_visit[u]))
                    row[k + 2 * cells] = 0.0
                else:
                    row[k] = 0.0
                    row[k + 2 * cells] = 1.0
                k += 1
        for j in range(n):  # the other robots in the window
            if j != i:
                v = world.agents[j].position
                dr, dc = graph.rc[v, 0] - r0, graph.rc[v, 1] - c0
                if abs(dr) <= radius and abs(dc) <= radius:
                    row[8 + cells + (dr + radius) * side + dc + radius] += 1.0 / max(n - 1, 1)
        k += 2 * cells
        for block in range(coarse_map.block_p.shape[0]):
            count = coarse_map.block_count[block]
            # Clamped: the running sum may round a block of EL 0 a hair below it.
            total = max(0.0, t * coarse_map.block_p[block] - coarse_map.block_p_visit[block])
            row[k] = _squash(total / count) if count > 0 else 0.0
            k += 1
