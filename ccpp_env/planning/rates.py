"""What the robots know of the dirt rates P_v: the map's values, or an estimate they learn.

With ``known_p`` (the paper) the planners read P_v itself. Without, they read an estimate
P^_v built from what the fleet vacuums, pooled over every robot (one shared table). The floor
is clean at tick 0 and a visit takes all of a node's dirt, so the cleanings of v have together
exposed it for exactly t_visit^v ticks, in which F_v pieces appeared: F_v / t_visit^v is the
maximum-likelihood rate, and over the whole floor P_bar = sum_v F_v / sum_v t_visit^v is the
fleet's mean rate per node-tick. Each node's estimate is shrunk towards that mean,

    P^_v = (F_v + kappa P_bar) / (t_visit^v + kappa),

the posterior mean under a Gamma prior of mean P_bar weighing as kappa ticks of watching v
(``rate_prior_ticks``): a node that showed no dirt in its first few ticks is not taken for a
clean one, and the prior's weight fades as the node's exposure grows. A node never cleaned
reads P_bar itself (with kappa = 0 too).

P^_v changes where a node is cleaned (O(n) a tick) and wherever P_bar moves. The table uses
the P_bar of its last refresh, and is refreshed whole (O(m)) when the current P_bar has moved
by more than ``REFRESH`` (1 %) from it: often in the first ticks, rarely once P_bar settles.
Everything built on P (EL, eq. 2; the requirement estimate, eq. 9; GPG; BNPS; PGS) reads this
table as it reads P.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ccpp_env.core.jit import inline_kernel, kernel
from ccpp_env.core.world import World

#: ``Rates.totals`` slots: sum_v F_v, sum_v t_visit^v, the P_bar the table was built with.
FOUND, EXPOSED, MEAN = 0, 1, 2
#: The relative move of P_bar that refreshes the whole table.
REFRESH = 0.01


class Rates(NamedTuple):
    """The dirt rates the planners use.

    Attributes:
        p: (m,) float64 the P_v the planners read: a copy of the graph's when P is known
            (one array type for both cases: numba compiles the planners once), else the
            estimate P^_v (updated in place).
        found: (m,) float64 F_v, the dirt vacuumed on v since tick 0.
        booked: (m,) int64 the last cleaning of v the estimate has counted.
        totals: (3,) float64 at ``FOUND``, ``EXPOSED``, ``MEAN``.

    ``found`` and ``booked`` are empty when P is known.
    """

    p: np.ndarray
    found: np.ndarray
    booked: np.ndarray
    totals: np.ndarray


def known_rates(p: np.ndarray) -> Rates:
    """The map's own P_v."""
    return Rates(np.array(p, dtype=np.float64), np.zeros(0), np.zeros(0, np.int64), np.zeros(3))


def estimated_rates(n_nodes: int) -> Rates:
    """The estimate at tick 0: no dirt found yet, so every node reads 0."""
    return Rates(np.zeros(n_nodes), np.zeros(n_nodes), np.zeros(n_nodes, np.int64), np.zeros(3))


@inline_kernel
def node_rate(found: float, exposed: int, mean: float, prior_ticks: float) -> float:
    """P^_v = (F_v + kappa P_bar) / (t_visit^v + kappa); P_bar for a node never cleaned."""
    if exposed == 0:
        return mean
    return (found + prior_ticks * mean) / (exposed + prior_ticks)


@kernel
def learn_rates(rates: Rates, world: World, t: int, prior_ticks: float) -> None:
    """Book tick t's cleanings into F_v, P_bar and P^_v (see the module docstring).

    Only the first robot on a node vacuums its dirt (the others get 0), so a node cleaned by
    several robots at once is booked once, whatever their order.
    """
    p, found, booked, totals = rates.p, rates.found, rates.booked, rates.totals
    agents = world.agents
    for i in range(agents.shape[0]):
        v = agents[i].position
        if world.t_visit[v] == t and booked[v] != t:
            totals[FOUND] += agents[i].vacuumed
            totals[EXPOSED] += t - booked[v]
            found[v] += agents[i].vacuumed
            booked[v] = t
    mean = totals[FOUND] / totals[EXPOSED] if totals[EXPOSED] > 0 else 0.0  # P_bar now
    if abs(mean - totals[MEAN]) > REFRESH * totals[MEAN]:  # (a first P_bar > 0 too)
        totals[MEAN] = mean
        for v in range(p.shape[0]):
            p[v] = node_rate(found[v], booked[v], mean, prior_ticks)
        return
    for i in range(agents.shape[0]):
        v = agents[i].position
        if booked[v] == t:
            p[v] = node_rate(found[v], t, totals[MEAN], prior_ticks)
