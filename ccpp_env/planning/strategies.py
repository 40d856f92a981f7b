"""Target decision strategies R, PGS, RS and BNPS (Sec. 3.3.1, Table 1).

Each returns the next target v_tar of agent i; none returns the agent's own node.
"""

from __future__ import annotations

import numpy as np

from ccpp_env.core.graph import Graph, distance
from ccpp_env.core.jit import allocating_kernel, inline_kernel, kernel
from ccpp_env.core.visit_order import NONE, VisitOrder
from ccpp_env.planning.neighbourhood import ClassRows, dirtiest_neighbour
from ccpp_env.planning.ties import offer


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
def _group(
    order: VisitOrder, t_visit: np.ndarray, t: int, pos: int, c: int, in_pool: bool, cur: int
) -> tuple[float, int]:
    """EL and size (``pos`` left out) of class c's next group: its pool, or the run at cur."""
    classes, nodes = order.classes, order.nodes
    if in_pool:
        own = 1 if nodes[pos].pool_pos >= 0 and nodes[pos].node_class == c else 0
        return classes[c].p * t, classes[c].pool_size - own  # pooled: cleaned at tick 0
    run_t, size, u = t_visit[cur], 0, cur
    while u != NONE and t_visit[u] == run_t:
        size += 1 if u != pos else 0
        u = nodes[u].next
    return expected_dirt(classes[c].p, t, run_t), size


@kernel
def _group_member(order: VisitOrder, pos: int, c: int, in_pool: bool, cur: int, j: int) -> int:
    """The j-th node of class c's next group, ``pos`` left out."""
    if in_pool:
        start = order.classes[c].pool_start
        own = order.nodes[pos].pool_pos - start if order.nodes[pos].node_class == c else -1
        return order.pool[start + j + (1 if 0 <= own <= j else 0)]
    u = cur
    while u == pos or j > 0:
        j -= 1 if u != pos else 0
        u = order.nodes[u].next
    return u


@allocating_kernel
def target_pgs(
    order: VisitOrder, t_visit: np.ndarray, t: int, pos: int, n_g: int, rng: np.random.Generator
) -> int:
    """PGS: a uniform node of V_g^t, the N_g nodes of largest EL_t (Table 1: N_g = 5).

    Nodes tied at the boundary of V_g^t enter it at random, so the result is a uniform member
    of a randomly tie-broken top-N_g. The query walks groups of equal EL (a class's pool, or a
    run of its list cleaned at one tick; equal groups of several classes count as one) from the
    largest EL down, and touches O(K N_g) nodes instead of all m.
    """
    n_classes = order.classes.shape[0]
    in_pool = np.empty(n_classes, dtype=np.bool_)  # else at list node cur[c] (NONE: exhausted)
    cur = np.empty(n_classes, dtype=np.int64)
    el = np.empty(n_classes)
    size = np.zeros(n_classes, dtype=np.int64)
    for c in range(n_classes):
        in_pool[c] = order.classes[c].pool_size > 0
        cur[c] = order.classes[c].head
    strict = np.empty(n_g, dtype=np.int64)
    k, tied_total = 0, 0
    while k < n_g:
        best = -1.0
        for c in range(n_classes):
            el[c] = -1.0
            if in_pool[c] or cur[c] != NONE:
                el[c], size[c] = _group(order, t_visit, t, pos, c, in_pool[c], cur[c])
                best = max(best, el[c])
        if best < 0.0:
            break  # fewer than N_g other nodes: V_g^t is all of them
        total = 0
        for c in range(n_classes):
            total += size[c] if el[c] == best else 0
        if k + total > n_g:
            tied_total = total  # V_g^t takes n_g - k of these at random
            break
        for c in range(n_classes):
            if el[c] != best:
                continue
            for j in range(size[c]):
                strict[k] = _group_member(order, pos, c, in_pool[c], cur[c], j)
                k += 1
            if in_pool[c]:
                in_pool[c] = False
            else:
                run_t = t_visit[cur[c]]
                while cur[c] != NONE and t_visit[cur[c]] == run_t:
                    cur[c] = order.nodes[cur[c]].next
    if tied_total == 0:
        return strict[int(rng.random() * k)]
    r = int(rng.random() * n_g)
    if r < k:
        return strict[r]
    j = int(rng.random() * tied_total)  # a uniform member of the tied groups
    for c in range(n_classes):
        if el[c] == best:
            if j < size[c]:
                return _group_member(order, pos, c, in_pool[c], cur[c], j)
            j -= size[c]
    return pos  # unreachable: j < tied_total


@allocating_kernel
def target_pgs_scan(
    p: np.ndarray,
    t_visit: np.ndarray,
    t: int,
    pos: int,
    n_g: int,
    sqrt_weight: bool,
    rng: np.random.Generator,
) -> int:
    """PGS by a scan of every node, for rates that form no classes (the estimate of P_v).

    The rule of ``target_pgs``: a uniform member of V_g^t, the N_g nodes of largest
    EL_t(v) = p[v] (t - t_visit^v) (or sqrt(p[v]) (t - t_visit^v) with ``sqrt_weight``), ties
    at its boundary entering at random, ``pos`` left out. O(m N_g).
    """
    m = p.shape[0]
    k = min(n_g, m - 1)
    top = np.full(k, -1.0)  # the k largest weights so far, descending, repeats kept
    for v in range(m):
        w = _pgs_weight(p[v], sqrt_weight) * (t - t_visit[v])
        if v != pos and w > top[k - 1]:
            j = k - 1
            while j > 0 and top[j - 1] < w:
                top[j] = top[j - 1]
                j -= 1
            top[j] = w
    bound = top[k - 1]  # V_g^t: every node above it, and k - (their number) of those on it
    strict = np.empty(k, dtype=np.int64)
    n_strict, n_tied = 0, 0
    for v in range(m):
        w = _pgs_weight(p[v], sqrt_weight) * (t - t_visit[v])
        if v != pos and w > bound:
            strict[n_strict] = v
            n_strict += 1
        elif v != pos and w == bound:
            n_tied += 1
    r = int(rng.random() * k)
    if r < n_strict:
        return strict[r]
    j = int(rng.random() * n_tied)  # a uniform node on the boundary
    for v in range(m):
        if v != pos and _pgs_weight(p[v], sqrt_weight) * (t - t_visit[v]) == bound:
            if j == 0:
                return v
            j -= 1
    return pos  # unreachable: j < n_tied


@inline_kernel
def _pgs_weight(p_v: float, sqrt_weight: bool) -> float:
    return np.sqrt(p_v) if sqrt_weight else p_v


@inline_kernel
def target_greedy(
    order: VisitOrder,
    p: np.ndarray,
    t_visit: np.ndarray,
    t: int,
    pos: int,
    n_g: int,
    scan: bool,
    sqrt_weight: bool,
    rng: np.random.Generator,
) -> int:
    """PGS: from the visit order by dirt class (P known), or by a scan of ``p`` (``scan``)."""
    if scan:
        return target_pgs_scan(p, t_visit, t, pos, n_g, sqrt_weight, rng)
    return target_pgs(order, t_visit, t, pos, n_g, rng)


@inline_kernel
def _spread(count: np.ndarray, total: int, used: int) -> None:
    """Turn count[x], how many of ``used`` coordinates x_j equal x, into sum_j |x - x_j|.

    ``total`` is sum_j x_j (the sum at x = 0). Going from x to x + 1 adds 1 for each x_j <= x
    and takes 1 for each other x_j. In place, O(len(count)); integers, so exact.
    """
    below = 0  # coordinates at most x
    for x in range(count.shape[0]):
        here = count[x]
        count[x] = total
        below += here
        total += 2 * below - used


@allocating_kernel
def _open_sums(
    graph: Graph, agents: np.ndarray, i: int, include_self: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Per row r and column c of an open grid, sum_j |r - r_j| and sum_j |c - c_j|.

    j runs over the agents that RS sums over (all but i unless ``include_self``); on an open
    grid sum_j d(v^j, v) is the row sum of v's row plus the column sum of v's column. O(n + H
    + W) instead of O(n) per candidate.
    """
    height, width = graph.node_index.shape
    rows = np.zeros(height, dtype=np.int64)
    cols = np.zeros(width, dtype=np.int64)
    row_total, col_total, used = 0, 0, 0
    for j in range(agents.shape[0]):
        if j != i or include_self:
            u = agents[j].position
            r, c = graph.rc[u, 0], graph.rc[u, 1]
            rows[r] += 1
            cols[c] += 1
            row_total += r
            col_total += c
            used += 1
    _spread(rows, row_total, used)
    _spread(cols, col_total, used)
    return rows, cols


@inline_kernel
def _agents_search_less(graph: Graph, agents: np.ndarray, n_samples: int) -> bool:
    """Whether the agents' distance fields take fewer searches than the samples'.

    Only without a distance table (``ccpp_env.core.fields``): an agent's field costs a
    search unless cached (a base's always is).
    """
    if graph.fields.slot.shape[0] == 0:
        return False
    searches = 0
    for j in range(agents.shape[0]):
        searches += graph.fields.slot[agents[j].position] < 0
    return searches < n_samples


@allocating_kernel
def target_repulsive(
    graph: Graph,
    agents: np.ndarray,
    i: int,
    n_rep: int,
    farthest: bool,
    include_self: bool,
    rng: np.random.Generator,
    distinct: bool = False,
) -> int:
    """RS, eq. (6): of N_rep random nodes, the one with the largest sum_j d(v^j(t), v).

    Eq. (6) prints argmin, the text says "longest summative distance"; ``farthest`` (default
    True) follows the text [fix]. Sums run over the other agents unless ``include_self``.
    Samples are drawn with replacement [recon] unless ``distinct``; ties are broken at random.
    ``agents`` is ``World.agents`` (their ``position`` fields are v^j(t)).

    On an open grid the sums come from per-row and per-column sums (``_open_sums``): O(1)
    per candidate, the same integers, so the same choice and the same random draws as the
    sum over the agents, which walled maps (the distance table) keep.
    """
    pos = agents[i].position
    m = graph.p.shape[0]
    best_v, best_score, ties = pos, 0.0, 0
    n_samples = min(n_rep, m - 1) if distinct else n_rep
    drawn = np.empty(n_samples if distinct else 0, dtype=np.int64)
    split = graph.open_grid
    from_agents = not split and _agents_search_less(graph, agents, n_samples)
    if split:
        row_sum, col_sum = _open_sums(graph, agents, i, include_self)
    else:
        row_sum, col_sum = np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64)
    for s in range(n_samples):
        v = random_node(m, pos, rng)
        while distinct and v in drawn[:s]:
            v = random_node(m, pos, rng)
        if distinct:
            drawn[s] = v
        total = 0
        if split:
            total = row_sum[graph.rc[v, 0]] + col_sum[graph.rc[v, 1]]
        else:  # the end put second is the one whose distance field is searched for
            for j in range(agents.shape[0]):
                if j != i or include_self:
                    if from_agents:
                        total += distance(graph, v, agents[j].position)
                    else:
                        total += distance(graph, agents[j].position, v)
        take, best_score, ties = offer(float(total if farthest else -total), best_score, ties, rng)
        if take:
            best_v = v
    return best_v


@inline_kernel
def _learn_theta(theta: float, el: float, alpha: float, learn_zero: bool) -> float:
    """Theta <- (1 - alpha) theta + alpha EL; the first update sets theta = EL; 0 never does."""
    if el > 0.0 or learn_zero:
        return el if np.isnan(theta) else (1.0 - alpha) * theta + alpha * el
    return theta


@inline_kernel
def target_bnps(
    graph: Graph,
    p: np.ndarray,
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
    learn_zero: bool = False,
    learn_always: bool = True,
    scan: bool = False,
    sqrt_weight: bool = False,
) -> tuple[int, float]:
    """BNPS [recon]: the dirtiest neighbour above a learned threshold, else PGS.

    With N = {v : 0 < d(v^i, v) <= d_th}: if theta is set (not NaN) and some v in N has
    EL_t(v) >= theta, take the largest-EL such v (ties random); otherwise take the PGS
    target. theta learns from the target chosen, theta <- (1 - alpha) theta + alpha EL_t
    (the first update sets theta = EL_t; an EL of 0 never sets or updates theta unless
    ``learn_zero``): from every target by default, or only from PGS fallbacks without
    ``learn_always`` (option ``bnps_update="fallback"``). The fallback-only rule locks: a
    theta learned in the first ticks is so small that some neighbour always beats it, BNPS
    never falls back again and theta never moves (``docs/model.md``). EL reads ``p``, the
    planners' rates; ``scan`` and ``sqrt_weight`` choose the PGS fallback (``target_greedy``).

    Returns:
        The target and the (possibly updated) threshold.
    """
    if not np.isnan(theta):
        v, el = dirtiest_neighbour(graph, p, rows, t_visit, t, pos, d_th, rng)
        if v >= 0 and el >= theta:
            if learn_always:
                theta = _learn_theta(theta, el, alpha, learn_zero)
            return v, theta
    v = target_greedy(order, p, t_visit, t, pos, n_g, scan, sqrt_weight, rng)
    return v, _learn_theta(theta, expected_dirt(p[v], t, t_visit[v]), alpha, learn_zero)
