"""Requirement estimation and self-contribution evaluation (Sec. 4.1-4.2, eqs. 9-13)."""

from __future__ import annotations

import numpy as np

from ccpp_env.core.jit import allocating_kernel, kernel
from ccpp_env.planning.strategies import expected_dirt


@allocating_kernel
def estimate_requirement(
    visited_list: np.ndarray,
    n_visited: int,
    p: np.ndarray,
    t_visit: np.ndarray,
    t: int,
    n_range: int,
    rng: np.random.Generator,
    distinct: bool = True,
    restore: bool = False,
) -> float:
    """EV_t^i, eq. (9): mean EL_t over N_range nodes sampled from those agent i visited.

    With ``distinct`` [recon, default] the sample has N_range distinct nodes (all of them when
    fewer were visited): ``visited_list[:n_visited]`` is shuffled in place by a partial
    Fisher-Yates draw, and put back in order afterwards with ``restore`` (for onlookers such as
    observations, which must not change what the agent itself samples next). Otherwise N_range
    draws with replacement.
    """
    if n_visited == 0:
        return 0.0
    total = 0.0
    if not distinct:
        for _ in range(n_range):
            v = visited_list[int(rng.random() * n_visited)]
            total += expected_dirt(p[v], t, t_visit[v])
        return total / n_range
    k = min(n_range, n_visited)
    swapped = np.empty(k if restore else 0, dtype=np.int64)
    for j in range(k):
        r = j + int(rng.random() * (n_visited - j))
        v = visited_list[r]
        visited_list[r] = visited_list[j]
        visited_list[j] = v
        total += expected_dirt(p[v], t, t_visit[v])
        if restore:
            swapped[j] = r
    for j in range(k - 1, -1, -1) if restore else range(0):
        r = swapped[j]
        visited_list[j], visited_list[r] = visited_list[r], visited_list[j]
    return total / k


@kernel
def requirement_met(ev: float, n_nodes: int, d_req: float, scale_to_total: bool) -> bool:
    """Whether agent i estimates D <= D_req from EV (Sec. 4.1).

    D_req is a total over all nodes and EV a per-node mean, so by default [fix] the test is
    |V| EV < D_req; ``scale_to_total=False`` compares EV < D_req literally, as printed.
    """
    if scale_to_total:
        return n_nodes * ev < d_req
    return ev < d_req


@kernel
def past_rates(recent: np.ndarray, count: int, t_s: int, t_l: int) -> tuple[float, float]:
    """U_s and U_l, eq. (10): dirt vacuumed per tick over the last T_s and T_l recorded ticks.

    ``recent`` is a ring of length T_l holding the last ``count`` (capped at T_l) per-tick
    amounts; by default [fix] only moving ticks are recorded (see ``contribution_ticks``).
    """
    u_s = 0.0
    u_l = 0.0
    for back in range(1, min(count, t_l) + 1):
        amount = recent[(count - back) % t_l]
        u_l += amount
        if back <= t_s:
            u_s += amount
    return u_s / t_s, u_l / t_l


@kernel
def importance(u_s: float, u_f: float, u_l: float) -> float:
    """Imp^i(t), eq. (12), with the case U_l = 0 tested first."""
    if u_l == 0.0:
        return 0.0
    if u_s + u_f <= u_l:
        return (u_s + u_f) / u_l
    return 1.0


@kernel
def action_probability(imp: float) -> float:
    """P_act^i(t) = 1 - Imp^i(t), eq. (13)."""
    return 1.0 - imp
