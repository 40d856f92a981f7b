"""The paper's agent, tick by tick: action selection, target decision, path generation (Fig. 1).

``plan_fleet`` turns the planner state of every agent into this tick's actions;
``record_tick`` books what the world then did into the trips and recent histories. The
strategies, GPG and the energy-saving tests are called from here and nowhere else in the
scripted agents, so each equation has one implementation.
"""

from __future__ import annotations

import numpy as np

from ccpp_env.core.graph import Graph
from ccpp_env.core.jit import inline_kernel, kernel
from ccpp_env.core.visit_order import VisitOrder
from ccpp_env.core.world import CHARGE, MOVE, REST, World
from ccpp_env.planning.energy_saving import (
    action_probability,
    estimate_requirement,
    importance,
    past_rates,
    requirement_met,
)
from ccpp_env.planning.fleet import (
    AMTDS,
    AMTDS_ESC,
    CHARGING,
    CHOICE_NONE,
    CHOICE_RETURN,
    CHOICE_WAIT,
    DECIDE,
    DOCK_CHECK,
    EXTERNAL,
    HOME_BATTERY,
    HOME_RETURN,
    NO_CHECK,
    PATROL,
    RESTING,
    STAT_CHARGES,
    STAT_DOCKS,
    STAT_FORCED_HOME,
    STAT_REST_TICKS,
    STAT_RETURNS,
    STAT_TRIPS,
    STAT_WAITS,
    TRAVEL,
    WAIT_CHECK,
    Fleet,
    PlanParams,
)
from ccpp_env.planning.meta import select_strategy, trip_reward, update_q
from ccpp_env.planning.neighbourhood import ClassRows
from ccpp_env.planning.paths import can_reach, next_step, planned_path_dirt
from ccpp_env.planning.strategies import (
    BNPS,
    PGS,
    R,
    target_bnps,
    target_pgs,
    target_random,
    target_repulsive,
)


@inline_kernel
def choose_target(
    strategy: int,
    i: int,
    t: int,
    graph: Graph,
    rows: ClassRows,
    agents: np.ndarray,
    t_visit: np.ndarray,
    order: VisitOrder,
    planner: np.record,
    params: PlanParams,
    rng: np.random.Generator,
) -> int:
    """Run target decision strategy ``strategy`` (R, PGS, RS or BNPS) for agent i.

    Args:
        strategy: R, PGS, RS or BNPS.
        i: the agent.
        t: the decision time: EL is EL_t (the planners call it with t - 1 for tick t).
        graph: the graph.
        rows: the graph's nodes by class and row (for BNPS).
        agents: ``World.agents``.
        t_visit: ``World.t_visit``.
        order: the visit order.
        planner: agent i's ``PLANNER_DTYPE`` record (BNPS learns its ``theta``).
        params: the planner parameters.
        rng: the random generator.
    """
    pos = agents[i].position
    if strategy == R:
        return target_random(graph, pos, rng)
    if strategy == PGS:
        return target_pgs(order, t_visit, t, pos, params.n_g, rng)
    if strategy == BNPS:
        target, planner.theta = target_bnps(
            graph, rows, order, t_visit, t, pos, planner.theta, params.n_g,
            params.bnps_alpha, params.d_th, rng, params.bnps_learn_zero,
        )  # fmt: skip
        return target
    return target_repulsive(
        graph, agents, i, params.n_rep, params.rs_farthest,
        params.rs_include_self, rng, params.rs_distinct,
    )  # fmt: skip


@kernel
def wants_to_save(
    i: int,
    t: int,
    target: int,
    graph: Graph,
    world: World,
    fleet: Fleet,
    params: PlanParams,
    rng: np.random.Generator,
) -> bool:
    """Requirement estimation, then self-contribution: take an energy-saving action?

    False before agent i has visited ``min_visited`` distinct nodes or when the requirement
    is estimated unmet (eq. 9); otherwise True with probability P_act (eqs. 10-13), where U_f
    is measured along the path to ``target``, the next target already chosen.
    """
    agent = world.agents[i]
    if agent.n_visited < params.min_visited:
        return False
    ev = estimate_requirement(
        world.visited_list[i], agent.n_visited, graph.p, world.t_visit, t, params.n_range, rng,
        params.estimate_distinct,
    )  # fmt: skip
    if not requirement_met(ev, graph.p.shape[0], params.d_req, params.scale_to_total):
        return False
    u_s, u_l = past_rates(fleet.recent[i], fleet.planners[i].recent_count, params.t_s, params.t_l)
    u_f = planned_path_dirt(graph, world.t_visit, t, agent.position, target, params.path_rule)
    return rng.random() < action_probability(importance(u_s, u_f, u_l))


@inline_kernel
def _start_rest(
    planner: np.record, stats: np.ndarray, i: int, kind: int, length: int, params: PlanParams
) -> bool:
    """Begin a rest of ``length`` ticks (this one included) unless ``max_rest`` forbids it."""
    if params.max_rest >= 0:
        length = min(length, params.max_rest - planner.rest_run)
        if length <= 0:
            return False
    planner.mode = RESTING
    planner.rest_kind = kind
    planner.rest_left = length - 1
    planner.rest_run += 1
    stats[i, STAT_REST_TICKS] += 1
    stats[i, STAT_WAITS if kind == WAIT_CHECK else STAT_DOCKS] += 1
    return True


@inline_kernel
def _finish_trip(planner: np.record, q: np.ndarray, params: PlanParams) -> None:
    """Arrival at v_tar: update Q(s) of the strategy that chose it (eqs. 14-15)."""
    if params.controller < AMTDS or planner.trip_strategy < 0:
        return
    if planner.trip_kind != PATROL and not params.update_on_forced:
        return
    u = trip_reward(
        planner.trip_dirt, planner.trip_energy, planner.trip_len,
        params.controller == AMTDS_ESC,
    )  # fmt: skip
    if not np.isnan(u):
        update_q(q, planner.trip_strategy, u, params.q_alpha)


@inline_kernel
def _begin_trip(planner: np.record, target: int, strategy: int, kind: int) -> None:
    planner.mode = TRAVEL
    planner.target = target
    planner.trip_kind = kind
    planner.trip_strategy = strategy if kind == PATROL else -1
    planner.trip_len = 0
    planner.trip_dirt = 0
    planner.trip_energy = 0.0


@inline_kernel
def _external_target(
    choice: int,
    preset: int,
    i: int,
    now: int,
    graph: Graph,
    rows: ClassRows,
    world: World,
    order: VisitOrder,
    fleet: Fleet,
    params: PlanParams,
    rng: np.random.Generator,
) -> tuple[int, int, int]:
    """(strategy, target, trip kind) for an external choice of R/PGS/RS/BNPS or RETURN.

    A ``preset`` target (>= 0) is one the caller already chose with this strategy (to test
    Wait on it first, as the paper's agent does); else the strategy chooses now.
    """
    agent, planner = world.agents[i], fleet.planners[i]
    if choice == CHOICE_RETURN:
        return -1, graph.base, HOME_RETURN
    strategy = choice - 1
    target = preset
    if target < 0:
        target = choose_target(
            strategy, i, now, graph, rows, world.agents, world.t_visit, order, planner, params,
            rng,
        )  # fmt: skip
    if not can_reach(graph, agent.battery, params.b_cons, agent.position, target):
        return strategy, graph.base, HOME_BATTERY
    return strategy, target, PATROL


@inline_kernel
def _take_choice(
    planner: np.record,
    i: int,
    choices: np.ndarray,
    presets: np.ndarray,
    planned: np.ndarray,
    checkpoint: bool,
) -> tuple[int, int]:
    """Agent i's external choice and preset target, or CHOICE_NONE after marking it awaiting."""
    choice, preset = choices[i], presets[i]
    if choice == CHOICE_NONE:
        planner.awaiting, planner.checkpoint = True, checkpoint
        planned[i] = False
        return CHOICE_NONE, -1
    choices[i], presets[i] = CHOICE_NONE, -1
    planner.awaiting = False
    return choice, preset


@inline_kernel
def _start_trip(
    planner: np.record, fleet: Fleet, i: int, target: int, strategy: int, kind: int
) -> None:
    """Begin a trip and count it: a strategy's trip, a forced trip home, or a Return."""
    _begin_trip(planner, target, strategy, kind)
    if kind == PATROL:
        fleet.stats[i, STAT_TRIPS] += 1
        fleet.selections[i, strategy] += 1
    else:
        fleet.stats[i, STAT_FORCED_HOME if kind == HOME_BATTERY else STAT_RETURNS] += 1


@kernel
def plan_fleet(
    t: int,
    graph: Graph,
    rows: ClassRows,
    world: World,
    order: VisitOrder,
    fleet: Fleet,
    params: PlanParams,
    rng: np.random.Generator,
    kinds: np.ndarray,
    nodes: np.ndarray,
    choices: np.ndarray,
    planned: np.ndarray,
    presets: np.ndarray,
    one_at_a_time: bool,
) -> int:
    """Plan tick t for every agent into ``kinds`` (MOVE/CHARGE/REST) and ``nodes`` (where).

    All agents plan before any moves, at time t - 1: from the state at the end of tick t - 1,
    with EL_{t-1} (so at the first decisions, time 0, every EL is 0; option ``el_time``). Each
    agent's state machine runs top to bottom: finish charging, finish resting, finish a trip,
    decide (with the Wait and docking checks), then move on (with the Return check).

    With the ``EXTERNAL`` controller the decisions and the Return checks ("checkpoints", when
    b < k_return B_max after every T_check ticks of moving) take ``choices[i]`` (``CHOICE_*``,
    with an optional ``presets[i]`` target) instead; agents without one are left unplanned and
    marked ``awaiting``. With ``one_at_a_time`` planning stops at the first of them and the next
    call resumes there, so a caller that decides like the scripted agent, with the same random
    generator, makes the scripted draws in the scripted order. Agents with ``planned[i]`` set
    were planned by an earlier call for the same tick and are skipped.

    Returns:
        The number of agents awaiting a choice (0: every agent is planned for tick t).
    """
    agents, t_visit = world.agents, world.t_visit
    now = t - params.el_lag  # the decision time: t - 1 by default
    b_max = params.b_max
    external = params.controller == EXTERNAL
    n_awaiting = 0
    for i in range(agents.shape[0]):
        if planned[i]:
            continue
        agent = agents[i]
        planner = fleet.planners[i]
        pos = agent.position
        kinds[i], nodes[i] = REST, pos
        planned[i] = True
        choice, preset = CHOICE_NONE, -1
        if planner.mode == CHARGING:
            if agent.battery < b_max:
                kinds[i] = CHARGE
                continue
            fleet.stats[i, STAT_CHARGES] += 1
            planner.moved_since_charge = 0
            planner.next_check = params.t_check
            planner.mode = DECIDE
            if planner.dock_after_charge:
                planner.dock_after_charge = False
                if _start_rest(planner, fleet.stats, i, DOCK_CHECK, params.t_check, params):
                    continue
                planner.rest_run = 0
            elif params.use_wait:
                planner.pending = WAIT_CHECK
        if planner.mode == RESTING:
            if planner.rest_left > 0:
                planner.rest_left -= 1
                planner.rest_run += 1
                fleet.stats[i, STAT_REST_TICKS] += 1
                continue
            planner.pending = planner.rest_kind if not external else NO_CHECK
            planner.mode = DECIDE
        if planner.mode == TRAVEL and pos == planner.target:
            _finish_trip(planner, fleet.q[i], params)
            if planner.trip_kind != PATROL:
                planner.mode = CHARGING
                planner.dock_after_charge = planner.trip_kind == HOME_RETURN and params.dock
                kinds[i] = CHARGE
                continue
            planner.mode = DECIDE
        if planner.mode == DECIDE:
            if external:
                choice, preset = _take_choice(planner, i, choices, presets, planned, False)
                if choice == CHOICE_NONE:
                    n_awaiting += 1
                    if one_at_a_time:
                        return n_awaiting
                    continue
                at_base = pos == graph.base
                if choice == CHOICE_WAIT and at_base:
                    if _start_rest(planner, fleet.stats, i, WAIT_CHECK, params.t_wait, params):
                        continue
                if choice == CHOICE_RETURN and at_base and agent.battery < b_max:
                    planner.mode = CHARGING
                    kinds[i] = CHARGE
                    continue
                legal_return = choice == CHOICE_RETURN and not at_base
                if not (1 <= choice <= 4 or legal_return):
                    kinds[i] = MOVE  # no-op or illegal: stay one tick, decide again
                    continue
                strategy, target, kind = _external_target(
                    choice, preset, i, now, graph, rows, world, order, fleet, params, rng
                )
            else:
                if params.controller >= AMTDS:
                    strategy = select_strategy(fleet.q[i], params.epsilon, rng)
                else:
                    strategy = params.controller
                target = choose_target(
                    strategy, i, now, graph, rows, agents, t_visit, order, planner, params, rng
                )
                kind = PATROL
                if not can_reach(graph, agent.battery, params.b_cons, pos, target):
                    target, kind = graph.base, HOME_BATTERY
            pending = planner.pending
            planner.pending = NO_CHECK
            if pending != NO_CHECK and target != pos:
                length = params.t_wait if pending == WAIT_CHECK else params.t_check
                if wants_to_save(i, now, target, graph, world, fleet, params, rng):
                    if _start_rest(planner, fleet.stats, i, pending, length, params):
                        continue
            planner.rest_run = 0
            if target == pos:  # only at the base, when nothing is reachable even from there
                if agent.battery < b_max:
                    planner.mode = CHARGING
                    kinds[i] = CHARGE
                else:
                    fleet.stats[i, STAT_REST_TICKS] += 1
                continue
            _start_trip(planner, fleet, i, target, strategy, kind)
        # TRAVEL: the Return check every T_check ticks of moving, then one GPG step.
        if (
            params.use_return
            and planner.trip_kind == PATROL
            and planner.moved_since_charge >= planner.next_check
        ):
            low = agent.battery < params.k_return * b_max
            if external and low:
                choice, preset = _take_choice(planner, i, choices, presets, planned, True)
                if choice == CHOICE_NONE:
                    n_awaiting += 1
                    if one_at_a_time:
                        return n_awaiting
                    continue
            while planner.next_check <= planner.moved_since_charge:
                planner.next_check += params.t_check
            if external and low and (1 <= choice <= 4 or choice == CHOICE_RETURN):
                strategy, target, kind = _external_target(
                    choice, preset, i, now, graph, rows, world, order, fleet, params, rng
                )
                _start_trip(planner, fleet, i, target, strategy, kind)
            elif (
                not external
                and low
                and wants_to_save(i, now, planner.target, graph, world, fleet, params, rng)
            ):
                fleet.stats[i, STAT_RETURNS] += 1
                planner.target = graph.base
                planner.trip_kind = HOME_RETURN
            if planner.target == pos:  # a Return from the base itself: charge now
                planner.mode = CHARGING
                planner.dock_after_charge = planner.trip_kind == HOME_RETURN and params.dock
                kinds[i] = CHARGE
                continue
        kinds[i] = MOVE
        nodes[i] = next_step(graph, t_visit, now, pos, planner.target, params.path_rule, rng)
    return n_awaiting


@kernel
def record_tick(fleet: Fleet, world: World, params: PlanParams) -> None:
    """Book the tick just played: trip sums (eq. 14) and the recent history (eq. 10)."""
    t_l = params.t_l
    for i in range(world.agents.shape[0]):
        agent = world.agents[i]
        planner = fleet.planners[i]
        moved = agent.energy > 0.0
        if moved:
            planner.moved_since_charge += 1
            if planner.mode == TRAVEL:
                planner.trip_len += 1
                planner.trip_dirt += agent.vacuumed
                planner.trip_energy += agent.energy
        if moved or not params.moving_ticks_only:
            fleet.recent[i, planner.recent_count % t_l] = agent.vacuumed
            planner.recent_count += 1
