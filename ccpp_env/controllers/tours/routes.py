"""The centralised planner's routes (strategy ``tours``): periodic walks at the bound's rates.

The visit-rate bound (``docs/bounds.md``) visits node v at a rate proportional to sqrt(P_v)
and each node periodically. ``plan_tours`` turns that into routes:

1. **Walks.** The dirty nodes are grouped into tiers of consecutive dirt classes (every
   grouping is tried); each tier gets one closed walk through all its nodes, built by
   nearest-unvisited search over the graph (a step of the walk is one edge).
2. **Periods.** A walk of L_w moves whose nodes carry W_w = sum_v P_v / 2 is swept every T_w
   ticks; it costs L_w / T_w moves per tick and leaves W_w (T_w - 1) dirt (eq. 7, the bound's
   periodic case). Minimising sum_w L_w / T_w subject to sum_w W_w (T_w - 1) = D_target,
   with D_target = (1 - ``tours_margin``) D_req, gives

       T_w = sqrt(L_w / W_w) (D_target + sum_u W_u) / sum_u sqrt(L_u W_u),

   at least 1 and at most ``MAX_PERIOD`` (a huge D_req needs almost no sweeping).

3. **Slots.** A walk swept at sigma_w = L_w / T_w nodes per tick needs ceil(sigma_w) cursors
   (slots), spaced evenly along it and moving at sigma_w / ceil(sigma_w) <= 1 node per tick.
   Each slot is crewed by one robot at a time (``crews.py``); the robots that no slot needs
   stay at the base.

Everything here is fixed by the map, P_v, D_req and the battery: the routes read no dirt.
"""

from __future__ import annotations

import math
from enum import IntEnum
from typing import NamedTuple

import numpy as np

from ccpp_env.core.graph import Graph, distances_from
from ccpp_env.core.jit import allocating_kernel


class Routes(NamedTuple):
    """The centralised planner's routes: its constants (``Static.controller``).

    Attributes:
        walk: (total,) int64 the nodes of every walk, concatenated; within a walk each node
            is a neighbour of the one before, and the last a neighbour of the first.
        walk_start: (n_walks + 1,) int64 where each walk begins in ``walk``.
        walk_speed: (n_walks,) float64 nodes per tick of each of the walk's cursors.
        slot_walk: (n_slots,) int64 the walk of each slot.
        slot_phase: (n_slots,) float64 the slot's position along its walk at tick 0.
        reserve: moves of battery a crew keeps beyond the trip home when a relief is sent.
        far: the largest distance of a node from the base.
    """

    walk: np.ndarray
    walk_start: np.ndarray
    walk_speed: np.ndarray
    slot_walk: np.ndarray
    slot_phase: np.ndarray
    reserve: float
    far: int


class Role(IntEnum):
    """What a robot of the ``tours`` planner is doing."""

    AT_BASE = 0  #: charging, or charged and kept at the base
    RELIEF = 1  #: on its way to meet a slot's cursor, or waiting for it
    CREW = 2  #: on a slot's cursor
    HOMING = 3  #: on its way home to charge


class Crews(NamedTuple):
    """The state of the ``tours`` planner (``Episode.controller``).

    Attributes:
        crew: (n_slots,) int64 the robot on each slot's cursor (-1: none).
        relief: (n_slots,) int64 the robot on its way to take the slot over (-1: none).
        meet_tick: (n_slots,) int64 the tick the cursor reaches the relief's meeting node.
        meet_node: (n_slots,) int64 where the relief waits.
        relief_battery: (n_slots,) float64 the relief's battery when it reaches the meeting
            node: its battery when it left the base less B_cons per move of the way.
        crew_battery: (n_slots,) float64 the crew's battery when it took the slot over.
        crew_since: (n_slots,) int64 the tick it took the slot over (its meeting tick).
        role: (n,) int64 each robot's ``Role``.
        slot: (n,) int64 each robot's slot (-1: none).
        search: (n_slots, 3) int64 each slot's last meeting search (``meeting``):
            its departure tick (-1: none yet), the last tick it looked at, and the cursor's
            steps it counted. A fact about the routes alone: no state of the episode makes
            it stale.
    """

    crew: np.ndarray
    relief: np.ndarray
    meet_tick: np.ndarray
    meet_node: np.ndarray
    relief_battery: np.ndarray
    crew_battery: np.ndarray
    crew_since: np.ndarray
    role: np.ndarray
    slot: np.ndarray
    search: np.ndarray


def init_crews(n_slots: int, n_agents: int) -> Crews:
    """Tick 0: every robot at the base, no slot crewed."""
    return Crews(
        crew=np.full(n_slots, -1, dtype=np.int64),
        relief=np.full(n_slots, -1, dtype=np.int64),
        meet_tick=np.zeros(n_slots, dtype=np.int64),
        meet_node=np.zeros(n_slots, dtype=np.int64),
        relief_battery=np.zeros(n_slots),
        crew_battery=np.zeros(n_slots),
        crew_since=np.zeros(n_slots, dtype=np.int64),
        role=np.zeros(n_agents, dtype=np.int64),
        slot=np.full(n_agents, -1, dtype=np.int64),
        search=np.full((n_slots, 3), -1, dtype=np.int64),
    )


@allocating_kernel
def closed_walk(neighbours: np.ndarray, member: np.ndarray, start: int) -> np.ndarray:
    """A closed walk from ``start`` through every node with ``member`` set.

    From where it is, the walk goes along a shortest path to the nearest member not yet on
    it (breadth-first, neighbours tried from the direction of the last step on, so that it
    sweeps straight lines), and at the end back towards ``start``. The returned walk stops
    one step before ``start``: it is cyclic, each entry a neighbour of the one before.
    """
    m = neighbours.shape[0]
    todo = member.copy()
    todo[start] = False
    left = int(todo.sum())
    walk = np.empty(max(16, 2 * m), dtype=np.int64)
    n = 0
    walk[n] = start
    n += 1
    seen = np.zeros(m, dtype=np.int64)  # stamp of the search that reached the node
    parent = np.full(m, -1, dtype=np.int64)
    queue = np.empty(m, dtype=np.int64)
    path = np.empty(m, dtype=np.int64)
    pos, direction, stamp = start, 0, 0
    while True:
        stamp += 1
        seen[pos] = stamp
        queue[0] = pos
        head, tail, found = 0, 1, -1
        while head < tail and found < 0:
            u = queue[head]
            head += 1
            for j in range(4):
                k = (direction + j) % 4
                w = neighbours[u, k]
                if w < 0 or seen[w] == stamp:
                    continue
                seen[w] = stamp
                parent[w] = u
                queue[tail] = w
                tail += 1
                if (left > 0 and todo[w]) or (left == 0 and w == start):
                    found = w
                    break
        if found < 0:  # a member cannot be reached (the caller checks connectivity)
            break
        steps, u = 0, found
        while u != pos:
            path[steps] = u
            steps += 1
            u = parent[u]
        for s in range(steps - 1, -1, -1):
            u = path[s]
            if n == walk.shape[0]:
                bigger = np.empty(2 * n, dtype=np.int64)
                bigger[:n] = walk[:n]
                walk = bigger
            walk[n] = u
            n += 1
            if todo[u]:
                todo[u] = False
                left -= 1
        last, before = path[0], path[1] if steps > 1 else pos
        for k in range(4):
            if neighbours[before, k] == last:
                direction = k
        pos = found
        if found == start:
            n -= 1  # the walk is cyclic: drop the return onto start
            break
    if n == 1 and neighbours[start].max() >= 0:  # one node: step off and back
        for k in range(4):
            if neighbours[start, k] >= 0:
                walk[1] = neighbours[start, k]
                n = 2
                break
    return walk[:n].copy()


class TourPlan(NamedTuple):
    """What ``plan_tours`` decided, for the docs, the tests and ``Routes``.

    Attributes:
        tiers: the dirt probabilities of each walk's classes.
        lengths: L_w, moves of each walk.
        weights: W_w = sum over the walk's nodes of P_v / 2.
        periods: T_w, ticks between two sweeps of a node of the walk.
        slots: the cursors of each walk.
        moves_per_tick: sum_w L_w / T_w, the planned sweeping moves per tick.
        planned_dirt: sum_w W_w (T_w - 1), the mean dirt the sweeps leave.
        robots_needed: robots that keep every slot crewed (an estimate: each shift goes out
            and back over the walk's mean distance from the base, then charges in full).
        routes: the routes themselves.
    """

    tiers: tuple[tuple[float, ...], ...]
    lengths: tuple[int, ...]
    weights: tuple[float, ...]
    periods: tuple[float, ...]
    slots: tuple[int, ...]
    moves_per_tick: float
    planned_dirt: float
    robots_needed: int
    routes: Routes


#: The longest period T_w, in ticks: half the clock's range (``MAX_INTEGER`` / 2). A D_req so
#: large that the requirement holds without sweeping makes T_w huge, or inf (the cursors
#: would stand still, at speed 0); capped, a cursor still moves, at most twice around its
#: walk in the longest run, and its position's arithmetic stays within int64.
MAX_PERIOD = float(2**61)


def _periods(lengths: list[int], weights: list[float], d_target: float) -> list[float]:
    """T_w minimising sum L_w / T_w with sum W_w (T_w - 1) = d_target (module docstring).

    Each T_w lies in [1, ``MAX_PERIOD``].
    """
    total = d_target + sum(weights)
    scale = total / sum(math.sqrt(n * w) for n, w in zip(lengths, weights, strict=True))
    return [
        min(max(1.0, math.sqrt(n / w) * scale), MAX_PERIOD)
        for n, w in zip(lengths, weights, strict=True)
    ]


def _groupings(n_classes: int) -> list[list[range]]:
    """Every split of classes 0..n-1 (sorted by P) into runs of consecutive classes."""
    out = []
    for cuts in range(2 ** max(0, n_classes - 1)):  # bit k - 1: a new run begins at class k
        runs, start = [], 0
        for k in range(1, n_classes):
            if cuts >> (k - 1) & 1:
                runs.append(range(start, k))
                start = k
        runs.append(range(start, n_classes))
        out.append(runs)
    return out


def _start_node(graph: Graph, member: np.ndarray) -> int:
    """The member nearest to the base by grid distance, walls aside (the walk's first node)."""
    nodes = np.flatnonzero(member)
    rc = graph.rc
    gap = np.abs(rc[nodes] - rc[graph.base]).sum(axis=1)
    return int(nodes[int(np.argmin(gap))])


def _robots_needed(
    walks: list[np.ndarray], speeds: list[float], slots: list[int],
    battery: tuple[float, float, float], reserve: float, home: np.ndarray,
) -> int:  # fmt: skip
    b_max, b_cons, k_charge = battery
    total = 0.0
    for walk, speed, k in zip(walks, speeds, slots, strict=True):
        transit = 2.0 * float(home[walk].mean())
        shift_moves = b_max / b_cons - transit - reserve
        if shift_moves <= 0:
            return 10**9  # a shift cannot even reach the walk and come back
        shift = shift_moves / (speed / k)
        cycle = shift + transit + k_charge * b_max
        total += k * cycle / shift
    return math.ceil(total)


def plan_tours(
    graph: Graph,
    d_req: float,
    margin: float,
    reserve: float = 30.0,
    battery: tuple[float, float, float] = (2700.0, 3.0, 1.0),
) -> TourPlan:
    """The routes of the ``tours`` planner on ``graph`` for requirement ``d_req``.

    Every grouping of the dirt classes into tiers is tried and the one with the fewest
    planned moves per tick is kept (its walks are rebuilt for the others only once each).

    Args:
        graph: the graph and its P_v.
        d_req: D_req.
        margin: the sweeps aim at a mean dirt of (1 - margin) D_req.
        reserve: moves of battery a crew keeps beyond the trip home (``Routes.reserve``), at
            most a tenth of a full battery's moves.
        battery: (B_max, B_cons, k_charge), for ``TourPlan.robots_needed``.

    Raises:
        ValueError: if the map has no dirt, or the requirement leaves no dirt to aim at.
    """
    p = np.asarray(graph.p)
    dirty = p > 0.0
    dirty[graph.base] = False  # the base is cleaned by the robots that charge there
    classes = sorted({float(x) for x in p[dirty]}, reverse=True)
    if not classes:
        raise ValueError("strategy='tours' needs a map with dirt (every P_v is 0)")
    d_target = (1.0 - margin) * d_req
    if d_target <= 0.0:
        raise ValueError(
            f"tours_margin={margin} is not valid with d_req={d_req}: the sweeps would aim at "
            "no dirt; use a margin below 1"
        )
    reserve = min(reserve, 0.1 * battery[0] / battery[1])  # at most a tenth of a charge
    walks: dict[tuple[int, ...], np.ndarray] = {}  # each tier's walk, built once
    weight: dict[tuple[int, ...], float] = {}  # W of each tier: sum of P_v / 2 over its nodes
    best: tuple[float, list[tuple[int, ...]], list[float]] | None = None
    for runs in _groupings(len(classes)):
        tiers = [tuple(run) for run in runs]
        for tier in tiers:
            if tier not in walks:
                member = dirty & np.isin(p, [classes[c] for c in tier])
                walks[tier] = closed_walk(graph.neighbours, member, _start_node(graph, member))
                weight[tier] = float(p[member].sum()) / 2.0
        periods = _periods([len(walks[t]) for t in tiers], [weight[t] for t in tiers], d_target)
        cost = sum(len(walks[t]) / period for t, period in zip(tiers, periods, strict=True))
        if best is None or cost < best[0] - 1e-12:
            best = (cost, tiers, periods)
    assert best is not None
    _, tiers, periods = best
    lengths = [len(walks[tier]) for tier in tiers]
    weights = [weight[tier] for tier in tiers]
    speeds = [n / t for n, t in zip(lengths, periods, strict=True)]
    slots = [max(1, math.ceil(s - 1e-9)) for s in speeds]
    home = distances_from(graph, graph.base)
    far = int(home.max())
    slot_walk, slot_phase = [], []
    for w, (n, k) in enumerate(zip(lengths, slots, strict=True)):
        for j in range(k):
            slot_walk.append(w)
            slot_phase.append(n * j / k)
    routes = Routes(
        walk=np.concatenate([walks[tier] for tier in tiers]).astype(np.int64),
        walk_start=np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
        walk_speed=np.array([s / k for s, k in zip(speeds, slots, strict=True)]),
        slot_walk=np.array(slot_walk, dtype=np.int64),
        slot_phase=np.array(slot_phase, dtype=np.float64),
        reserve=float(reserve),
        far=int(far),
    )
    return TourPlan(
        tiers=tuple(tuple(classes[c] for c in tier) for tier in tiers),
        lengths=tuple(lengths),
        weights=tuple(weights),
        periods=tuple(periods),
        slots=tuple(slots),
        moves_per_tick=float(sum(speeds)),
        planned_dirt=float(sum(w * (t - 1.0) for w, t in zip(weights, periods, strict=True))),
        robots_needed=_robots_needed(
            [walks[tier] for tier in tiers], speeds, slots, battery, reserve, home
        ),  # fmt: skip
        routes=routes,
    )
