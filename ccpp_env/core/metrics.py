"""The paper's measures D (eq. 7) and C (eq. 8), accumulated tick by tick per window."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ccpp_env.core.jit import inline_kernel, record_dtype

#: The open window: its length t_e - t_s, sums so far, ticks so far; windows closed.
WINDOW_DTYPE = record_dtype(
    [
        ("length", np.int64),
        ("dirt_sum", np.int64),
        ("energy_sum", np.float64),
        ("ticks", np.int64),
        ("n_closed", np.int64),
    ]
)


class Metrics(NamedTuple):
    """Per-window D and C, kept in a ring of ``D.shape[0]`` windows.

    Attributes:
        window: (1,) ``WINDOW_DTYPE``: ``dirt_sum`` is sum_t sum_v L_t(v) and ``energy_sum``
            sum_t sum_i E_t(i) over the open window.
        D: (capacity,) float64 D of closed window k at ``k % capacity``.
        C: (capacity,) float64 C likewise.
    """

    window: np.ndarray
    D: np.ndarray
    C: np.ndarray


def init_metrics(window: int, capacity: int) -> Metrics:
    """Return empty metrics for windows of ``window`` ticks, with room for ``capacity``."""
    state = np.zeros(1, dtype=WINDOW_DTYPE)
    state["length"] = window
    return Metrics(state, np.zeros(capacity), np.zeros(capacity))


@inline_kernel
def close_window(metrics: Metrics) -> None:
    """Store D and C of the open window, eqs. (7)-(8): sums divided by t_e - t_s."""
    w = metrics.window[0]
    if w.ticks == 0:
        return
    k = w.n_closed % metrics.D.shape[0]
    metrics.D[k] = w.dirt_sum / w.ticks
    metrics.C[k] = w.energy_sum / w.ticks
    w.n_closed += 1
    w.dirt_sum = 0
    w.energy_sum = 0.0
    w.ticks = 0


@inline_kernel
def accumulate_metrics(metrics: Metrics, dirt_total: int, energy_total: float) -> bool:
    """Add one tick's total dirt and fleet energy; return True when a window just closed."""
    w = metrics.window[0]
    w.dirt_sum += dirt_total
    w.energy_sum += energy_total
    w.ticks += 1
    if w.ticks == w.length:
        close_window(metrics)
        return True
    return False
