"""The patrolled graph G = (V, E): nodes, unit edges and shortest-path distances (Sec. 3.1).

Nodes are the floor cells of a grid map in row-major order. Moves are 4-neighbour. On an open
rectangular grid the shortest-path distance is the Manhattan distance; where walls exist a
breadth-first-search table holds every pairwise distance, and on a walled map of more than
``MAX_TABLE_NODES`` nodes a cache of distance fields (``ccpp_env.core.fields``) gives the same
distances.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ccpp_env.core.fields import (
    DistanceFields,
    build_fields,
    cache_capacity,
    empty_fields,
    field_distance,
    field_from,
    search_into,
)
from ccpp_env.core.jit import allocating_entry, inline_kernel

#: Neighbour slots, in this order: north (row - 1), south, west (col - 1), east.
NEIGHBOUR_OFFSETS = ((-1, 0), (1, 0), (0, -1), (0, 1))

#: Largest walled map whose distance table is built (int16 distances, m * m * 2 bytes, 1.9 GiB);
#: a larger one keeps distance fields (``ccpp_env.core.fields``).
MAX_TABLE_NODES = 32_000


class Graph(NamedTuple):
    """Immutable graph arrays shared by the simulator and the planners.

    Attributes:
        rc: (m, 2) int64 row and column of each node.
        node_index: (H, W) int64 node index of each cell, -1 on walls.
        neighbours: (m, 4) int64 neighbour node per slot of ``NEIGHBOUR_OFFSETS``, -1 if none.
        p: (m,) float64 P_v, the probability that a piece of dirt appears on v in a tick.
        p_grid: (H, W) float64 P_v of each cell, 0 on walls (for scans by coordinates).
        base: node index of the charging base v_base (the first of several).
        open_grid: True when d(u, v) is the Manhattan distance (no walls).
        dist: (m, m) int16 distance table of a walled map of at most ``MAX_TABLE_NODES``
            nodes, else shape (0, 0).
        bases: (k,) int64 node index of every charging base, ``base`` first.
        nearest_base: (m,) int64 the base nearest each node (the lowest index among ties).
        fields: the distance fields of a larger walled map, the bases' pinned (else empty).
            The only arrays of the graph that change: the cache, never a distance.
    """

    rc: np.ndarray
    node_index: np.ndarray
    neighbours: np.ndarray
    p: np.ndarray
    p_grid: np.ndarray
    base: int
    open_grid: bool
    dist: np.ndarray
    bases: np.ndarray
    nearest_base: np.ndarray
    fields: DistanceFields

    def __reduce__(self) -> tuple:
        """A pickle or copy is read-only like the original.

        numba types a read-only array apart from a writable one, so a writable copy would
        compile the whole step again.
        """
        return _frozen_graph, tuple(self)


def _frozen_graph(*fields: object) -> Graph:
    """The graph of ``fields`` with its arrays read-only (the cache of fields excepted)."""
    graph = Graph(*fields)  # type: ignore[arg-type]  # the fields of a Graph, in order
    for name, value in graph._asdict().items():
        if name != "fields" and isinstance(value, np.ndarray):
            value.flags.writeable = False
    return graph


@inline_kernel
def distance(graph: Graph, a: int, b: int) -> int:
    """Return d(a, b), the length of a shortest path between nodes a and b.

    Without a table, b's distance field is searched for if neither end has one cached: pass
    second the end that stays over many calls (a trip's target, a robot's own node).
    """
    if graph.open_grid:
        return abs(graph.rc[a, 0] - graph.rc[b, 0]) + abs(graph.rc[a, 1] - graph.rc[b, 1])
    if graph.dist.shape[0] > 0:
        return int(graph.dist[a, b])
    return field_distance(graph.fields, graph.neighbours, a, b)


@inline_kernel
def within_one_move(graph: Graph, a: int, b: int) -> bool:
    """Whether d(a, b) <= 1 (the same node or neighbours), without a distance query."""
    if a == b:
        return True
    for k in range(4):
        if graph.neighbours[a, k] == b:
            return True
    return False


def distances_from(graph: Graph, node: int) -> np.ndarray:
    """(m,) int64 d(node, v) for every node v (Manhattan, the table's row or a field)."""
    if graph.open_grid:
        return np.abs(graph.rc - graph.rc[node]).sum(axis=1)
    if graph.dist.shape[0] > 0:
        return np.asarray(graph.dist[node], dtype=np.int64)
    return field_from(graph.fields, graph.neighbours, node)


@allocating_entry
def _bfs_table(neighbours: np.ndarray) -> np.ndarray:
    m = neighbours.shape[0]
    table = np.empty((m, m), dtype=np.int16)
    queue = np.empty(m, dtype=np.int64)
    for source in range(m):
        search_into(neighbours, source, table[source], queue)
    return table


def build_graph(
    floor: np.ndarray,
    p_grid: np.ndarray,
    base_rc: tuple[int, int],
    bases_rc: tuple[tuple[int, int], ...] = (),
    robots: int = 1,
) -> Graph:
    """Build the graph of a grid map.

    Args:
        floor: (H, W) bool, True where a node exists.
        p_grid: (H, W) float64 P_v of each cell (ignored on walls).
        base_rc: (row, col) of the charging base (the first).
        bases_rc: (row, col) of every base, ``base_rc`` among them (default: that one only).
        robots: The fleet the graph serves: a walled map without a table caches two distance
            fields a robot (``ccpp_env.core.fields.cache_capacity``).

    Returns:
        The graph, with a distance table if the map has walls and at most
        ``MAX_TABLE_NODES`` nodes, with distance fields if it has more.

    Raises:
        ValueError: if a walled map without a table has a node more than
            ``MAX_FIELD_DISTANCE / 2`` moves from the base (its int16 fields could overflow).
    """
    floor = np.asarray(floor, dtype=bool)
    height, width = floor.shape
    node_index = np.full((height, width), -1, dtype=np.int64)
    rc = np.argwhere(floor).astype(np.int64)
    node_index[rc[:, 0], rc[:, 1]] = np.arange(len(rc))
    neighbours = np.full((len(rc), 4), -1, dtype=np.int64)
    for k, (dr, dc) in enumerate(NEIGHBOUR_OFFSETS):
        r, c = rc[:, 0] + dr, rc[:, 1] + dc
        inside = (r >= 0) & (r < height) & (c >= 0) & (c < width)
        neighbours[inside, k] = node_index[r[inside], c[inside]]
    open_grid = bool(floor.all())
    with_table = not open_grid and len(rc) <= MAX_TABLE_NODES
    dist = _bfs_table(neighbours) if with_table else np.zeros((0, 0), dtype=np.int16)
    p_cells = np.where(floor, np.asarray(p_grid, dtype=np.float64), 0.0)
    p = np.ascontiguousarray(p_cells[rc[:, 0], rc[:, 1]])
    base = int(node_index[base_rc[0], base_rc[1]])
    others = [int(node_index[r, c]) for r, c in bases_rc if (r, c) != tuple(base_rc)]
    bases = np.array([base, *others], dtype=np.int64)
    fields = empty_fields()
    if not open_grid and not with_table:
        fields = build_fields(neighbours, bases, cache_capacity(len(rc), len(bases), robots))
    graph = Graph(rc, node_index, neighbours, p, p_cells, base, open_grid, dist, bases,
                  np.full(len(rc), base, dtype=np.int64), fields)  # fmt: skip
    if len(bases) > 1:
        to_bases = np.stack([distances_from(graph, b) for b in bases])
        graph = graph._replace(nearest_base=bases[np.argmin(to_bases, axis=0)])
    return _frozen_graph(*graph)
