"""Distance fields: d(s, v) for every v of a few sources s, for walled maps too large for a table.

A walled map of more than ``MAX_TABLE_NODES`` nodes keeps no m x m table (it would take
m * m * 2 bytes: 117 GiB at 501 x 501). It keeps a cache of fields instead, each the
breadth-first search from one source, m int16 distances: the bases' fields are pinned, the
others are replaced least recently used first. d(a, b) reads b's field, else a's (d is
symmetric on the undirected grid), else searches from b and keeps that field. The planners
put second the end that stays (a trip's target, the robot's own node, a base), so one search
serves a whole trip: GPG's steps towards a target read its field tick after tick.

A search that a query starts stops early: once it has reached a, it completes the distances
up to 2 (d(a, b) + 1) (a ball around b, its ``radius``): all that a trip from a to b, or a
scan of a's neighbourhood, goes on to read, and room for other robots bound for b. A later
query beyond the radius searches again from b, at least twice as far.

The distances are exact whatever the cache holds: the cache decides only how many searches
run, never a result, so a trial is the same bit for bit with a table or with fields.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ccpp_env.core.jit import kernel

#: The stamp of a pinned field (a base's): never replaced.
PINNED = np.iinfo(np.int64).max
#: The radius of a complete field.
WHOLE = np.iinfo(np.int64).max
#: The longest distance an int16 field holds.
MAX_FIELD_DISTANCE = int(np.iinfo(np.int16).max)
#: What the cache of one map may take, in bytes (each field m * 2 bytes).
FIELD_CACHE_BYTES = 512 * 2**20
#: The fewest unpinned fields a cache holds, memory permitting: the targets of a small fleet
#: and a few searches of the moment (BNPS's neighbourhood, R/RS's samples).
MIN_CACHE_FIELDS = 64


class DistanceFields(NamedTuple):
    """The cache of distance fields of a walled map without a table (empty otherwise).

    Attributes:
        rows: (c, m) int16 d(source[r], v) of each cached field r, -1 beyond its radius.
        source: (c,) int64 the source node of each row, -1 for a free row.
        radius: (c,) int64 every v with d(source[r], v) <= radius[r] is in row r
            (``WHOLE``: every v).
        slot: (m,) int64 the row holding each node's field, -1 if none.
        stamp: (c,) int64 when each row was last read (``PINNED`` for a base's, -1 if free).
        clock: (1,) int64 the count of reads, for the stamps.
        searches: (1,) int64 how many searches have filled a row (the pinned ones included).
        reached: (1,) int64 how many nodes those searches reached in all.
        queue: (m,) int64 the search's scratch queue.
    """

    rows: np.ndarray
    source: np.ndarray
    radius: np.ndarray
    slot: np.ndarray
    stamp: np.ndarray
    clock: np.ndarray
    searches: np.ndarray
    reached: np.ndarray
    queue: np.ndarray

    def __reduce__(self) -> tuple:
        """Pickle the pinned fields only: a copy starts with an otherwise empty cache."""
        pinned = np.flatnonzero(self.stamp == PINNED)
        return _restore, (self.rows.shape, self.rows[pinned], self.source[pinned])

    @property
    def capacity(self) -> int:
        """How many fields the cache holds at once."""
        return int(self.rows.shape[0])


def _restore(shape: tuple[int, int], rows: np.ndarray, sources: np.ndarray) -> DistanceFields:
    fields = empty_fields(*shape)
    k = len(sources)
    fields.rows[:k], fields.source[:k], fields.stamp[:k] = rows, sources, PINNED
    fields.radius[:k] = WHOLE
    fields.slot[sources] = np.arange(k)
    fields.searches[0], fields.reached[0] = k, k * shape[1]
    return fields


def empty_fields(capacity: int = 0, m: int = 0) -> DistanceFields:
    """A cache of ``capacity`` free rows for a map of ``m`` nodes (0, 0: no cache)."""
    return DistanceFields(
        rows=np.zeros((capacity, m), dtype=np.int16),
        source=np.full(capacity, -1, dtype=np.int64),
        radius=np.zeros(capacity, dtype=np.int64),
        slot=np.full(m if capacity else 0, -1, dtype=np.int64),
        stamp=np.full(capacity, -1, dtype=np.int64),
        clock=np.zeros(1, dtype=np.int64),
        searches=np.zeros(1, dtype=np.int64),
        reached=np.zeros(1, dtype=np.int64),
        queue=np.empty(m if capacity else 0, dtype=np.int64),
    )


def cache_capacity(m: int, pinned: int, robots: int) -> int:
    """The rows of a cache for a fleet of ``robots`` on ``m`` nodes with ``pinned`` bases.

    Two fields a robot (its target's and one of the moment), at least ``MIN_CACHE_FIELDS``,
    within ``FIELD_CACHE_BYTES``; never fewer than four beyond the pinned ones.
    """
    wanted = pinned + max(MIN_CACHE_FIELDS, 2 * robots)
    affordable = FIELD_CACHE_BYTES // (2 * m)
    return max(pinned + 4, min(wanted, affordable))


@kernel
def search_into(
    neighbours: np.ndarray,
    source: int,
    row: np.ndarray,
    queue: np.ndarray,
    until: int = -1,
    at_least: int = 0,
) -> tuple[int, int]:
    """Breadth-first search from ``source``: row[v] = d(source, v), -1 where not reached.

    Every node is reached, unless ``until`` >= 0: then the search stops once every v with
    d(source, v) <= max(2 (d(source, until) + 1), at_least) is (the radius).

    Returns:
        (the radius, ``WHOLE`` for a search of every node, or the largest distance found
        when that comes first; the number of nodes reached).
    """
    row[:] = -1
    row[source] = 0
    queue[0] = source
    head, tail = 0, 1
    limit = WHOLE
    while head < tail:
        u = queue[head]
        here = int(row[u])
        if here >= limit:  # every node up to the radius is in the row
            return limit, tail
        head += 1
        if u == until:
            limit = max(2 * (here + 1), at_least)
        for k in range(4):
            w = neighbours[u, k]
            if w >= 0 and row[w] < 0:
                row[w] = here + 1
                queue[tail] = w
                tail += 1
    return (WHOLE if until < 0 else int(row[queue[tail - 1]])), tail


def build_fields(neighbours: np.ndarray, pinned: np.ndarray, capacity: int) -> DistanceFields:
    """A cache of ``capacity`` rows with the fields of the ``pinned`` nodes (the bases).

    Raises:
        ValueError: if a distance could exceed ``MAX_FIELD_DISTANCE`` (a map whose nodes lie
            more than half of it from the first base: d(a, b) <= d(a, base) + d(base, b)).
    """
    m = neighbours.shape[0]
    fields = empty_fields(capacity, m)
    wide = np.empty(m, dtype=np.int64)  # int64 first: a longer distance must not wrap
    for r, node in enumerate(pinned):
        search_into(neighbours, int(node), wide, fields.queue)
        farthest = int(wide.max()) if r == 0 else 0  # the first base bounds every distance
        if 2 * farthest > MAX_FIELD_DISTANCE:
            raise ValueError(
                f"map has walls, {m:,} nodes and a node {farthest:,} moves from the base; a "
                f"walled map without a distance table keeps int16 distance fields, so no node "
                f"may lie more than {MAX_FIELD_DISTANCE // 2:,} moves from the base"
            )
        fields.rows[r] = wide
        fields.source[r], fields.slot[node], fields.stamp[r] = node, r, PINNED
        fields.radius[r] = WHOLE
    fields.searches[0], fields.reached[0] = len(pinned), len(pinned) * m
    return fields


@kernel
def _fill(fields: DistanceFields, neighbours: np.ndarray, node: int, until: int) -> int:
    """Search from ``node`` until ``until`` (``search_into``); the row it fills.

    The row is ``node``'s own (searched again, at least twice as far), else the least
    recently read one (a free one first).
    """
    victim, at_least = fields.slot[node], 0
    if victim >= 0:
        at_least = 2 * fields.radius[victim]
    else:
        victim = 0
        for r in range(fields.stamp.shape[0]):
            if fields.stamp[r] < fields.stamp[victim]:
                victim = r
        old = fields.source[victim]
        if old >= 0:
            fields.slot[old] = -1
    radius, reached = search_into(neighbours, node, fields.rows[victim], fields.queue, until,
                                  at_least)  # fmt: skip
    fields.source[victim], fields.slot[node], fields.radius[victim] = node, victim, radius
    fields.searches[0] += 1
    fields.reached[0] += reached
    return victim


@kernel
def field_distance(fields: DistanceFields, neighbours: np.ndarray, a: int, b: int) -> int:
    """d(a, b) from b's field, else a's, else from a new search from b (until a)."""
    r, other = fields.slot[b], a
    if r < 0 or fields.rows[r, a] < 0:
        r, other = fields.slot[a], b
        if r < 0 or fields.rows[r, b] < 0:
            r, other = _fill(fields, neighbours, b, a), a
    if fields.stamp[r] != PINNED:
        fields.clock[0] += 1
        fields.stamp[r] = fields.clock[0]
    return int(fields.rows[r, other])


def field_from(fields: DistanceFields, neighbours: np.ndarray, node: int) -> np.ndarray:
    """(m,) int64 d(node, v) for every v: its cached field, or a search (not cached)."""
    r = int(fields.slot[node])
    if r >= 0 and fields.radius[r] == WHOLE:
        return fields.rows[r].astype(np.int64)
    row = np.empty(neighbours.shape[0], dtype=np.int64)
    search_into(neighbours, node, row, np.empty(neighbours.shape[0], dtype=np.int64))
    return row
