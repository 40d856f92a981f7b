"""Lower bounds on the energy any controller needs to keep a floor within D_req.

The paper's goal is to minimise C subject to D <= D_req. These bounds say how far that can
go at all: no controller in their class has a long-run mean C below ``c_min`` while its
long-run mean D stays at or below D_req. ``docs/bounds.md`` derives each one; in short:

- ``visit_rate``: a node v cleaned at a long-run rate of f_v cleanings per tick holds at least
  P_v (1 / f_v - 1) / 2 dirt on average (equality for periodic visits, under the package's
  tick order), and each cleaning by a moving agent costs one move, B_cons energy. Minimising
  the moves subject to the dirt gives f_v proportional to sqrt(P_v) and
  C_min = B_cons (sum_v sqrt(P_v))^2 / (2 (D_req + sum_v P_v / 2)), the visit-rate relaxation
  of ``docs/model.md`` (with the tick order's P_v / 2 per node; f_v <= 1 is kept).
- ``base_trips``: also every battery cycle leaves the base and comes back within
  M = B_max / B_cons moves, so a cycle that goes beyond ring k (the nodes at distance k from
  the base) crosses ring k twice; the visits of each ring must be at least
  2 / (M - 2k - 1) times those beyond it. An exact recursion over the rings solves it.
- ``standing=True`` (``visit_rate`` only): agents may also stand still off the base, where
  they keep their node clean for free (the env's move mode allows it, the paper's agents
  never do): up to n nodes cost nothing, within the fleet's time (moving, charging and
  standing share the n agents).

Both classes assume C counts only the moves (eq. 8), so nothing here depends on the
strategy, the regime or the number of decisions.
"""

from __future__ import annotations

import functools
import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from ccpp_env.checks import check_bool, check_choice, check_int, check_number
from ccpp_env.config import ModelConfig
from ccpp_env.maps.grid_map import GridMap
from ccpp_env.maps.spec import MapSpec, resolve_map, resolve_requirement

#: The bounds ``energy_lower_bound`` derives, loosest first.
BOUND_KINDS = ("visit_rate", "base_trips")


@dataclass(frozen=True, eq=False)
class EnergyBound:
    """A lower bound on the energy per tick that keeps a map within D_req.

    Attributes:
        kind: which bound (``BOUND_KINDS``).
        map_name: the map's name.
        d_req: D_req, the requirement on the mean total dirt.
        n_agents: n, the fleet size.
        c_min: C_min, the bound: no controller of the class has a lower long-run mean C
            with D <= D_req.
        c_reference: C_ref = n B_cons / (1 + k_charge B_cons), the energy without rest.
        visit_rates: (m,) f_v of every node (``GridMap`` node order), cleanings per tick, of
            the relaxation's optimum; 1 on the nodes agents stand on (``standing``).
        standing: whether agents may stand still off the base.
        standing_nodes: how many nodes have an agent standing on them at the optimum.
    """

    kind: str
    map_name: str
    d_req: float
    n_agents: int
    c_min: float
    c_reference: float
    visit_rates: npt.NDArray[np.float64]
    standing: bool = False
    standing_nodes: int = 0

    @property
    def max_saving(self) -> float:
        """1 - C_min / C_ref: the most any controller of the class can save."""
        return 1.0 - self.c_min / self.c_reference

    @property
    def feasible(self) -> bool:
        """Whether the bound leaves room: C_min <= C_ref (else no fleet of n keeps D_req)."""
        return self.c_min <= self.c_reference

    def fraction_reached(self, saving: float) -> float:
        """How much of the possible saving ``saving`` (1 - C / C_ref) reaches."""
        return saving / self.max_saving

    def reached_within(
        self, saving: float, saving_se: float, d_mean: float
    ) -> tuple[float, float] | None:
        """(``fraction_reached``, its standard error) of a score with mean D ``d_mean``.

        None where ``d_mean`` exceeds D_req: the bound holds only within the requirement.
        """
        if d_mean > self.d_req:
            return None
        return self.fraction_reached(saving), saving_se / self.max_saving

    def __repr__(self) -> str:
        return (
            f"EnergyBound(kind={self.kind!r}, map={self.map_name!r}, d_req={self.d_req:g}, "
            f"n_agents={self.n_agents}, c_min={self.c_min:.4f}, "
            f"c_reference={self.c_reference:g}, max_saving={self.max_saving:.1%})"
        )


def energy_lower_bound(
    map_name: str | GridMap | MapSpec = "b",
    d_req: float | None = None,
    n_agents: int = 20,
    *,
    kind: str = "visit_rate",
    standing: bool = False,
    config: ModelConfig | None = None,
    map_options: Mapping[str, Any] | None = None,
) -> EnergyBound:
    """The least long-run energy per tick with which ``n_agents`` keep a map within D_req.

    Args:
        map_name: a paper map's name (built with ``map_options``), a ``GridMap`` or a
            ``MapSpec``.
        d_req: D_req; by default the map's (a property of the floor: other fleet sizes
            keep it).
        n_agents: n, the fleet size (C_ref and, with ``standing``, the standing agents).
        kind: ``visit_rate`` or ``base_trips`` (tighter: every battery cycle starts and ends
            at the base).
        standing: allow agents to stand still off the base (``visit_rate`` only).
        config: the model's parameters (B_cons, B_max, k_charge); by default the paper's.
        map_options: options of a paper map's layout (``get_map``).

    Raises:
        ValueError: on a bad argument, a map without D_req when none is given, or (for
            ``base_trips``) a dirty node a battery cycle cannot reach.
    """
    check_choice("kind", kind, BOUND_KINDS)
    check_bool("standing", standing)
    check_int("n_agents", n_agents, 1)
    if standing and kind != "visit_rate":
        raise ValueError(f"standing=True applies to kind='visit_rate', not kind={kind!r}")
    grid = resolve_map(map_name, map_options=map_options)
    config = config if config is not None else ModelConfig(n_agents=n_agents)
    if config.n_agents != n_agents:
        raise ValueError(f"n_agents={n_agents} differs from config.n_agents={config.n_agents}")
    if config.heterogeneous and (standing or kind != "visit_rate"):
        raise ValueError(
            f"kind={kind!r}, standing={standing} is not valid for a fleet of different "
            "batteries: only kind='visit_rate' without standing covers one"
        )
    if d_req is None:
        d_req = resolve_requirement(config.d_req, grid)
    if d_req is None:
        raise ValueError(f"d_req=None: map {grid.name!r} has no D_req; give d_req (> 0)")
    check_number("d_req", d_req, minimum=0, above=True)
    p = grid.p.astype(float)
    parked = np.zeros(p.size, dtype=bool)
    if kind == "visit_rate":
        rates = _visit_rates(p, d_req)
        if standing:
            rates, parked = _with_standing(p, d_req, n_agents, config)
    else:
        rates = np.maximum(_ring_rates(p, ring_of(grid), d_req, config), 0.0)
        floor = _visit_rates(p, d_req)  # both bound C: the larger one holds too
        if floor.sum() > rates.sum():
            rates = floor
    moves = float(rates[~parked].sum())
    return EnergyBound(
        kind=kind, map_name=grid.name, d_req=float(d_req), n_agents=n_agents,
        c_min=cheapest_energy(config, moves), c_reference=config.c_reference, visit_rates=rates,
        standing=standing, standing_nodes=int(parked.sum()),
    )  # fmt: skip


def cheapest_energy(config: ModelConfig, moves: float) -> float:
    """The least energy per tick for ``moves`` moves per tick by the fleet of ``config``.

    One battery type: B_cons moves. Robots of different batteries: the cheapest moves first,
    robot i making at most 1 / (1 + k_charge^i B_cons^i) moves per tick (it charges
    k_charge^i B_cons^i ticks per move); moves beyond the fleet's capacity are priced at the
    dearest robot's B_cons, so the value stays a lower bound.
    """
    robots = config.robot_batteries()
    if not config.heterogeneous:
        return robots[0][1] * moves
    energy, left = 0.0, moves
    for _, b_cons, k_charge in sorted(robots, key=lambda robot: robot[1]):
        share = min(left, 1.0 / (1.0 + k_charge * b_cons))
        energy, left = energy + b_cons * share, left - share
    return energy + max(left, 0.0) * max(b for _, b, _ in robots)


def protocol_bound(
    map_name: str | GridMap | MapSpec, d_req: float | None = None, n_agents: int = 20
) -> EnergyBound:
    """The scoring protocol's yardstick: the bound every controller of the env obeys.

    ``visit_rate`` with ``standing=True`` (the env's move mode may stand robots still), so
    no score, scripted or learned, can pass it; a controller's ``bound_fraction`` is its
    saving over this bound's ``max_saving``.
    """
    return energy_lower_bound(map_name, d_req, n_agents, standing=True)


@functools.cache
def scored_bound(map_name: str | MapSpec, d_req: float | None, n_agents: int) -> EnergyBound | None:
    """``protocol_bound`` of a map scored under ``d_req`` (cached; None without one)."""
    return protocol_bound(map_name, d_req, n_agents) if d_req else None


def ring_of(grid: GridMap) -> npt.NDArray[np.int64]:
    """(m,) each node's distance from the base (breadth-first, around walls); -1 if cut off."""
    index, rc = grid.node_index, grid.node_rc
    height, width = index.shape
    ring = np.full(grid.n_nodes, -1, dtype=np.int64)
    ring[grid.base_node] = 0
    queue = deque([grid.base_node])
    while queue:
        node = queue.popleft()
        row, col = rc[node]
        for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1)):
            r, c = row + dr, col + dc
            if 0 <= r < height and 0 <= c < width and index[r, c] >= 0 and ring[index[r, c]] < 0:
                ring[index[r, c]] = ring[node] + 1
                queue.append(index[r, c])
    return ring


def _visit_rates(p: npt.NDArray[np.float64], d_req: float) -> npt.NDArray[np.float64]:
    """The least total f subject to sum_v P_v (1 / f_v - 1) / 2 <= d_req and 0 < f_v <= 1.

    Lagrange: f_v = min(1, sqrt(nu P_v)); the nodes that reach 1 are the dirtiest, so the
    capped set is a prefix of the nodes by decreasing P and one pass over it finds nu.
    """
    order = np.argsort(-p, kind="stable")
    sorted_p = p[order]
    sorted_p = sorted_p[sorted_p > 0]
    root = np.sqrt(sorted_p)
    tail_root = np.cumsum(root[::-1])[::-1]  # sum of sqrt(P) over nodes capped after this one
    tail_p = np.cumsum(sorted_p[::-1])[::-1]
    rates = np.zeros(p.size)
    for capped in range(sorted_p.size):
        # the free nodes capped.. satisfy sum sqrt(P) / (2 sqrt(nu)) - sum P / 2 = d_req
        sqrt_nu = tail_root[capped] / (2.0 * (d_req + tail_p[capped] / 2.0))
        if sqrt_nu * root[capped] <= 1.0:
            rates[order[:capped]] = 1.0
            rates[order[capped : sorted_p.size]] = sqrt_nu * root[capped:]
            return rates
    rates[order[: sorted_p.size]] = 1.0  # only reached if d_req were 0
    return rates


def _with_standing(
    p: npt.NDArray[np.float64], d_req: float, n_agents: int, config: ModelConfig
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.bool_]]:
    """``_visit_rates`` when agents may stand on up to n nodes, within the fleet's time.

    Standing on the q dirtiest nodes is best for every q (``docs/bounds.md``). A fleet that
    stands on s nodes on average and moves C / B_cons times a tick needs
    s + (1 + k_charge B_cons) C / B_cons <= n agents, i.e. s <= n (1 - C / C_ref); a
    fractional s rounds up to q = ceil(s), which can only lower C, so the bound is the least
    C(q) over the q with q - 1 < n (1 - C(q) / C_ref).
    """
    order = np.argsort(-p, kind="stable")
    best_rates, best_parked = _visit_rates(p, d_req), np.zeros(p.size, dtype=bool)
    best = best_rates.sum()
    for q in range(1, min(n_agents, int((p > 0).sum())) + 1):
        parked = np.zeros(p.size, dtype=bool)
        parked[order[:q]] = True
        free = np.where(parked, 0.0, p)
        rates = _visit_rates(free, d_req)
        moves = rates.sum()
        if q - 1 < n_agents * (1.0 - config.b_cons * moves / config.c_reference) and moves < best:
            best, best_rates, best_parked = moves, rates, parked
    return np.where(best_parked, 1.0, best_rates), best_parked


def ring_program(
    root_p: npt.NDArray[np.float64], moves_per_cycle: int
) -> tuple[float, npt.NDArray[np.float64]]:
    """The least sum_d Q_d^2 / pi_d over shares pi of the visits per ring, within the trips.

    ``root_p[d]`` is Q_d = sum of sqrt(P_v) over ring d (ring 0 is the base). The shares
    satisfy pi_k >= c_k sum_{d>k} pi_d with c_0 = 1 / (M - 1) and c_k = 2 / (M - 2k - 1):
    the constraints nest, so the least value over rings >= k is v_k = (Q_k + sqrt(v_{k+1}))^2
    when ring k's free share Q_k / (Q_k + sqrt(v_{k+1})) meets its bound, and
    Q_k^2 / x + v_{k+1} / (1 - x) at x = c_k / (1 + c_k) when it does not.
    Returns (v_0, pi).
    """
    last = len(root_p) - 1
    if 2 * last > moves_per_cycle:
        raise ValueError(
            f"a node at distance {last} from the base is out of reach: a battery cycle "
            f"has at most {moves_per_cycle} moves (B_max / B_cons)"
        )
    value = root_p[last] ** 2
    share = np.zeros(len(root_p))  # ring k's share of the visits of rings >= k
    share[last] = 1.0
    for k in range(last - 1, -1, -1):
        bound = 1.0 / (moves_per_cycle - 1) if k == 0 else 2.0 / (moves_per_cycle - 2 * k - 1)
        least = bound / (1.0 + bound)
        outer = math.sqrt(value)
        free = root_p[k] / (root_p[k] + outer) if root_p[k] + outer > 0 else 0.0
        if free >= least:
            value, share[k] = (root_p[k] + outer) ** 2, free
        else:
            value, share[k] = root_p[k] ** 2 / least + value / (1.0 - least), least
    pi = np.empty(len(root_p))
    remaining = 1.0
    for k in range(len(root_p)):
        pi[k] = remaining * share[k]
        remaining -= pi[k]
    return float(value), pi


def _ring_rates(
    p: npt.NDArray[np.float64], ring: npt.NDArray[np.int64], d_req: float, config: ModelConfig
) -> npt.NDArray[np.float64]:
    """The ``base_trips`` optimum's visit rates.

    The visits per ring come from ``ring_program``; within a ring they are proportional to
    sqrt(P_v) (spread evenly over a ring without dirt).
    """
    if np.any((ring < 0) & (p > 0)):
        raise ValueError("a dirty node is cut off from the base: no agent can clean it")
    reached = ring >= 0
    root = np.sqrt(p)
    root_p = np.bincount(ring[reached], weights=root[reached]).astype(np.float64)
    if not root_p.any():
        return np.zeros(p.size)  # a clean floor needs no visit
    root_p = root_p[: np.nonzero(root_p)[0].max() + 1]  # rings past the last dirt need no visit
    reached &= ring < len(root_p)
    b_max, b_cons, _ = config.robot_batteries()[0]  # one battery type (checked by the caller)
    moves_per_cycle = int(b_max // b_cons)
    value, pi = ring_program(root_p, moves_per_cycle)
    total = value / (2.0 * (d_req + p.sum() / 2.0))  # G: the dirt sum_d Q_d^2 / (2 G pi_d)
    rates = np.zeros(p.size)
    sizes = np.bincount(ring[reached])
    for d, (q, share) in enumerate(zip(root_p, pi, strict=True)):
        members = reached & (ring == d)
        if q > 0:
            rates[members] = total * share * root[members] / q
        else:
            rates[members] = total * share / sizes[d]
    return rates
