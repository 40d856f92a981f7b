"""Nodes ordered by their last visit within each dirt class, for top-N queries on EL_t.

Within one class (one value of P_v), EL_t(v) = P_v (t - t_visit^v) (eq. 2) orders nodes exactly
as their last visit does, oldest first. Each class keeps
- a pool of the nodes never cleaned since tick 0 (they tie at the largest EL of the class), an
  array with swap-removal so that a uniform member is O(1), and
- a doubly linked list of the other nodes, least recently visited first: a visit moves a node
  to the tail, so the list stays sorted by t_visit and nodes cleaned at the same tick sit
  together.
A class with P_v = 0 keeps all its nodes in the pool for good (their EL is always 0).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ccpp_env.core.jit import inline_kernel, record_dtype

NONE = -1

#: Per node: its class, its index in the pool (-1 once it left), its list neighbours.
NODE_DTYPE = record_dtype(
    [("node_class", np.int64), ("pool_pos", np.int64), ("prev", np.int64), ("next", np.int64)]
)
#: Per class: its weight in the EL ranking (P, or sqrt(P) with ``pgs_weight="sqrt_p"``), its pool
#: segment, and the ends of its list (-1 when empty).
CLASS_DTYPE = record_dtype(
    [
        ("p", np.float64),
        ("pool_start", np.int64),
        ("pool_size", np.int64),
        ("head", np.int64),
        ("tail", np.int64),
    ]
)


class VisitOrder(NamedTuple):
    """Per-class visit order (see the module docstring).

    Attributes:
        nodes: (m,) ``NODE_DTYPE``.
        classes: (K,) ``CLASS_DTYPE``, sorted by P descending.
        pool: (m,) int64 pooled nodes; class c owns ``pool[pool_start:pool_start+pool_size]``.
    """

    nodes: np.ndarray
    classes: np.ndarray
    pool: np.ndarray


def init_visit_order(p: np.ndarray) -> VisitOrder:
    """Return the order at tick 0: every node pooled, as none has been cleaned yet."""
    class_p = np.unique(p)[::-1].copy()
    node_class = np.searchsorted(-class_p, -p).astype(np.int64)
    pool = np.argsort(node_class, kind="stable").astype(np.int64)
    nodes = np.zeros(len(p), dtype=NODE_DTYPE)
    nodes["node_class"] = node_class
    nodes["pool_pos"][pool] = np.arange(len(p))
    nodes["prev"] = NONE
    nodes["next"] = NONE
    counts = np.bincount(node_class, minlength=len(class_p))
    classes = np.zeros(len(class_p), dtype=CLASS_DTYPE)
    classes["p"] = class_p
    classes["pool_start"] = np.concatenate(([0], np.cumsum(counts)[:-1]))
    classes["pool_size"] = counts
    classes["head"] = NONE
    classes["tail"] = NONE
    return VisitOrder(nodes, classes, pool)


@inline_kernel
def record_visit(nodes: np.ndarray, classes: np.ndarray, pool: np.ndarray, v: int) -> None:
    """Move node v to the most recently visited end of its class.

    Args:
        nodes: ``VisitOrder.nodes``.
        classes: ``VisitOrder.classes``.
        pool: ``VisitOrder.pool``.
        v: the node just cleaned.
    """
    node = nodes[v]
    cls = classes[node.node_class]
    if cls.p > 0.0 and cls.tail != v:
        if node.pool_pos >= 0:  # first cleaning since tick 0: leave the pool
            moved = pool[cls.pool_start + cls.pool_size - 1]
            pool[node.pool_pos] = moved
            nodes[moved].pool_pos = node.pool_pos
            node.pool_pos = NONE
            cls.pool_size -= 1
        else:  # unlink; v is not the tail, so its successor exists
            if node.prev == NONE:
                cls.head = node.next
            else:
                nodes[node.prev].next = node.next
            nodes[node.next].prev = node.prev
        node.prev = cls.tail
        node.next = NONE
        if cls.tail == NONE:
            cls.head = v
        else:
            nodes[cls.tail].next = v
        cls.tail = v
