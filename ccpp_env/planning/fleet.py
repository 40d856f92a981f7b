"""State and parameters of the paper's scripted agents (the planning layer's memory)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ccpp_env.core.jit import record_dtype
from ccpp_env.planning.codes import N_GAINS, N_STATS, N_STRATEGIES, NO_CHOICE, Check, Mode, Trip


class PlanParams(NamedTuple):
    """Scalar parameters of the planners (built from ``ccpp_env.config.ModelConfig``).

    ``controller`` is a ``Controller``; ``d_req`` is inf when there is no requirement;
    ``sequential`` stops planning at the first robot that awaits a choice (``plan_fleet``).
    """

    controller: int
    n_g: int
    n_rep: int
    rs_farthest: bool
    rs_include_self: bool
    rs_distinct: bool
    bnps_alpha: float
    d_th: int
    bnps_learn_zero: bool
    bnps_every: bool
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
    sequential: bool
    charge_nearest: bool
    known_p: bool
    rate_prior_ticks: float
    pgs_sqrt: bool


#: Per agent planner memory (see ``Fleet``).
PLANNER_DTYPE = record_dtype(
    [
        ("mode", np.int64),  # Mode
        ("target", np.int64),  # v_tar^i of the current trip
        ("trip_kind", np.int64),  # Trip
        ("trip_strategy", np.int64),  # the strategy that chose the target (-1: none)
        ("trip_len", np.int64),  # d_travel so far: ticks moved since t0
        ("trip_dirt", np.int64),  # sum of L_t(i) over the trip so far
        ("trip_energy", np.float64),  # sum of E_t(i) over the trip so far
        ("moved_since_charge", np.int64),  # ticks moved since the last full charge
        ("next_check", np.int64),  # moved_since_charge of the next Return check
        ("recent_count", np.int64),  # entries written to the ``recent`` ring
        ("pending", np.int64),  # the Check due at the next decision
        ("dock_after_charge", np.bool_),  # the running charge ended a docking Return
        ("rest_left", np.int64),  # resting ticks left after this one
        ("rest_kind", np.int64),  # Check.WAIT or Check.DOCK: what the running rest is
        ("rest_run", np.int64),  # ticks rested without a break (for max_rest)
        ("theta", np.float64),  # BNPS threshold, NaN while unset
        ("awaiting", np.bool_),  # EXTERNAL: waits for a choice before it can plan this tick
        ("checkpoint", np.bool_),  # EXTERNAL: the awaited choice is a mid-trip checkpoint
        ("charged", np.bool_),  # the decision due follows a full charge (the Wait check's cue)
    ]
)


class Fleet(NamedTuple):
    """Per-agent planner state, indexed by agent first.

    Attributes:
        planners: (n,) ``PLANNER_DTYPE``.
        recent: (n, T_l) int64 ring of the last per-tick vacuumed amounts (eq. 10).
        q: (n, 4) float64 Q(s) of AMTDS (eq. 15).
        selections: (n, 4) int64 trips whose target each strategy chose.
        stats: (n, N_STATS) int64 counters, columns ``Stat``.
    """

    planners: np.ndarray
    recent: np.ndarray
    q: np.ndarray
    selections: np.ndarray
    stats: np.ndarray


def init_fleet(
    n_agents: int, base: int | np.ndarray, params: PlanParams, q_init: float = 0.0
) -> Fleet:
    """Return the planners at tick 0: every agent must decide, no check pending."""
    planners = np.zeros(n_agents, dtype=PLANNER_DTYPE)
    planners["mode"] = Mode.DECIDE
    planners["target"] = base
    planners["trip_kind"] = Trip.PATROL
    planners["trip_strategy"] = -1
    planners["next_check"] = params.t_check
    wait_first = params.use_wait and params.wait_at_start
    planners["pending"] = Check.WAIT if wait_first else Check.NONE
    planners["rest_kind"] = Check.NONE
    planners["theta"] = np.nan
    return Fleet(
        planners=planners,
        recent=np.zeros((n_agents, params.t_l), dtype=np.int64),
        q=np.full((n_agents, N_STRATEGIES), q_init, dtype=np.float64),
        selections=np.zeros((n_agents, N_STRATEGIES), dtype=np.int64),
        stats=np.zeros((n_agents, N_STATS), dtype=np.int64),
    )


class Control(NamedTuple):
    """What goes into and comes out of the planning of a tick, per agent.

    Attributes:
        choices: (n,) int64 this step's input: the robots' actions in the env's action mode
            (its unit's ``actions``; ``NO_CHOICE`` where none is given yet).
        presets: (n,) int64 a target the next strategy choice takes instead of choosing one
            (-1: none), for callers that choose it first to test Wait on it.
        planned: (n,) bool whether the agent is planned for the open tick.
        kinds: (n,) int64 the planned ``Act`` of each agent.
        nodes: (n,) int64 the planned node of each agent.
        tick_open: (1,) bool a tick whose planning waits for choices.
        gains: (n, N_GAINS) float64 columns ``Gain``, summed over the ticks of a step.
    """

    choices: np.ndarray
    presets: np.ndarray
    planned: np.ndarray
    kinds: np.ndarray
    nodes: np.ndarray
    tick_open: np.ndarray
    gains: np.ndarray


def init_control(n_agents: int) -> Control:
    """No choices given, nothing planned, no tick open."""
    return Control(
        choices=np.full(n_agents, NO_CHOICE, dtype=np.int64),
        presets=np.full(n_agents, -1, dtype=np.int64),
        planned=np.zeros(n_agents, dtype=np.bool_),
        kinds=np.zeros(n_agents, dtype=np.int64),
        nodes=np.zeros(n_agents, dtype=np.int64),
        tick_open=np.zeros(1, dtype=np.bool_),
        gains=np.zeros((n_agents, N_GAINS)),
    )


#: One energy-saving test (``wants_to_save``) as ``run_trial(record_checks=True)`` keeps it.
CHECK_DTYPE = record_dtype(
    [
        ("tick", np.int64),  # the tick being planned (the agent decides at tick - 1)
        ("agent", np.int64),
        ("kind", np.int64),  # Check.WAIT, Check.DOCK or Check.RETURN
        ("estimate", np.float64),  # |V| EV, the agent's estimate of D (eq. 9)
        ("truth", np.float64),  # D_t, the dirt on the floor when it decides
        ("met", np.bool_),  # the estimate says the requirement is met
        ("u_s", np.float64),  # eq. (10), the last T_s recorded ticks
        ("u_l", np.float64),  # eq. (10), the last T_l recorded ticks
        ("u_f", np.float64),  # eq. (11), along the path to the next target
        ("imp", np.float64),  # eq. (12)
        ("p_act", np.float64),  # eq. (13)
        ("acted", np.bool_),  # the agent rested or went home
    ]
)


class CheckLog(NamedTuple):
    """The energy-saving tests of a run, for diagnostics (capacity 0: none are kept).

    Attributes:
        records: (capacity,) ``CHECK_DTYPE``; the first ``written[0]`` are written.
        written: (1,) int64.
    """

    records: np.ndarray
    written: np.ndarray


def init_check_log(capacity: int) -> CheckLog:
    """An empty log with room for ``capacity`` tests."""
    return CheckLog(np.zeros(capacity, dtype=CHECK_DTYPE), np.zeros(1, dtype=np.int64))
