"""Dirt accumulation, eq. (1), exact in distribution without a per-node loop per tick.

Each node v gains one piece of dirt per tick with probability P_v, independently. Group the
nodes by their P (a "class" of n nodes with probability p). In one tick the class gains
K ~ Binomial(n, p) pieces on a uniform random K-subset of its nodes, independently of other
ticks: that is exactly the joint law of n independent Bernoulli(p) trials. The ticks with
K >= 1 are a Bernoulli process with q = 1 - (1 - p)^n, so the gap to the next such tick is
Geometric(q). Per class we therefore keep the next tick with dirt; at that tick we draw K
from its distribution given K >= 1 (a precomputed table) and K distinct nodes by a partial
Fisher-Yates shuffle. The cost is O(1) per piece of dirt and O(K classes) per tick.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ccpp_env.core.jit import inline_kernel, record_dtype

# Indices into DirtState.counters.
ARRIVED = 0  #: pieces of dirt that appeared so far
VACUUMED = 1  #: pieces cleaned so far
REMAINING = 2  #: pieces on the floor now, sum_v L_t(v)

#: Per class of nodes with one P > 0: where its nodes and count table are, its next dirt tick.
SOURCE_DTYPE = record_dtype(
    [
        ("p", np.float64),  # P_v of the class
        ("log_none", np.float64),  # log (1 - q) = n log(1 - p): no dirt in the class in a tick
        ("start", np.int64),  # the class's nodes are class_nodes[start:start + n_nodes]
        ("n_nodes", np.int64),
        ("cdf_start", np.int64),  # P(K <= k | K >= 1) is cdf[cdf_start + k - 1]
        ("cdf_len", np.int64),
        ("next_tick", np.int64),  # the next tick at which the class gains dirt
    ]
)

#: Tail mass of the count distribution below which the table stops (double precision).
_CDF_TAIL = 1e-16


class DirtState(NamedTuple):
    """Dirt on the graph.

    Attributes:
        amount: (m,) int64 L_t(v), the pieces of dirt now on each node.
        sources: (K,) ``SOURCE_DTYPE``, one per distinct P_v > 0.
        class_nodes: (m',) int64 the nodes with P_v > 0, grouped by class (order varies).
        cdf: float64 the count tables of all classes, back to back.
        counters: (3,) int64 at ``ARRIVED``, ``VACUUMED``, ``REMAINING``.
    """

    amount: np.ndarray
    sources: np.ndarray
    class_nodes: np.ndarray
    cdf: np.ndarray
    counters: np.ndarray


@inline_kernel
def sample_gap(log_none: float, rng: np.random.Generator) -> int:
    """Ticks until the next success of a Bernoulli process with log(1 - q) = ``log_none``.

    Geometric(q) on {1, 2, ...}: P(gap > k) = P(1 - U <= (1 - q)^k) = (1 - q)^k, U ~ U[0, 1).
    """
    if log_none == -np.inf:
        return 1
    gap = 1.0 + math.floor(math.log1p(-rng.random()) / log_none)
    return int(min(gap, 2.0**61))


def count_table(n: int, p: float) -> np.ndarray:
    """P(K <= k | K >= 1) for k = 1, 2, ... with K ~ Binomial(n, p), until the tail is < 1e-16."""
    if p >= 1.0:  # every node, every tick: K = n
        return np.concatenate([np.zeros(n - 1), [1.0]])
    log_none = n * math.log1p(-p)
    log_q = math.log(-math.expm1(log_none))
    cdf = []
    total = 0.0
    for k in range(1, n + 1):
        log_pmf = (
            math.lgamma(n + 1) - math.lgamma(k + 1) - math.lgamma(n - k + 1)
            + k * math.log(p) + (n - k) * math.log1p(-p) - log_q
        )  # fmt: skip
        total += math.exp(log_pmf)
        cdf.append(min(total, 1.0))
        if 1.0 - total < _CDF_TAIL:
            break
    cdf[-1] = 1.0
    return np.array(cdf)


def init_dirt(p: np.ndarray, rng: np.random.Generator, start_tick: int = 0) -> DirtState:
    """Return a clean graph whose first pieces of dirt fall after ``start_tick``."""
    values = np.unique(p[p > 0.0])[::-1]
    sources = np.zeros(len(values), dtype=SOURCE_DTYPE)
    class_nodes = []
    tables = []
    start = cdf_start = 0
    for c, value in enumerate(values):
        nodes = np.flatnonzero(p == value)
        table = count_table(len(nodes), float(value))
        source = sources[c]
        source["p"] = value
        source["log_none"] = len(nodes) * math.log1p(-value) if value < 1.0 else -np.inf
        source["start"], source["n_nodes"] = start, len(nodes)
        source["cdf_start"], source["cdf_len"] = cdf_start, len(table)
        source["next_tick"] = start_tick + sample_gap(float(source["log_none"]), rng)
        class_nodes.append(nodes)
        tables.append(table)
        start += len(nodes)
        cdf_start += len(table)
    return DirtState(
        amount=np.zeros(len(p), dtype=np.int64),
        sources=sources,
        class_nodes=np.concatenate([np.zeros(0, dtype=np.int64), *class_nodes]),
        cdf=np.concatenate([np.zeros(0), *tables]),
        counters=np.zeros(3, dtype=np.int64),
    )


@inline_kernel
def arrive_dirt(dirt: DirtState, t: int, rng: np.random.Generator) -> int:
    """Add the pieces of dirt that appear at tick t (eq. 1, second case); return their count."""
    count = 0
    for c in range(dirt.sources.shape[0]):
        source = dirt.sources[c]
        if source.next_tick != t:
            continue
        u = rng.random()
        k = 1
        while dirt.cdf[source.cdf_start + k - 1] <= u and k < source.cdf_len:
            k += 1
        start, n_nodes = source.start, source.n_nodes
        for j in range(k):  # partial Fisher-Yates: k distinct uniform nodes of the class
            r = j + int(rng.random() * (n_nodes - j))
            v = dirt.class_nodes[start + r]
            dirt.class_nodes[start + r] = dirt.class_nodes[start + j]
            dirt.class_nodes[start + j] = v
            dirt.amount[v] += 1
        count += k
        source.next_tick = t + sample_gap(source.log_none, rng)
    dirt.counters[ARRIVED] += count
    dirt.counters[REMAINING] += count
    return count


@inline_kernel
def vacuum(amount: np.ndarray, counters: np.ndarray, v: int) -> int:
    """Clean node v (eq. 1, first case: L_t(v) = 0); return the pieces vacuumed.

    Args:
        amount: ``DirtState.amount``.
        counters: ``DirtState.counters``.
        v: the node.
    """
    pieces = amount[v]
    amount[v] = 0
    counters[VACUUMED] += pieces
    counters[REMAINING] -= pieces
    return pieces
