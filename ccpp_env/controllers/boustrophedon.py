"""Strategy ``boustrophedon``: each robot sweeps its own strip of the floor, back and forth.

The coverage baseline: no dirt model, no requirement, no rest. The floor's nodes are put in
boustrophedon (ox-turning) order, row by row from the top, left to right on even rows and
right to left on odd ones, and the order is cut into ``n_agents`` runs of (nearly) equal
length, one per robot. A robot walks to the next node of its run, and at the run's ends
turns back; between two nodes that are not neighbours (a wall, a row's end) it takes a GPG
path, cleaning on the way. Before each step it checks that the battery left after it still
reaches its base (b - B_cons >= B_cons d(next, base)); if not it goes home, charges to
full, and goes back to where it left its run. A robot whose run is empty (more robots than
nodes), or beyond a full battery's reach, stays at the base.

It reads no dirt and no P_v (beyond GPG's tie-break of the path between two nodes), so its
D shows what covering the floor evenly gives on a map whose dirt is not even, and its C
is about the most a fleet that never rests spends.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ccpp_env.controllers.unit import Unit
from ccpp_env.core.graph import Graph, distance
from ccpp_env.core.jit import inline_kernel
from ccpp_env.core.world import Act
from ccpp_env.planning.codes import Controller, Mode, Stat, Trip
from ccpp_env.planning.decisions import finish_charge, start_trip
from ccpp_env.planning.episode import Episode, Static
from ccpp_env.planning.paths import next_step
from ccpp_env.planning.presence import Presence

if TYPE_CHECKING:
    from ccpp_env.config import ModelConfig


class Strips(NamedTuple):
    """The constants: the floor in boustrophedon order, cut into one run per robot.

    Attributes:
        order: (m,) int64 every node, in boustrophedon order.
        start: (n + 1,) int64 robot i's run is ``order[start[i]:start[i + 1]]``.
    """

    order: np.ndarray
    start: np.ndarray


class Cursors(NamedTuple):
    """The state: where each robot is along its run.

    Attributes:
        at: (n,) int64 the index into ``Strips.order`` of the robot's next node.
        step: (n,) int64 +1 or -1, the direction it walks its run in.
    """

    at: np.ndarray
    step: np.ndarray


def boustrophedon_order(node_index: np.ndarray) -> np.ndarray:
    """The nodes of a grid (``Graph.node_index``, -1 on walls) row by row, turning at each end."""
    rows = [row if r % 2 == 0 else row[::-1] for r, row in enumerate(node_index)]
    order = np.concatenate(rows) if rows else np.zeros(0, dtype=np.int64)
    return order[order >= 0].astype(np.int64)


def build(graph: Graph, config: ModelConfig, d_req: float | None) -> Strips:
    """The order and the runs: robot i gets nodes [floor(i m / n), floor((i + 1) m / n))."""
    order = boustrophedon_order(graph.node_index)
    n, m = config.n_agents, order.shape[0]
    return Strips(order=order, start=(np.arange(n + 1, dtype=np.int64) * m) // n)


def init(static: Static, config: ModelConfig) -> Cursors:
    """Tick 0: each robot heads for the first node of its run."""
    start = static.controller.start
    return Cursors(at=start[:-1].copy(), step=np.ones(config.n_agents, dtype=np.int64))


@inline_kernel
def _next_node(strips: Strips, cursors: Cursors, i: int, pos: int, home: int) -> int:
    """Robot i's node to walk to; once it stands on it, the next one (turning at the ends)."""
    lo, hi = strips.start[i], strips.start[i + 1]
    if hi <= lo:
        return home
    k = cursors.at[i]
    if strips.order[k] == pos and hi - lo > 1:
        if not lo <= k + cursors.step[i] < hi:
            cursors.step[i] = -cursors.step[i]
        k += cursors.step[i]
        cursors.at[i] = k
    return strips.order[k]


@inline_kernel
def plan_strips(t: int, static: Static, episode: Episode, rng: np.random.Generator) -> int:
    """Plan tick t of every robot into ``control.kinds`` and ``control.nodes`` (module doc).

    Returns:
        0: no robot awaits a choice.
    """
    graph, params, strips = static.graph, static.params, static.controller
    world, fleet, control, cursors = (
        episode.world,
        episode.fleet,
        episode.control,
        episode.controller,
    )
    p, now = episode.rates.p, t - params.el_lag
    for i in range(world.agents.shape[0]):
        agent, planner = world.agents[i], fleet.planners[i]
        pos, home = agent.position, agent.home
        control.planned[i] = True
        control.kinds[i], control.nodes[i] = Act.MOVE, pos
        if agent.status != Presence.ACTIVE:  # absent or failed: stands still
            control.kinds[i] = Act.REST
            continue
        homing = planner.mode == Mode.TRAVEL and planner.trip_kind != Trip.PATROL
        if homing and pos == home:
            planner.mode, homing = Mode.CHARGING, False
        if planner.mode == Mode.CHARGING or planner.mode == Mode.RESTING:
            if agent.battery < agent.b_max:
                planner.mode = Mode.CHARGING
                control.kinds[i] = Act.CHARGE
                continue
            finish_charge(i, planner, fleet, params)
        if not homing:
            target = _next_node(strips, cursors, i, pos, home)
            if planner.mode != Mode.TRAVEL:  # a shift begins
                planner.mode, planner.trip_kind, planner.trip_strategy = (
                    Mode.TRAVEL,
                    Trip.PATROL,
                    -1,
                )
                fleet.stats[i, Stat.TRIPS] += 1
            planner.target = target
            step = next_step(graph, p, world.t_visit, now, pos, target, params.path_rule, rng)
            if agent.battery - agent.b_cons >= agent.b_cons * distance(graph, step, home):
                control.nodes[i] = step
                continue
            if pos == home:  # at its base: charge, or stay if even a full battery is short
                if agent.battery < agent.b_max:
                    planner.mode = Mode.CHARGING
                    control.kinds[i] = Act.CHARGE
                else:
                    control.kinds[i] = Act.REST
                continue
            start_trip(planner, fleet, i, home, -1, Trip.HOME_BATTERY)
        control.nodes[i] = next_step(graph, p, world.t_visit, now, pos, home, params.path_rule,
                                     rng)  # fmt: skip
    return 0


UNIT = Unit(
    names=("boustrophedon",),
    codes=(Controller.OWN,),
    summary="the coverage baseline: each robot sweeps its strip of the floor back and forth",
    plan=plan_strips,
    constants=Strips,
    build=build,
    init=init,
    regimes=("usual",),
    regime_reason="its robots never rest: the regimes' rests are the scripted agents'",
    compile_seconds=10,
)
