"""The BNPS neighbourhood query: the dirtiest node within d_th of an agent.

N = {v : 0 < d(v^i, v) <= d_th} lies inside the Manhattan diamond of radius d_th (walls only
lengthen paths). Nodes are indexed by dirt class and row, columns sorted, so a query visits
the classes from the largest P down and stops as soon as P_c t, the largest EL any node of
class c can have, falls below the best EL found: on the paper's maps the many nodes of the
cleanest class are rarely looked at. When the robots do not know P (``known_p=False``) all
nodes form one class whose bound never stops the query, and EL reads the estimate.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ccpp_env.core.graph import Graph, distance
from ccpp_env.core.jit import inline_kernel
from ccpp_env.planning.ties import offer


class ClassRows(NamedTuple):
    """Nodes grouped by dirt class, then row, sorted by column.

    Attributes:
        class_p: (K,) float64 P of each class, descending (a bound on the P_v it holds).
        offsets: (K, H + 1) int64; class c, row r is ``cols[offsets[c, r]:offsets[c, r + 1]]``.
        cols: (m,) int64 column of each entry.
        nodes: (m,) int64 node of each entry.
    """

    class_p: np.ndarray
    offsets: np.ndarray
    cols: np.ndarray
    nodes: np.ndarray


def build_class_rows(graph: Graph, p: np.ndarray | None) -> ClassRows:
    """Index the nodes of ``graph`` by (class, row, column) of their P_v ``p``.

    ``p=None`` (P unknown): one class, whose bound P_c = inf never ends a query early.
    """
    if p is None:
        class_p, node_class = np.array([np.inf]), np.zeros(graph.p.shape[0], dtype=np.int64)
    else:
        class_p = np.unique(p)[::-1].copy()
        node_class = np.searchsorted(-class_p, -p)
    rows, cols = graph.rc[:, 0], graph.rc[:, 1]
    order = np.lexsort((cols, rows, node_class))
    height = graph.node_index.shape[0]
    counts = np.zeros((len(class_p), height), dtype=np.int64)
    np.add.at(counts, (node_class, rows), 1)
    offsets = np.zeros((len(class_p), height + 1), dtype=np.int64)
    offsets[:, 1:] = np.cumsum(counts, axis=1)
    offsets += np.concatenate(([0], np.cumsum(counts.sum(axis=1))[:-1]))[:, None]
    return ClassRows(class_p, offsets, cols[order].astype(np.int64), order.astype(np.int64))


@inline_kernel
def _first_at_least(cols: np.ndarray, lo: int, hi: int, value: int) -> int:
    while lo < hi:
        mid = (lo + hi) // 2
        if cols[mid] < value:
            lo = mid + 1
        else:
            hi = mid
    return lo


@inline_kernel
def dirtiest_neighbour(
    graph: Graph,
    p: np.ndarray,
    rows: ClassRows,
    t_visit: np.ndarray,
    t: int,
    pos: int,
    d_th: int,
    rng: np.random.Generator,
) -> tuple[int, float]:
    """The largest-EL_t node of N = {v : 0 < d(pos, v) <= d_th}, ties at random.

    EL_t(u) = p[u] (t - t_visit^u) with ``p`` the planners' rates (``Rates.p``); a class's
    bound ``rows.class_p[c]`` is at least the p of every node it holds.

    Returns:
        (node, EL_t of it), or (-1, -1.0) when N is empty.
    """
    r0, c0 = graph.rc[pos, 0], graph.rc[pos, 1]
    height = graph.node_index.shape[0]
    best_v, best, ties = -1, -1.0, 0
    for c in range(rows.class_p.shape[0]):
        if rows.class_p[c] * t < best:
            break  # no node of this or any later class can reach the best EL
        for r in range(max(0, r0 - d_th), min(height - 1, r0 + d_th) + 1):
            reach = d_th - abs(r - r0)
            end = rows.offsets[c, r + 1]
            j = _first_at_least(rows.cols, rows.offsets[c, r], end, c0 - reach)
            while j < end and rows.cols[j] <= c0 + reach:
                u = rows.nodes[j]
                j += 1
                if u == pos or (not graph.open_grid and distance(graph, u, pos) > d_th):
                    continue
                take, best, ties = offer(p[u] * (t - t_visit[u]), best, ties, rng)  # EL_t(u), eq. 2
                if take:
                    best_v = u
    return best_v, best
