"""AMTDS and AMTDS/ESC: learning which target decision strategy to use (Sec. 4.4)."""

from __future__ import annotations

import numpy as np

from ccpp_env.core.jit import kernel
from ccpp_env.planning.ties import offer


@kernel
def select_strategy(q: np.ndarray, epsilon: float, rng: np.random.Generator) -> int:
    """Epsilon-greedy choice over Q(s) (Table 1: epsilon = 0.05), greedy ties at random."""
    n = q.shape[0]
    if rng.random() < epsilon:
        return int(rng.random() * n)
    best_s, best, ties = 0, 0.0, 0
    for s in range(n):
        take, best, ties = offer(q[s], best, ties, rng)
        if take:
            best_s = s
    return best_s


@kernel
def trip_reward(dirt: float, energy: float, d_travel: int, energy_aware: bool) -> float:
    """Reward of the strategy that chose a finished trip; NaN means "no update".

    AMTDS/ESC, eq. (14): u = (sum L_t(i) / sum E_t(i)) / d_travel over t0 < t <= t0 + d_travel.
    Plain AMTDS ([2], [recon]): u = sum L_t(i) / d_travel.
    """
    if d_travel == 0:
        return np.nan
    if energy_aware:
        if energy == 0.0:
            return np.nan
        return dirt / energy / d_travel
    return dirt / d_travel


@kernel
def update_q(q: np.ndarray, s: int, u: float, alpha: float) -> None:
    """Q(s) <- (1 - alpha) Q(s) + alpha u, eq. (15) (Table 1: alpha = 0.1)."""
    q[s] = (1.0 - alpha) * q[s] + alpha * u
