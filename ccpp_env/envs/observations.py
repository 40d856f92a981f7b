"""What each robot observes: only what a robot of the paper may know (Sec. 3.2).

Its own position, battery and charging state; the expected dirt EL_t (visit times are shared;
P_v is given, or with ``known_p=False`` the fleet's estimate of it) and the other robots'
positions in a local window; a coarse map of EL over the whole floor; its requirement estimate
(eq. 9) relative to D_req and its self-contribution Imp (eq. 12, with U_f = 0 as a move-level
agent has no planned path). Unbounded quantities x >= 0 are squashed to x / (1 + x), so every
channel lies in [0, 1] (an x that overflows to inf, as |V| EV / D_req does for a subnormal
D_req, is squashed to the limit 1).
"""

from __future__ import annotations

import math
from enum import IntEnum
from typing import NamedTuple

import numpy as np

from ccpp_env.core.graph import Graph
from ccpp_env.core.jit import allocating_kernel, kernel
from ccpp_env.core.world import World
from ccpp_env.planning.codes import Mode, Trip
from ccpp_env.planning.energy_saving import estimate_requirement, importance, past_rates
from ccpp_env.planning.fleet import Fleet
from ccpp_env.planning.strategies import expected_dirt


class Scalar(IntEnum):
    """The scalar channels, the first ``len(Scalar)`` entries of an observation."""

    ROW = 0  #: r / (H - 1)
    COL = 1  #: c / (W - 1)
    BATTERY = 2  #: b / B_max
    CHARGING = 3  #: 1 while charging at the base
    AT_BASE = 4  #: 1 on the base node
    HOMING = 5  #: 1 while on the way home to charge (RETURN or the battery check)
    REQUIREMENT = 6  #: x / (1 + x) with x = |V| EV / D_req (eq. 9); 0 without a D_req
    IMPORTANCE = 7  #: Imp (eq. 12) from the last T_s and T_l recorded ticks, U_f = 0


N_SCALARS = len(Scalar)
#: Channels of the local window, each (2 radius + 1)^2 cells, row-major, centred on the robot.
WINDOW_CHANNELS = ("expected_dirt", "robots", "obstacle")


def observation_size(radius: int, coarse: int) -> int:
    """Length of the flat observation vector."""
    side = 2 * radius + 1
    return N_SCALARS + len(WINDOW_CHANNELS) * side * side + coarse * coarse


class ObsParams(NamedTuple):
    """Scalars of the observation: D_req (inf: none), N_range, T_s, the window radius."""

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


def init_coarse_map(graph: Graph, coarse: int, p: np.ndarray) -> CoarseMap:
    """The sums at tick 0 (every node last cleaned at tick 0) of the robots' P_v ``p``."""
    height, width = graph.node_index.shape
    node_block = (graph.rc[:, 0] * coarse // height) * coarse + graph.rc[:, 1] * coarse // width
    blocks = coarse * coarse
    return CoarseMap(
        node_block=node_block.astype(np.int64),
        block_p=np.bincount(node_block, weights=p, minlength=blocks),
        block_count=np.bincount(node_block, minlength=blocks).astype(np.float64),
        block_p_visit=np.zeros(blocks),
        seen_visit=np.zeros(graph.p.shape[0], dtype=np.int64),
    )


@kernel
def _squash(x: float) -> float:
    """Squash x >= 0 to x / (1 + x), and inf to its limit 1 (inf / inf would be NaN)."""
    return x / (1.0 + x) if x != math.inf else 1.0


@allocating_kernel
def observe(
    graph: Graph,
    p: np.ndarray,
    world: World,
    fleet: Fleet,
    params: ObsParams,
    coarse_map: CoarseMap,
    rng: np.random.Generator,
    out: np.ndarray,
    one_tick: bool,
    rebuild: bool,
) -> None:
    """Write every robot's observation into ``out`` (n, observation_size) float32.

    With ``one_tick`` the caller promises one tick passed since the last call, so only the
    robots' nodes can have been cleaned; else every node's visit time is compared. EL reads
    ``p``, the robots' P_v (``Rates.p``: the map's, or their estimate); ``rebuild`` (for an
    estimate, which moves) sums the coarse map afresh over every node.
    """
    d_req, n_range, t_s, radius = params
    height, width = graph.node_index.shape
    t = world.clock[0]
    n = world.agents.shape[0]
    m = graph.p.shape[0]
    side = 2 * radius + 1
    cells = side * side
    seen = coarse_map.seen_visit
    if rebuild:
        coarse_map.block_p[:] = 0.0
        coarse_map.block_p_visit[:] = 0.0
        for v in range(m):
            block = coarse_map.node_block[v]
            coarse_map.block_p[block] += p[v]
            coarse_map.block_p_visit[block] += p[v] * world.t_visit[v]
    for k in range(0 if rebuild else n if one_tick else m):  # fold in the nodes cleaned since
        v = world.agents[k].position if one_tick else k  # the last call
        if world.t_visit[v] != seen[v]:
            block = coarse_map.node_block[v]
            coarse_map.block_p_visit[block] += p[v] * (world.t_visit[v] - seen[v])
            seen[v] = world.t_visit[v]
    window, coarse = N_SCALARS, N_SCALARS + len(WINDOW_CHANNELS) * cells
    for block in range(coarse_map.block_p.shape[0]):  # the same for every robot
        count = coarse_map.block_count[block]
        # Clamped: the running sum may round a block of EL 0 a hair below it.
        total = max(0.0, t * coarse_map.block_p[block] - coarse_map.block_p_visit[block])
        out[0, coarse + block] = _squash(total / count) if count > 0 else 0.0
    for i in range(n):
        agent, planner, row = world.agents[i], fleet.planners[i], out[i]
        pos = agent.position
        r0, c0 = graph.rc[pos, 0], graph.rc[pos, 1]
        row[Scalar.ROW] = r0 / max(height - 1, 1)
        row[Scalar.COL] = c0 / max(width - 1, 1)
        row[Scalar.BATTERY] = agent.battery / agent.b_max  # the robot's own B_max
        row[Scalar.CHARGING] = planner.mode == Mode.CHARGING
        row[Scalar.AT_BASE] = pos == agent.home
        row[Scalar.HOMING] = planner.mode == Mode.TRAVEL and planner.trip_kind != Trip.PATROL
        ev = estimate_requirement(
            world.visited_list[i], agent.n_visited, p, world.t_visit, t, n_range, rng,
            distinct=True, restore=True,
        )  # fmt: skip
        row[Scalar.REQUIREMENT] = _squash(m * ev / d_req)  # 0 without a requirement (d_req = inf)
        u_s, u_l = past_rates(fleet.recent[i], planner.recent_count, t_s, fleet.recent.shape[1])
        row[Scalar.IMPORTANCE] = importance(u_s, 0.0, u_l)
        if i > 0:  # loops, not slice copies: those compile a shape check's error message
            for k in range(coarse, row.shape[0]):
                row[k] = out[0, k]
        twin = -1  # a robot before i on the same node sees the same window (most share the base)
        for j in range(i):
            if world.agents[j].position == pos:
                twin = j
                break
        if twin >= 0:
            for k in range(window, coarse):
                row[k] = out[twin, k]
            continue
        k = window
        for dr in range(-radius, radius + 1):
            for dc in range(-radius, radius + 1):
                r, c = r0 + dr, c0 + dc
                inside = 0 <= r < height and 0 <= c < width
                u = graph.node_index[r, c] if inside else -1
                row[k + cells] = 0.0
                if u >= 0:
                    row[k] = _squash(expected_dirt(p[u], t, world.t_visit[u]))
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
                    row[window + cells + (dr + radius) * side + dc + radius] += 1.0 / max(n - 1, 1)
