"""State and parameters of the paper's scripted agents (the planning layer's memory)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ccpp_env.core.jit import record_dtype

# Controllers: a fixed target strategy (R, PGS, RS, BNPS = 0..3) or a meta-strategy.
AMTDS = 4  #: Q-learning over the four strategies, reward dirt per tick ([2], [recon])
AMTDS_ESC = 5  #: AMTDS/ESC, reward eq. (14): dirt per energy per tick
EXTERNAL = 6  #: decisions come from outside (the env's strategy mode), see ``CHOICE_*``

# External choices (``choices`` of ``plan_fleet``); -1 means "not given yet".
CHOICE_NONE = -1
CHOICE_NOOP = 0  #: at a checkpoint: go on with the trip; at a decision: stay one tick
CHOICE_RETURN = 5  #: go home (cleaning on the way) and charge to full
CHOICE_WAIT = 6  #: rest T_wait ticks at the base (only at the base)
#: Choices 1..4 are the target strategies R, PGS, RS, BNPS (strategy = choice - 1).

# Agent modes.
TRAVEL = 0  #: moving along a GPG path to ``target``
CHARGING = 1  #: at the base, charging to full
RESTING = 2  #: at the base, neither moving nor charging nor cleaning (Wait, docking)
DECIDE = 3  #: must choose a target this tick

# Trip kinds.
PATROL = 0  #: to a target chosen by a strategy (its arrival updates Q)
HOME_BATTERY = 1  #: to the base because the battery check failed
HOME_RETURN = 2  #: to the base by the Return action

# Energy-saving checks pending at the next decision.
NO_CHECK = 0
WAIT_CHECK = 1  #: Wait: rest T_wait ticks with probability P_act
DOCK_CHECK = 2  #: Return with return_mode="dock": stay docked another T_check ticks

# Columns of Fleet.stats.
STAT_TRIPS = 0  #: trips begun to a strategy's target
STAT_FORCED_HOME = 1  #: trips home forced by the battery check
STAT_RETURNS = 2  #: Return actions taken
STAT_WAITS = 3  #: Wait actions taken (rest periods of T_wait)
STAT_DOCKS = 4  #: docking periods begun (T_check each)
STAT_REST_TICKS = 5  #: ticks spent resting (Wait or docked)
STAT_CHARGES = 6  #: full charges completed
N_STATS = 7


class PlanParams(NamedTuple):
    """Scalar parameters of the planners (built from ``ccpp_env.config.ModelConfig``)."""

    controller: int
    n_g: int
    n_rep: int
    rs_farthest: bool
    rs_include_self: bool
    rs_distinct: bool
    bnps_alpha: float
    d_th: int
    bnps_learn_zero: bool
    epsilon: float
    q_alpha: float
    update_on_forced: bool
    path_rule: int
    use_return: bool
    use_wait: bool
    dock: bool
    n_range: int
    estimate_distinct: bool
    min_visited: int
    wait_at_start: bool
    d_req: float
    scale_to_total: bool
    t_s: int
    t_l: int
    moving_ticks_only: bool
    t_check: int
    k_return: float
    t_wait: int
    max_rest: int
    b_max: float
    b_cons: float
    el_lag: int


#: Per agent planner memory (see ``Fleet``).
PLANNER_DTYPE = record_dtype(
    [
        ("mode", np.int64),  # TRAVEL, CHARGING, RESTING or DECIDE
        ("target", np.int64),  # v_tar^i of the current trip
        ("trip_kind", np.int64),  # PATROL, HOME_BATTERY or HOME_RETURN
        ("trip_strategy", np.int64),  # the strategy that chose the target (-1: none)
        ("trip_len", np.int64),  # d_travel so far: ticks moved since t0
        ("trip_dirt", np.int64),  # sum of L_t(i) over the trip so far
        ("trip_energy", np.float64),  # sum of E_t(i) over the trip so far
        ("moved_since_charge", np.int64),  # ticks moved since the last full charge
        ("next_check", np.int64),  # moved_since_charge of the next Return check
        ("recent_count", np.int64),  # entries written to the ``recent`` ring
        ("pending", np.int64),  # NO_CHECK, WAIT_CHECK or DOCK_CHECK at the next decision
        ("dock_after_charge", np.bool_),  # the running charge ended a docking Return
        ("rest_left", np.int64),  # resting ticks left after this one
        ("rest_kind", np.int64),  # WAIT_CHECK or DOCK_CHECK: what the running rest is
        ("rest_run", np.int64),  # ticks rested without a break (for max_rest)
        ("theta", np.float64),  # BNPS threshold, NaN while unset
        ("awaiting", np.bool_),  # EXTERNAL: waits for a choice before it can plan this tick
        ("checkpoint", np.bool_),  # EXTERNAL: the awaited choice is a mid-trip checkpoint
    ]
)


class Fleet(NamedTuple):
    """Per-agent planner state, indexed by agent first.

    Attributes:
        planners: (n,) ``PLANNER_DTYPE``.
        recent: (n, T_l) int64 ring of the last per-tick vacuumed amounts (eq. 10).
        q: (n, 4) float64 Q(s) of AMTDS (eq. 15).
        selections: (n, 4) int64 trips whose target each strategy chose.
        stats: (n, N_STATS) int64 counters, columns STAT_*.
    """

    planners: np.ndarray
    recent: np.ndarray
    q: np.ndarray
    selections: np.ndarray
    stats: np.ndarray


def init_fleet(n_agents: int, base: int, params: PlanParams, q_init: float = 0.0) -> Fleet:
    """Return the planners at tick 0: every agent must decide, no check pending."""
    planners = np.zeros(n_agents, dtype=PLANNER_DTYPE)
    planners["mode"] = DECIDE
    planners["target"] = base
    planners["trip_kind"] = PATROL
    planners["trip_strategy"] = -1
    planners["next_check"] = params.t_check
    planners["pending"] = WAIT_CHECK if params.use_wait and params.wait_at_start else NO_CHECK
    planners["rest_kind"] = NO_CHECK
    planners["theta"] = np.nan
    return Fleet(
        planners=planners,
        recent=np.zeros((n_agents, params.t_l), dtype=np.int64),
        q=np.full((n_agents, 4), q_init, dtype=np.float64),
        selections=np.zeros((n_agents, 4), dtype=np.int64),
        stats=np.zeros((n_agents, N_STATS), dtype=np.int64),
    )
