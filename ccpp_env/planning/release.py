"""The ``release`` regime: a charged robot stays at the base while the floor needs no more.

At its Wait test (a full charge, or the end of a hold) a robot at the base estimates D_t and
leaves only if the estimate exceeds (1 - ``release_margin``) D_req and no robot has left the
base in the last ``release_gap`` ticks (the robots at the base pool their leaving times).
Otherwise it rests T_wait ticks and tests again. So the number of robots out follows the
floor: a feedback that holds D near the target and retires the robots the requirement does
not need. ``docs/controllers.md`` gives the measurements.

Two estimates (``release_estimate``):

- ``visit_times``: E[D_t] = sum_v P_v (t - t_visit^v), the expected dirt given the shared visit
  times, which the paper's robots know (they compute EL from them). Each node's dirt since its
  last visit is Binomial(t - t_visit^v, P_v), so the estimate is unbiased on every map. It
  reads no dirt.
- ``true``: the true D_t (a centralised controller that sees the floor).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ccpp_env.core.dirt import REMAINING
from ccpp_env.core.jit import inline_kernel, kernel
from ccpp_env.planning.episode import Episode, Static

if TYPE_CHECKING:
    from ccpp_env.config import ModelConfig

#: A tick long before any episode (``released_at`` of a robot that never left the base).
NEVER = -(2**40)


class ReleaseParams(NamedTuple):
    """The regime's constants, a part of the scripted agents' (``ScriptedPlan.release``).

    Attributes:
        active: the regime is ``release`` (else the paper's Wait test runs).
        true_estimate: estimate D_t by the true floor (``release_estimate="true"``).
        target: (1 - ``release_margin``) D_req: a robot stays while the estimate is below.
        gap: ``release_gap``, the ticks between two robots leaving the base.
    """

    active: bool
    true_estimate: bool
    target: float
    gap: int


def release_params(config: ModelConfig, d_req: float | None) -> ReleaseParams:
    """The regime's constants under ``config``, with ``d_req`` the requirement in force."""
    requirement = float(d_req) if d_req is not None else math.inf
    return ReleaseParams(
        active=config.regime == "release",
        true_estimate=config.release_estimate == "true",
        target=(1.0 - float(config.release_margin)) * requirement,
        gap=config.release_gap,
    )


def init_released_at(n_agents: int) -> np.ndarray:
    """(n,) int64 the tick each robot last left the base when free to: none yet."""
    return np.full(n_agents, NEVER, dtype=np.int64)


@kernel
def expected_dirt(p: np.ndarray, t_visit: np.ndarray, t: int) -> float:
    """E[D_t] given the visit times: sum_v P_v (t - t_visit^v), after tick t's arrivals."""
    total = 0.0
    for v in range(p.shape[0]):
        total += p[v] * (t - t_visit[v])
    return total


@inline_kernel
def hold_at_base(i: int, t: int, kind: int, static: Static, episode: Episode) -> bool:
    """Whether robot i, charged at the base and deciding at time t, stays (rests T_wait).

    It leaves when the estimate is over the target and the last robot left at least
    ``release_gap`` ticks ago; leaving, it records the tick. The regime's constants are the
    scripted agents' (``static.controller.release``), its state theirs
    (``episode.controller.released_at``). The test goes to the check log
    like the paper's (estimate, truth, "met" = estimate <= target, acted = stays).
    """
    release, released_at = static.controller.release, episode.controller.released_at
    log = episode.checks
    tick = t + static.params.el_lag  # the tick being planned: its dirt has arrived
    truth = episode.dirt.counters[REMAINING]
    if release.true_estimate:
        estimate = float(truth)
    else:
        estimate = expected_dirt(episode.rates.p, episode.world.t_visit, tick)
    last = released_at[0]
    for j in range(1, released_at.shape[0]):
        last = max(last, released_at[j])
    met = estimate <= release.target
    hold = met or t - last < release.gap
    if not hold:
        released_at[i] = t
    if log.written[0] < log.records.shape[0]:
        record = log.records[log.written[0]]
        record.tick, record.agent, record.kind = tick, i, kind
        record.estimate, record.truth, record.met, record.acted = estimate, truth, met, hold
        record.u_s = record.u_l = record.u_f = record.imp = record.p_act = np.nan
        log.written[0] += 1
    return hold
