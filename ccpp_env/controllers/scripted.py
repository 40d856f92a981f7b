"""The paper's agents (strategies ``r`` .. ``amtds-esc``), and the env's strategy mode.

Tick by tick: action selection, target decision, path generation (Fig. 1). ``plan_fleet``
turns the planner state of every agent into this tick's actions; the tick loop's
``record_tick`` then books what the world did into the trips and recent histories. Each
agent's plan runs through named phases, top to bottom: finish charging, finish resting,
arrive, decide (with the Wait and docking checks), then travel (with the Return check). The
strategies, GPG and the energy-saving tests are called from here and nowhere else in the
scripted agents, so each equation has one implementation. In the env's strategy mode
(``Controller.EXTERNAL``) the same phases take the decisions from ``control.choices``.
"""

from __future__ import annotations

from enum import IntEnum
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ccpp_env.controllers.unit import Unit
from ccpp_env.core.graph import Graph
from ccpp_env.core.jit import inline_kernel, kernel
from ccpp_env.core.world import Act
from ccpp_env.planning.codes import NO_CHOICE, Check, Choice, Controller, Mode, Stat, Trip
from ccpp_env.planning.decisions import (
    external_target,
    finish_charge,
    finish_trip,
    is_strategy_choice,
    scripted_decision,
    scripted_return,
    start_rest,
    start_trip,
    take_choice,
)
from ccpp_env.planning.episode import Episode, Static
from ccpp_env.planning.fleet import Control, Fleet, PlanParams
from ccpp_env.planning.neighbourhood import ClassRows, build_class_rows
from ccpp_env.planning.paths import check_trip, next_step
from ccpp_env.planning.presence import Presence
from ccpp_env.planning.release import ReleaseParams, init_released_at, release_params

if TYPE_CHECKING:
    from ccpp_env.config import ModelConfig


class Phase(IntEnum):
    """What a phase of an agent's plan leaves for the rest of the tick."""

    ON = 0  #: go on to the next phase
    PLANNED = 1  #: the agent's action for the tick is set
    AWAITING = 2  #: the agent waits for an external choice


@inline_kernel
def _charge(planner: np.record, control: Control, i: int) -> int:
    planner.mode = Mode.CHARGING
    control.kinds[i] = Act.CHARGE
    return Phase.PLANNED


@inline_kernel
def _charge_home(planner: np.record, control: Control, i: int, params: PlanParams) -> int:
    """A trip home is over: charge, and dock afterwards if it was a docking Return."""
    planner.dock_after_charge = planner.trip_kind == Trip.HOME_RETURN and params.dock
    return _charge(planner, control, i)


@kernel
def _finish_resting(planner: np.record, params: PlanParams) -> None:
    """The rest is over: its check is due again at the decision."""
    external = params.controller == Controller.EXTERNAL
    planner.pending = Check.NONE if external else planner.rest_kind
    planner.mode = Mode.DECIDE


@kernel
def _arrive(i: int, planner: np.record, fleet: Fleet, control: Control, params: PlanParams) -> int:
    """At v_tar: the Q update (eqs. 14-15); a trip home ends in charging."""
    finish_trip(planner, fleet.q[i], params)
    if planner.trip_kind != Trip.PATROL:
        return _charge_home(planner, control, i, params)
    planner.mode = Mode.DECIDE
    return Phase.ON


@kernel
def _decide(i: int, now: int, static: Static, episode: Episode, rng: np.random.Generator) -> int:
    """Choose the next target and check it: battery, then the pending Wait or docking check.

    The strategy is AMTDS's choice (eq. 15), the fixed strategy, or an external choice; the
    energy-saving checks run eqs. (9)-(13) on the chosen target. A ``kernel``, not inlined:
    once per trip, it is the one call that holds the decision's steps, which are inlined
    into it (``ccpp_env.core.jit.inline_kernel``).
    """
    graph, params = static.graph, static.params
    world, fleet, control = episode.world, episode.fleet, episode.control
    agent, planner = world.agents[i], fleet.planners[i]
    pos = agent.position
    if params.controller == Controller.EXTERNAL:
        choice, preset = take_choice(planner, i, control, checkpoint=False)
        if choice == NO_CHOICE:
            return Phase.AWAITING
        at_base = pos == agent.home
        if choice == Choice.WAIT and at_base:
            wait = Check.WAIT.value  # an int, as the scripted agents pass: one compiled variant
            if start_rest(planner, fleet.stats, i, wait, params.t_wait, params):
                return Phase.PLANNED
        if choice == Choice.RETURN and at_base and agent.battery < agent.b_max:
            return _charge(planner, control, i)
        legal_return = choice == Choice.RETURN and not at_base
        if not (is_strategy_choice(choice) or legal_return):
            control.kinds[i] = Act.MOVE  # no-op or illegal: stay one tick, decide again
            return Phase.PLANNED
        strategy, target, kind = external_target(choice, preset, i, now, static, episode, rng)
    else:
        pending, planner.pending = planner.pending, Check.NONE
        while True:
            strategy, target, rest = scripted_decision(
                i, now, pending, static, episode, fleet.q[i], rng
            )
            if rest == Check.NONE:
                break
            length = params.t_wait if rest == Check.WAIT else params.t_check
            if start_rest(planner, fleet.stats, i, rest, length, params):
                return Phase.PLANNED
            if target >= 0:  # a rest refused by max_rest: go to the target instead
                break
            planner.rest_run = 0  # docking refused by max_rest: decide afresh
            pending = Check.NONE
        kind = Trip.PATROL
        if not check_trip(graph, agent, pos, target, params.charge_nearest):
            target, kind = agent.home, Trip.HOME_BATTERY
    planner.rest_run = 0
    # At its base with a target the battery check refused (beyond a charge's reach): charge if
    # not full, else stand one tick and decide again. On maps wider than a battery's range most
    # R and RS draws end here (docs/performance.md).
    if target == pos:
        if agent.battery < agent.b_max:
            return _charge(planner, control, i)
        fleet.stats[i, Stat.REST_TICKS] += 1
        return Phase.PLANNED
    start_trip(planner, fleet, i, target, strategy, kind)
    return Phase.ON


@kernel
def _checkpoint(
    i: int, now: int, static: Static, episode: Episode, rng: np.random.Generator
) -> int:
    """The Return check after every T_check ticks of moving (Sec. 4.3.1)."""
    params = static.params
    world, fleet, control = episode.world, episode.fleet, episode.control
    agent, planner = world.agents[i], fleet.planners[i]
    external = params.controller == Controller.EXTERNAL
    low = agent.battery < params.k_return * agent.b_max
    choice, preset = NO_CHOICE, -1
    if external and low:
        choice, preset = take_choice(planner, i, control, checkpoint=True)
        if choice == NO_CHOICE:
            return Phase.AWAITING
    while planner.next_check <= planner.moved_since_charge:
        planner.next_check += params.t_check
    if external and low and (is_strategy_choice(choice) or choice == Choice.RETURN):
        strategy, target, kind = external_target(choice, preset, i, now, static, episode, rng)
        start_trip(planner, fleet, i, target, strategy, kind)
    elif not external and low and scripted_return(i, now, static, episode, rng):
        fleet.stats[i, Stat.RETURNS] += 1
        if params.charge_nearest:
            agent.home = static.graph.nearest_base[agent.position]
        planner.target = agent.home
        planner.trip_kind = Trip.HOME_RETURN
    if planner.target == agent.position:  # a Return from the base itself: charge now
        return _charge_home(planner, control, i, params)
    return Phase.ON


@inline_kernel
def plan_fleet(t: int, static: Static, episode: Episode, rng: np.random.Generator) -> int:
    """Plan tick t for every agent into ``control.kinds`` (``Act``) and ``control.nodes``.

    All agents plan before any moves, at time t - 1: from the state at the end of tick t - 1,
    with EL_{t-1} (so at the first decisions, time 0, every EL is 0; option ``el_time``).
    Each agent's phases run in order until one sets its action: finish charging, finish
    resting, arrive, decide, the Return check, one GPG step. The common case, a robot on
    its way, runs in this loop; the phases are called only when due.

    With ``Controller.EXTERNAL`` the decisions and the Return
    checks ("checkpoints", when b < k_return B_max after every T_check ticks of moving) take
    ``control.choices[i]`` (a ``Choice``, with an optional ``control.presets[i]`` target)
    instead; agents without one are left unplanned and marked ``awaiting``. With
    ``params.sequential`` planning stops at the first of them and the next call resumes
    there, so a caller that decides like the scripted agent, with the same random generator,
    makes the scripted draws in the scripted order. Agents with ``control.planned[i]`` set
    were planned by an earlier call for the same tick and are skipped.

    Returns:
        The number of agents awaiting a choice (0: every agent is planned for tick t).
    """
    graph, params = static.graph, static.params
    world, fleet, control = episode.world, episode.fleet, episode.control
    now = t - params.el_lag  # the decision time: t - 1 by default
    n_awaiting = 0
    for i in range(world.agents.shape[0]):
        if control.planned[i]:
            continue
        agent, planner = world.agents[i], fleet.planners[i]
        control.kinds[i], control.nodes[i] = Act.REST, agent.position
        control.planned[i] = True
        if agent.status != Presence.ACTIVE:  # absent or failed: stands still, unplanned
            continue
        if planner.mode == Mode.CHARGING and agent.battery < agent.b_max:
            control.kinds[i] = Act.CHARGE  # charging on, eq. (4)
            continue
        if planner.mode == Mode.RESTING and planner.rest_left > 0:
            planner.rest_left -= 1  # resting on: no cleaning, no energy
            planner.rest_run += 1
            fleet.stats[i, Stat.REST_TICKS] += 1
            continue
        if planner.mode == Mode.CHARGING:
            finish_charge(i, planner, fleet, params)
        if planner.mode == Mode.RESTING:
            _finish_resting(planner, params)
        phase: int = Phase.ON
        if planner.mode == Mode.TRAVEL and agent.position == planner.target:
            phase = _arrive(i, planner, fleet, control, params)
        if phase == Phase.ON and planner.mode == Mode.DECIDE:
            phase = _decide(i, now, static, episode, rng)
        if (
            phase == Phase.ON
            and params.use_return
            and planner.trip_kind == Trip.PATROL
            and planner.moved_since_charge >= planner.next_check
        ):
            phase = _checkpoint(i, now, static, episode, rng)
        if phase == Phase.AWAITING:
            n_awaiting += 1
            if params.sequential:
                return n_awaiting
        elif phase == Phase.ON:  # travel: one GPG step
            control.kinds[i] = Act.MOVE
            control.nodes[i] = next_step(
                graph, episode.rates.p, world.t_visit, now, agent.position, planner.target,
                params.path_rule, rng,
            )  # fmt: skip
    return n_awaiting


class ScriptedPlan(NamedTuple):
    """The constants of the scripted agents (``Static.controller``).

    Attributes:
        rows: the graph's nodes by dirt class and row (BNPS; one class when P is unknown).
        release: the ``release`` regime's constants (``planning/release.py``).
    """

    rows: ClassRows
    release: ReleaseParams


class ScriptedState(NamedTuple):
    """The state of the scripted agents (``Episode.controller``).

    Attributes:
        released_at: (n,) int64 the ``release`` regime's tick each robot last left the base
            when free to (``planning/release.py``).
    """

    released_at: np.ndarray


def build_plan(graph: Graph, config: ModelConfig, d_req: float | None) -> ScriptedPlan:
    """BNPS's rows (by dirt class, or one class when P is unknown), and ``release``'s."""
    return ScriptedPlan(
        rows=build_class_rows(graph, graph.p if config.known_p else None),
        release=release_params(config, d_req),
    )


def init_state(static: Static, config: ModelConfig) -> ScriptedState:
    """No robot has left the base yet."""
    return ScriptedState(released_at=init_released_at(config.n_agents))


@kernel
def choice_masks(static: Static, episode: Episode, masks: np.ndarray) -> None:
    """Legal ``Choice`` (1) per agent into ``masks`` (n, len(Choice)) int8.

    Robots not awaiting a choice may only NOOP; at a checkpoint NOOP keeps the trip, WAIT is
    legal only at the base and outside checkpoints, RETURN unless at the base and full.
    """
    world, fleet = episode.world, episode.fleet
    masks[:] = 0
    for i in range(world.agents.shape[0]):
        planner, agent = fleet.planners[i], world.agents[i]
        at_base = agent.position == agent.home
        if not planner.awaiting or agent.status != Presence.ACTIVE:
            masks[i, Choice.NOOP] = 1
            continue
        masks[i, Choice.NOOP] = planner.checkpoint  # at a checkpoint: keep going
        for choice in range(Choice.R, Choice.BNPS + 1):
            masks[i, choice] = 1
        masks[i, Choice.RETURN] = not at_base or agent.battery < agent.b_max
        masks[i, Choice.WAIT] = at_base and not planner.checkpoint


UNIT = Unit(
    names=("r", "pgs", "rs", "bnps", "amtds", "amtds-esc"),
    codes=(
        Controller.R,
        Controller.PGS,
        Controller.RS,
        Controller.BNPS,
        Controller.AMTDS,
        Controller.AMTDS_ESC,
    ),  # fmt: skip
    summary="the paper's agents: a fixed strategy (R, PGS, RS, BNPS) or AMTDS(/ESC) choosing one",
    plan=plan_fleet,
    constants=ScriptedPlan,
    build=build_plan,
    init=init_state,
    action_mode="strategy",
    mode_code=Controller.EXTERNAL,
    actions=Choice,
    masks=choice_masks,
    compile_seconds=30,
)
