"""The env's move mode (``Controller.MOVES``): one ``Action`` per robot and tick from outside.

STAY cleans the node for free, NORTH/SOUTH/WEST/EAST cross one edge (B_cons), RETURN lets the
planner drive the robot home along a GPG path and charge it to full, WAIT rests at the base
this tick (no cleaning, no energy). A robot cannot strand itself: a move is legal only if
the battery left after it still reaches the base, and when the battery just suffices
(b <= B_cons d(v, v_base)) the planner takes the robot home itself, a trip home forced by
the battery (``Trip.HOME_BATTERY``). A free robot is in ``Mode.DECIDE``; on its way home it
travels (``Mode.TRAVEL``) and then charges (``Mode.CHARGING``), as the scripted agents do.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ccpp_env.controllers.unit import Unit
from ccpp_env.core.graph import Graph, distance
from ccpp_env.core.jit import inline_kernel, kernel
from ccpp_env.core.world import Act
from ccpp_env.planning.codes import FIRST_MOVE, Action, Controller, Mode, Trip
from ccpp_env.planning.decisions import finish_charge, start_trip
from ccpp_env.planning.episode import Episode, Static
from ccpp_env.planning.paths import next_step
from ccpp_env.planning.presence import Presence

if TYPE_CHECKING:
    from ccpp_env.config import ModelConfig


@inline_kernel
def _move_is_safe(graph: Graph, agent: np.record, u: int) -> bool:
    return agent.battery - agent.b_cons >= agent.b_cons * distance(graph, u, agent.home)


@inline_kernel
def plan_moves(t: int, static: Static, episode: Episode, rng: np.random.Generator) -> int:
    """Plan every agent's tick from its ``Action`` in ``control.choices``; illegal ones STAY.

    A trip home follows GPG with the planners' P_v (``Rates.p``).

    The loop body is written out, not called per agent: a call that takes the state tuples
    costs more than the plan itself.

    Returns:
        0: no robot awaits a choice (every action is given before the tick).
    """
    graph, params, p = static.graph, static.params, episode.rates.p
    world, fleet, control = episode.world, episode.fleet, episode.control
    now = t - params.el_lag
    for i in range(world.agents.shape[0]):
        agent, planner, action = world.agents[i], fleet.planners[i], control.choices[i]
        control.planned[i] = True
        if agent.status != Presence.ACTIVE:  # absent or failed: stands still
            control.kinds[i], control.nodes[i] = Act.REST, agent.position
            continue
        if params.charge_nearest and planner.mode == Mode.DECIDE:
            agent.home = graph.nearest_base[agent.position]  # a free robot's nearest base
        pos, base = agent.position, agent.home
        control.kinds[i], control.nodes[i] = Act.MOVE, pos
        if planner.mode == Mode.DECIDE:
            if pos != base and agent.battery <= agent.b_cons * distance(graph, pos, base):
                start_trip(planner, fleet, i, base, -1, Trip.HOME_BATTERY)
            elif action == Action.RETURN:
                if pos != base:
                    start_trip(planner, fleet, i, base, -1, Trip.HOME_RETURN)
                else:
                    planner.mode = Mode.CHARGING
        if planner.mode == Mode.TRAVEL and pos == base:
            planner.mode = Mode.CHARGING
        if planner.mode == Mode.CHARGING:
            if agent.battery < agent.b_max:
                control.kinds[i] = Act.CHARGE
                continue
            finish_charge(i, planner, fleet, params)  # the policy drives again next tick
            continue
        if planner.mode == Mode.TRAVEL:
            control.nodes[i] = next_step(
                graph, p, world.t_visit, now, pos, base, params.path_rule, rng
            )
            continue
        if Action.NORTH <= action <= Action.EAST:
            u = graph.neighbours[pos, action - FIRST_MOVE]
            if u >= 0 and _move_is_safe(graph, agent, u):
                control.nodes[i] = u
        elif action == Action.WAIT and pos == base:
            control.kinds[i] = Act.REST
    return 0


@kernel
def move_masks(static: Static, episode: Episode, masks: np.ndarray) -> None:
    """Write each agent's legal ``Action`` (1) into ``masks`` (n, len(Action)) int8.

    With ``charge_at="nearest"`` a free robot's home is the base nearest it, as
    ``plan_moves`` will take it.
    """
    graph, world, fleet = static.graph, episode.world, episode.fleet
    nearest = static.params.charge_nearest
    masks[:] = 0
    for i in range(world.agents.shape[0]):
        agent = world.agents[i]
        masks[i, Action.STAY] = 1  # always legal, and the only action while the planner drives
        if fleet.planners[i].mode != Mode.DECIDE or agent.status != Presence.ACTIVE:
            continue
        pos = agent.position
        if nearest:
            agent.home = graph.nearest_base[pos]
        for k in range(4):
            u = graph.neighbours[pos, k]
            if u >= 0 and _move_is_safe(graph, agent, u):
                masks[i, FIRST_MOVE + k] = 1
        masks[i, Action.RETURN] = pos != agent.home or agent.battery < agent.b_max
        masks[i, Action.WAIT] = pos == agent.home


class MovesPlan(NamedTuple):
    """The constants of move mode: none beyond the shared ones (``Static.controller``)."""


def free_patrols(static: Static, episode: Episode) -> None:
    """Taking over a warm fleet: a robot on its way to a scripted target decides afresh.

    A trip home goes on: the planner drives it, as it does the env's own trips home.
    """
    planners = episode.fleet.planners
    patrol = (planners["mode"] == Mode.TRAVEL) & (planners["trip_kind"] == Trip.PATROL)
    planners["mode"][patrol] = Mode.DECIDE


def _build(graph: Graph, config: ModelConfig, d_req: float | None) -> MovesPlan:
    return MovesPlan()


UNIT = Unit(
    names=(),
    summary="the env's move mode: an Action per robot and tick (moves, RETURN, WAIT)",
    plan=plan_moves,
    constants=MovesPlan,
    build=_build,
    action_mode="move",
    mode_code=Controller.MOVES,
    actions=Action,
    masks=move_masks,
    every_tick=True,
    adopt=free_patrols,
    compile_seconds=10,
)
