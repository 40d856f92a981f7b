"""Target decision strategies R, PGS, RS and BNPS (Sec. 3.3.1, Table 1).

Each returns the next target v_tar of agent i; none returns the agent's own node.
"""

from __future__ import annotations

import numpy as np

from ccpp_env.core.graph import Graph, distance
from ccpp_env.core.jit import inline_kernel, kernel
from ccpp_env.core.visit_order import NONE, VisitOrder
from ccpp_env.planning.neighbourhood import ClassRows, dirtiest_neighbour

# Target decision strategies, in the order of the AMTDS Q-table.
R = 0
PGS = 1
RS = 2
BNPS = 3
N_STRATEGIES = 4


@inline_kernel
def expected_dirt(p_v: float, t: int, t_visit_v: int) -> float:
    """EL_t(v) = P_v (t - t_visit^v), eq. (2)."""
    return p_v * (t - t_visit_v)


@inline_kernel
def random_node(n_nodes: int, exclude: int, rng: np.random.Generator) -> int:
    """A uniform node other than ``exclude`` (the map has at least two nodes)."""
    while True:
        v = int(rng.random() * n_nodes)
        if v != exclude:
            return v


@inline_kernel
def target_random(graph: Graph, pos: int, rng: np.random.Generator) -> int:
    """R: a uniformly random node of V."""
    return random_node(graph.p.shape[0], pos, rng)


@kernel
def target_pgs(
    order: VisitOrder, t_visit: np.ndarray, t: int, pos: int, n_g: int, rng: np.random.Generator
) -> int:
    """PGS: a uniform node of V_g^t, the N_g nodes of largest EL_t (Table 1: N_g = 5).

    Nodes tied at the boundary of V_g^t enter it at random, so the result is a uniform member
    of a randomly tie-broken top-N_g. The query walks groups of equal EL (a class's pool, or a
    run of its list cleaned at one tick) from the largest EL down, merging the classes, and
    touches O(K N_g) nodes instead of all m. Equal EL in two classes counts as two groups,
    taken in class order (an exact tie between different P_v is a floating-point accident).
    """
    classes, nodes, pool = order.classes, order.nodes, order.pool
    n_classes = classes.shape[0]
    in_pool = np.empty(n_classes, dtype=np.bool_)  # else at list node cur[c], or exhausted
    cur = np.empty(n_classes, dtype=np.int64)
    for c in range(n_classes):
        in_pool[c] = classes[c].pool_size > 0
        cur[c] = classes[c].head
    strict = np.empty(n_g, dtype=np.int64)
    k = 0
    tie_c, tie_size = -1, 0
    while k < n_g:
        c, best_el = -1, -1.0
        for cc in range(n_classes):
            if in_pool[cc]:
                el = classes[cc].p * t  # pooled nodes were last cleaned at tick 0
            elif cur[cc] != NONE:
                el = expected_dirt(classes[cc].p, t, t_visit[cur[cc]])
            else:
                continue
            if el > best_el:
                c, best_el = cc, el
        if c < 0:
            break  # fewer than N_g other nodes: V_g^t is all of them
        if in_pool[c]:
            start, size = classes[c].pool_start, classes[c].pool_size
            own = 1 if nodes[pos].pool_pos >= 0 and nodes[pos].node_class == c else 0
            if size - own > 0 and k + size - own > n_g:
                tie_c, tie_size = c, size - own
                break
            for j in range(start, start + size):
                if pool[j] != pos:
                    strict[k] = pool[j]
                    k += 1
            in_pool[c] = False
        else:
            run_t = t_visit[cur[c]]
            size = 0
            u = cur[c]
            while u != NONE and t_visit[u] == run_t:
                size += u != pos
                u = nodes[u].next
            if size > 0 and k + size > n_g:
                tie_c, tie_size = c, size
                break
            u = cur[c]
            while u != NONE and t_visit[u] == run_t:
                if u != pos:
                    strict[k] = u
                    k += 1
                u = nodes[u].next
            cur[c] = u
    n_set = n_g if tie_c >= 0 else k
    r = int(rng.random() * n_set)
    if r < k:
        return strict[r]
    c = tie_c
    if in_pool[c]:
        while True:
            v = pool[classes[c].pool_start + int(rng.random() * classes[c].pool_size)]
            if v != pos:
                return v
    j = int(rng.random() * tie_size)
    u = cur[c]
    while True:
        if u != pos:
            if j == 0:
                return u
            j -= 1
        u = nodes[u].next


@kernel
def target_repulsive(
    graph: Graph,
    agents: np.ndarray,
    i: int,
    n_rep: int,
    farthest: bool,
    include_self: bool,
    rng: np.random.Generator,
) -> int:
    """RS, eq. (6): of N_rep random nodes, the one with the largest sum_j d(v^j(t), v).

    Eq. (6) prints argmin, the text says "longest summative distance"; ``farthest`` (default
    True) follows the text [fix]. Sums run over the other agents unless ``include_self``.
    Samples are drawn with replacement, ties broken at random. ``agents`` is
    ``World.agents`` (their ``position`` fields are v^j(t)).
    """
    pos = agents[i].position
    m = graph.p.shape[0]
    best_v, best_score, ties = pos, 0.0, 0
    for _ in range(n_rep):
        v = random_node(m, pos, rng)
        total = 0
        for j in range(agents.shape[0]):
            if j != i or include_self:
                total += distance(graph, agents[j].position, v)
        score = float(total) if farthest else float(-total)
        if ties == 0 or score > best_score:
            best_v, best_score, ties = v, score, 1
        elif score == best_score:
            ties += 1
            if rng.random() * ties < 1.0:
                best_v = v
    return best_v


@inline_kernel
def target_bnps(
    graph: Graph,
    rows: ClassRows,
    order: VisitOrder,
    t_visit: np.ndarray,
    t: int,
    pos: int,
    theta: float,
    n_g: int,
    alpha: float,
    d_th: int,
    rng: np.random.Generator,
) -> tuple[int, float]:
    """BNPS [recon]: the dirtiest neighbour above a learned threshold, else PGS.

    With N = {v : 0 < d(v^i, v) <= d_th}: if theta is set (not NaN) and some v in N has
    EL_t(v) >= theta, take the largest-EL such v (ties random). Otherwise take the PGS target
    v* and learn theta <- (1 - alpha) theta + alpha EL_t(v*) (the first update sets
    theta = EL_t(v*)); an EL of 0 never sets or updates theta.

    Returns:
        The target and the (possibly updated) threshold.
    """
    if not np.isnan(theta):
        v, el = dirtiest_neighbour(graph, rows, t_visit, t, pos, d_th, rng)
        if v >= 0 and el >= theta:
            return v, theta
    v = target_pgs(order, t_visit, t, pos, n_g, rng)
    el = expected_dirt(graph.p[v], t, t_visit[v])
    if el > 0.0:
        theta = el if np.isnan(theta) else (1.0 - alpha) * theta + alpha * el
    return v, theta
