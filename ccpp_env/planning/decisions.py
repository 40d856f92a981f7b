"""The paper's agent's decisions: target choice, the energy-saving test, trips and rests.

``scripted_decision`` and ``scripted_return`` are the paper's agent deciding, written once:
``plan_fleet`` (``ccpp_env.controllers.scripted``) calls them for the scripted controllers, and
``baselines.policies.ScriptedPolicy`` calls them to decide through the env's strategy mode.
The rest turns a decision into a trip or a rest, for scripted and external choices alike.
"""

from __future__ import annotations

import numpy as np

from ccpp_env.core.dirt import REMAINING
from ccpp_env.core.graph import Graph
from ccpp_env.core.jit import inline_kernel, kernel
from ccpp_env.core.visit_order import VisitOrder
from ccpp_env.core.world import World
from ccpp_env.planning.codes import (
    CHOICE_OF_STRATEGY,
    NO_CHOICE,
    Check,
    Choice,
    Controller,
    Mode,
    Stat,
    Strategy,
    Trip,
)
from ccpp_env.planning.energy_saving import (
    action_probability,
    estimate_requirement,
    importance,
    past_rates,
    requirement_met,
)
from ccpp_env.planning.episode import Episode, Static
from ccpp_env.planning.fleet import Control, Fleet, PlanParams
from ccpp_env.planning.meta import select_strategy, trip_reward, update_q
from ccpp_env.planning.neighbourhood import ClassRows
from ccpp_env.planning.paths import check_trip, planned_path_dirt
from ccpp_env.planning.release import hold_at_base
from ccpp_env.planning.strategies import (
    target_bnps,
    target_greedy,
    target_random,
    target_repulsive,
)


@inline_kernel
def choose_target(
    strategy: int,
    i: int,
    t: int,
    graph: Graph,
    p: np.ndarray,
    rows: ClassRows,
    agents: np.ndarray,
    t_visit: np.ndarray,
    order: VisitOrder,
    planner: np.record,
    params: PlanParams,
    rng: np.random.Generator,
) -> int:
    """Run target decision strategy ``strategy`` (a ``Strategy``) for agent i.

    Args:
        strategy: R, PGS, RS or BNPS.
        i: the agent.
        t: the decision time: EL is EL_t (the planners call it with t - 1 for tick t).
        graph: the graph.
        p: the planners' P_v (``Rates.p``: the map's, or the estimate).
        rows: the graph's nodes by class and row (for BNPS).
        agents: ``World.agents``.
        t_visit: ``World.t_visit``.
        order: the visit order.
        planner: agent i's ``PLANNER_DTYPE`` record (BNPS learns its ``theta``).
        params: the planner parameters.
        rng: the random generator.
    """
    pos = agents[i].position
    if strategy == Strategy.R:
        return target_random(graph, pos, rng)
    if strategy == Strategy.PGS:
        return target_greedy(order, p, t_visit, t, pos, params.n_g, not params.known_p,
                             params.pgs_sqrt, rng)  # fmt: skip
    if strategy == Strategy.BNPS:
        target, planner.theta = target_bnps(
            graph, p, rows, order, t_visit, t, pos, planner.theta, params.n_g,
            params.bnps_alpha, params.d_th, rng, learn_zero=params.bnps_learn_zero,
            learn_always=params.bnps_every, scan=not params.known_p, sqrt_weight=params.pgs_sqrt,
        )  # fmt: skip
        return target
    return target_repulsive(
        graph, agents, i, params.n_rep, farthest=params.rs_farthest,
        include_self=params.rs_include_self, rng=rng, distinct=params.rs_distinct,
    )  # fmt: skip


@kernel
def wants_to_save(
    i: int,
    t: int,
    target: int,
    kind: int,
    static: Static,
    episode: Episode,
    rng: np.random.Generator,
) -> bool:
    """Requirement estimation, then self-contribution: take an energy-saving action?

    In the ``release`` regime the Wait test is ``hold_at_base`` instead. Otherwise: False
    before agent i has visited ``min_visited`` distinct nodes or when the requirement is
    estimated unmet (eq. 9); otherwise True with probability P_act (eqs. 10-13), where U_f
    is measured along the path to ``target``, the next target already chosen. ``kind`` (a
    ``Check``) names the test in ``episode.checks`` when that log keeps tests: then U_s, U_l,
    U_f and P_act are computed for unmet estimates too (they draw no random numbers).
    """
    graph, params = static.graph, static.params
    world, fleet, log = episode.world, episode.fleet, episode.checks
    if static.controller.release.active and kind == Check.WAIT:  # the release regime's test
        return hold_at_base(i, t, kind, static, episode)
    agent = world.agents[i]
    if agent.n_visited < params.min_visited:
        return False
    p = episode.rates.p  # the map's P_v, or the fleet's estimate
    ev = estimate_requirement(
        world.visited_list[i], agent.n_visited, p, world.t_visit, t, params.n_range, rng,
        distinct=params.estimate_distinct,
    )  # fmt: skip
    met = requirement_met(ev, graph.p.shape[0], params.d_req, params.scale_to_total)
    recording = log.written[0] < log.records.shape[0]
    if not (met or recording):
        return False
    u_s, u_l = past_rates(fleet.recent[i], fleet.planners[i].recent_count, params.t_s, params.t_l)
    u_f = planned_path_dirt(graph, p, world.t_visit, t, agent.position, target, params.path_rule)
    imp = importance(u_s, u_f, u_l)
    p_act = action_probability(imp)
    acted = met and rng.random() < p_act
    if recording:
        record = log.records[log.written[0]]
        record.tick, record.agent, record.kind = t + params.el_lag, i, kind
        record.estimate, record.truth = graph.p.shape[0] * ev, episode.dirt.counters[REMAINING]
        record.met, record.acted = met, acted
        record.u_s, record.u_l, record.u_f, record.imp, record.p_act = u_s, u_l, u_f, imp, p_act
        log.written[0] += 1
    return acted


@inline_kernel
def scripted_decision(
    i: int, now: int, pending: int, static: Static, episode: Episode, q: np.ndarray,
    rng: np.random.Generator,
) -> tuple[int, int, int]:  # fmt: skip
    """The paper's agent at a decision point (Fig. 1): its strategy, its target, and a rest.

    AMTDS chooses the strategy epsilon-greedily over ``q`` (eq. 15, Q(s) of agent i), a fixed
    strategy is ``static.params.controller``; the strategy chooses the target. With a Wait or
    docking test due (``pending``), the agent then tests the energy saving (eqs. 9-13) on
    that target, battery-checked (U_f needs it); right after the charge of a docking Return
    (``Check.DOCK_NOW``) it docks without a test.

    Returns:
        (strategy, target, rest): the target before the battery check (-1 for DOCK_NOW), and
        the rest to take (``Check.WAIT``, ``Check.DOCK``) or ``Check.NONE``.
    """
    if pending == Check.DOCK_NOW:
        return -1, -1, Check.DOCK
    graph, rows, params = static.graph, static.controller.rows, static.params
    world, order, fleet = episode.world, episode.order, episode.fleet
    agent, planner = world.agents[i], fleet.planners[i]
    strategy = params.controller
    if Controller.AMTDS <= params.controller <= Controller.AMTDS_ESC:
        strategy = select_strategy(q, params.epsilon, rng)
    target = choose_target(
        strategy, i, now, graph, episode.rates.p, rows, world.agents, world.t_visit, order,
        planner, params, rng,
    )  # fmt: skip
    checked = target
    if not check_trip(graph, agent, agent.position, target, params.charge_nearest):
        checked = agent.home
    if pending == Check.NONE or checked == agent.position:
        return strategy, target, Check.NONE
    if wants_to_save(i, now, checked, pending, static, episode, rng):
        return strategy, target, pending
    return strategy, target, Check.NONE


@kernel
def scripted_return(
    i: int, now: int, static: Static, episode: Episode, rng: np.random.Generator
) -> bool:
    """The paper's Return test (Sec. 4.3.1) at a checkpoint with b < k_return B_max."""
    target = episode.fleet.planners[i].target
    return static.params.use_return and wants_to_save(
        i, now, target, Check.RETURN.value, static, episode, rng
    )  # an int, as every caller passes: one compiled variant


@inline_kernel
def start_rest(
    planner: np.record, stats: np.ndarray, i: int, kind: int, length: int, params: PlanParams
) -> bool:
    """Begin a rest (``Check.WAIT`` or ``Check.DOCK``) of ``length`` ticks, this one included.

    Returns False, and rests not, when ``max_rest`` forbids it.
    """
    if params.max_rest >= 0:
        length = min(length, params.max_rest - planner.rest_run)
        if length <= 0:
            return False
    planner.mode = Mode.RESTING
    planner.rest_kind = kind
    planner.rest_left = length - 1
    planner.rest_run += 1
    stats[i, Stat.REST_TICKS] += 1
    stats[i, Stat.WAITS if kind == Check.WAIT else Stat.DOCKS] += 1
    return True


@kernel
def finish_charge(i: int, planner: np.record, fleet: Fleet, params: PlanParams) -> None:
    """Agent i is full (eq. 4): count the charge; a docking or Wait decision is due next."""
    fleet.stats[i, Stat.CHARGES] += 1
    planner.moved_since_charge = 0
    planner.next_check = params.t_check
    planner.mode = Mode.DECIDE
    planner.charged = True
    if planner.dock_after_charge:
        planner.dock_after_charge = False
        planner.pending = Check.DOCK_NOW
    elif params.use_wait:
        planner.pending = Check.WAIT


@inline_kernel
def finish_trip(planner: np.record, q: np.ndarray, params: PlanParams) -> None:
    """Arrival at v_tar: update Q(s) of the strategy that chose it (eqs. 14-15)."""
    if not Controller.AMTDS <= params.controller <= Controller.AMTDS_ESC:
        return
    if planner.trip_strategy < 0:
        return
    if planner.trip_kind != Trip.PATROL and not params.update_on_forced:
        return
    u = trip_reward(
        planner.trip_dirt, planner.trip_energy, planner.trip_len,
        energy_aware=params.controller == Controller.AMTDS_ESC,
    )  # fmt: skip
    if not np.isnan(u):
        update_q(q, planner.trip_strategy, u, params.q_alpha)


@inline_kernel
def start_trip(
    planner: np.record, fleet: Fleet, i: int, target: int, strategy: int, kind: int
) -> None:
    """Begin a trip and count it: a strategy's trip, a forced trip home, or a Return."""
    planner.mode = Mode.TRAVEL
    planner.target = target
    planner.trip_kind = kind
    planner.trip_strategy = strategy if kind == Trip.PATROL else -1
    planner.trip_len = 0
    planner.trip_dirt = 0
    planner.trip_energy = 0.0
    planner.charged = False
    if kind == Trip.PATROL:
        fleet.stats[i, Stat.TRIPS] += 1
        fleet.selections[i, strategy] += 1
    else:
        fleet.stats[i, Stat.FORCED_HOME if kind == Trip.HOME_BATTERY else Stat.RETURNS] += 1


@inline_kernel
def external_target(
    choice: int, preset: int, i: int, now: int, static: Static, episode: Episode,
    rng: np.random.Generator,
) -> tuple[int, int, int]:  # fmt: skip
    """(strategy, target, ``Trip``) for an external choice of R/PGS/RS/BNPS or RETURN.

    A ``preset`` target (>= 0) is one the caller already chose with this strategy (to test
    Wait on it first, as the paper's agent does); else the strategy chooses now.
    """
    graph, rows, params = static.graph, static.controller.rows, static.params
    world = episode.world
    agent, planner = world.agents[i], episode.fleet.planners[i]
    if choice == Choice.RETURN:
        if params.charge_nearest:
            agent.home = graph.nearest_base[agent.position]
        return -1, agent.home, Trip.HOME_RETURN
    strategy = choice - CHOICE_OF_STRATEGY
    target = preset
    if target < 0:
        target = choose_target(
            strategy, i, now, graph, episode.rates.p, rows, world.agents, world.t_visit,
            episode.order, planner, params, rng,
        )  # fmt: skip
    if not check_trip(graph, agent, agent.position, target, params.charge_nearest):
        return strategy, agent.home, Trip.HOME_BATTERY
    return strategy, target, Trip.PATROL


@inline_kernel
def take_choice(planner: np.record, i: int, control: Control, checkpoint: bool) -> tuple[int, int]:
    """Agent i's external choice and preset target, or NO_CHOICE after marking it awaiting."""
    choice, preset = control.choices[i], control.presets[i]
    if choice == NO_CHOICE:
        planner.awaiting, planner.checkpoint = True, checkpoint
        control.planned[i] = False
        return NO_CHOICE, -1
    control.choices[i], control.presets[i] = NO_CHOICE, -1
    planner.awaiting = False
    return choice, preset


@inline_kernel
def is_strategy_choice(choice: int) -> bool:
    """Whether ``choice`` names a target decision strategy (R, PGS, RS or BNPS)."""
    return Choice.R <= choice <= Choice.BNPS


@kernel
def record_tick(fleet: Fleet, world: World, params: PlanParams) -> None:
    """Book the tick just played: trip sums (eq. 14) and the recent history (eq. 10).

    The recent ring holds the moving ticks only, or every tick, as ``contribution_ticks``
    says, whoever controls the robot.
    """
    t_l = params.t_l
    for i in range(world.agents.shape[0]):
        agent = world.agents[i]
        planner = fleet.planners[i]
        moved = agent.energy > 0.0
        if moved:
            planner.moved_since_charge += 1
            if planner.mode == Mode.TRAVEL:
                planner.trip_len += 1
                planner.trip_dirt += agent.vacuumed
                planner.trip_energy += agent.energy
        if moved or not params.moving_ticks_only:
            fleet.recent[i, planner.recent_count % t_l] = agent.vacuumed
            planner.recent_count += 1
