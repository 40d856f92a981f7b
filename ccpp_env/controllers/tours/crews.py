"""The tours planner's tick (``plan_crews``): crews, reliefs and trips home.

Each slot of ``Routes`` is a cursor that moves along its walk at the walk's speed; at tick t
it is at ``walk[floor(phase + speed t) mod L]``. One robot at a time, the slot's crew, stands
on the cursor: it steps when the cursor steps (one edge, B_cons) and stands still, for free,
when it does not. Per tick, in this order:

1. **Handover.** A relief that waits at its meeting node when the cursor has passed it takes
   the slot; the crew it relieves goes home to charge.
2. **Dispatch.** A slot without a crew, or whose crew's battery would not last until a
   relief sent now could meet the cursor and still carry it home with ``reserve`` moves to
   spare, gets a relief: the fullest robot at the base (a full one if any; otherwise one that
   can still go out, sweep and come back). It goes to the first node of the cursor's path
   that it can reach before the cursor does, and waits there.
3. **Moves.** Crews follow their cursors; reliefs and robots going home take GPG steps; robots
   at the base charge, and once full stay there (charging keeps them full and cleans the
   base). A crew whose next step would leave too little battery to reach the base goes home
   at once: no robot strands.

**What it reads.** The plan is one for the whole fleet, but running it needs only what the
robots at the base know. The routes come from the map, P_v, D_req and the batteries; the
cursors from the clock. A relief's battery is known when it leaves the base, and a crew's
battery follows from it: B_cons per move on the way out (a shortest path), then B_cons per
step of its cursor (``predicted_battery``). The dispatch reads that prediction, never a
crew's battery, and no dirt; the test of the crew's own next step is the crew's own. So the
robots could run it with the departures pooled at the base: ``tests/test_tours.py`` checks
that the prediction is exact and that raising a crew's true battery changes nothing.
"""

from __future__ import annotations

import numpy as np

from ccpp_env.controllers.tours.routes import Crews, Role, Routes
from ccpp_env.core.graph import Graph, distance, within_one_move
from ccpp_env.core.jit import inline_kernel, kernel
from ccpp_env.core.world import Act, World
from ccpp_env.planning.codes import Mode, Stat, Trip
from ccpp_env.planning.decisions import finish_charge, start_trip
from ccpp_env.planning.episode import Episode, Static
from ccpp_env.planning.fleet import Fleet, PlanParams
from ccpp_env.planning.paths import next_step


@inline_kernel
def cursor_node(routes: Routes, k: int, t: int) -> int:
    """The node of slot k's cursor at tick t."""
    w = routes.slot_walk[k]
    start, end = routes.walk_start[w], routes.walk_start[w + 1]
    step = int(routes.slot_phase[k] + routes.walk_speed[w] * t)
    return routes.walk[start + step % (end - start)]


@inline_kernel
def cursor_step(routes: Routes, k: int, t: int) -> int:
    """How many steps slot k's cursor has made by tick t."""
    return int(routes.slot_phase[k] + routes.walk_speed[routes.slot_walk[k]] * t)


@inline_kernel
def predicted_battery(routes: Routes, crews: Crews, params: PlanParams, k: int, t: int) -> float:
    """Slot k's crew's battery at the end of tick t, from its takeover and its cursor alone."""
    steps = cursor_step(routes, k, t) - cursor_step(routes, k, crews.crew_since[k])
    return crews.crew_battery[k] - params.b_cons * steps


@inline_kernel
def meeting(
    graph: Graph, routes: Routes, search: np.ndarray, k: int, t: int
) -> tuple[int, int, int]:
    """Where a relief that leaves the base at tick t meets slot k's cursor.

    Returns:
        (tau, x, steps): the first tick tau >= t whose cursor node x is at most tau - t moves
        from the base, and how many times the cursor steps in ticks t..tau (x differs from
        the node of the tick before).

    The search takes up where slot k's last one stopped (``search[k]``, ``Crews.search``),
    and stores where this one stops. Whether tick tau meets a departure at t, d(base, x_tau)
    <= tau - t, only gets harder as t grows (x_tau, the cursor's node, does not depend on t):
    so every tick that failed the search from t0 fails from t > t0 too, and tau never
    decreases in t. The search from t >= t0 therefore starts at the last tick the one from t0
    looked at (its tau, or its limit less one) unless t has passed it, and the steps of ticks
    t0..t - 1 are taken off the count. Called one tick later each time, a slot's searches
    look at each tick about once: amortised O(1) per call, not a walk along the cursor's path.
    """
    w = routes.slot_walk[k]
    length = routes.walk_start[w + 1] - routes.walk_start[w]
    limit = t + int(length / routes.walk_speed[w]) + 2 * length + 2
    t0, scanned, steps = search[k, 0], search[k, 1], search[k, 2]
    if t0 < 0 or t < t0 or t > scanned:  # nothing to take up: search from t afresh
        scanned, steps = t - 1, 0
        previous = cursor_node(routes, k, scanned)
    else:
        previous = cursor_node(routes, k, t0 - 1)
        for tau in range(t0, t):  # the steps of ticks t0..t - 1 are not this search's
            x = cursor_node(routes, k, tau)
            if x != previous:
                steps -= 1
                previous = x
        previous = cursor_node(routes, k, scanned)
        if distance(graph, graph.base, previous) <= scanned - t:
            search[k, 0], search[k, 1], search[k, 2] = t, scanned, steps
            return scanned, previous, steps
    for tau in range(scanned + 1, limit):
        x = cursor_node(routes, k, tau)
        if x != previous:
            steps += 1
            previous = x
        if distance(graph, graph.base, x) <= tau - t:
            search[k, 0], search[k, 1], search[k, 2] = t, tau, steps
            return tau, x, steps
    search[k, 0], search[k, 1], search[k, 2] = t, limit - 1, steps
    return limit, graph.base, steps  # unreachable: a walk is closed and the map connected


@inline_kernel
def _send_home(i: int, crews: Crews, fleet: Fleet, pos: int, base: int) -> None:
    crews.slot[i] = -1
    if pos == base:
        crews.role[i] = Role.AT_BASE
        fleet.planners[i].mode = Mode.CHARGING
    else:
        crews.role[i] = Role.HOMING
        start_trip(fleet.planners[i], fleet, i, base, -1, Trip.HOME_BATTERY)


@inline_kernel
def _fullest_at_base(world: World, crews: Crews, routes: Routes, params: PlanParams) -> int:
    """A full robot at the base, else the fullest that can still sweep; -1 if none."""
    best, best_battery = -1, -1.0
    for i in range(world.agents.shape[0]):
        battery = world.agents[i].battery
        if crews.role[i] == Role.AT_BASE and battery > best_battery:
            best, best_battery = i, battery
    if best < 0 or best_battery >= params.b_max:
        return best
    sweep = params.b_max / params.b_cons / 4.0  # at least a quarter of a charge of sweeping
    return best if best_battery >= params.b_cons * (2 * routes.far + sweep) else -1


@inline_kernel
def _dispatch(t: int, graph: Graph, routes: Routes, world: World, crews: Crews,
              fleet: Fleet, params: PlanParams) -> None:  # fmt: skip
    b_cons = params.b_cons
    for k in range(crews.crew.shape[0]):
        a = crews.crew[k]
        if crews.relief[k] >= 0:
            continue
        battery = predicted_battery(routes, crews, params, k, t - 1) if a >= 0 else 0.0
        if a >= 0 and battery > b_cons * (3 * routes.far + routes.reserve + 2):
            continue  # far from needing relief: no search
        tau, x, steps = meeting(graph, routes, crews.search, k, t)
        if a >= 0:
            need = b_cons * (steps + distance(graph, x, graph.base) + routes.reserve + 1)
            if battery > need:
                continue
        r = _fullest_at_base(world, crews, routes, params)
        if r < 0:
            return  # nobody to send this tick
        crews.relief[k], crews.meet_tick[k], crews.meet_node[k] = r, tau, x
        crews.relief_battery[k] = world.agents[r].battery - b_cons * distance(graph, graph.base, x)
        crews.role[r], crews.slot[r] = Role.RELIEF, k
        planner = fleet.planners[r]
        planner.mode, planner.target, planner.trip_kind = Mode.TRAVEL, x, Trip.PATROL
        planner.trip_strategy = -1
        fleet.stats[r, Stat.TRIPS] += 1


@inline_kernel
def plan_crews(t: int, static: Static, episode: Episode, rng: np.random.Generator) -> int:
    """Plan tick t of every robot into ``control.kinds`` and ``control.nodes`` (module doc).

    Paths follow GPG with the P_v the planners read (``Episode.rates.p``: the map's, as tours
    asks ``known_p``).

    Returns:
        0: no robot awaits a choice.
    """
    graph, params, routes, crews = (
        static.graph,
        static.params,
        static.controller,
        episode.controller,
    )
    world, fleet, control, p = episode.world, episode.fleet, episode.control, episode.rates.p
    now = t - params.el_lag
    base, b_cons = graph.base, params.b_cons
    for k in range(crews.crew.shape[0]):  # 1. handovers
        r = crews.relief[k]
        if r >= 0 and t > crews.meet_tick[k] and world.agents[r].position == crews.meet_node[k]:
            a = crews.crew[k]
            if a >= 0 and crews.role[a] == Role.CREW and crews.slot[a] == k:
                _send_home(a, crews, fleet, world.agents[a].position, base)
            crews.crew[k], crews.relief[k] = r, -1
            crews.crew_battery[k], crews.crew_since[k] = crews.relief_battery[k], crews.meet_tick[k]
            crews.role[r] = Role.CREW
    _dispatch(t, graph, routes, world, crews, fleet, params)  # 2.
    for i in range(world.agents.shape[0]):  # 3. moves
        agent, planner, role = world.agents[i], fleet.planners[i], crews.role[i]
        pos = agent.position
        control.planned[i] = True
        control.kinds[i], control.nodes[i] = Act.MOVE, pos
        if role == Role.CREW:
            target = cursor_node(routes, crews.slot[i], t)
            if not within_one_move(graph, pos, target):  # behind its cursor
                target = next_step(graph, p, world.t_visit, now, pos, target, params.path_rule, rng)
            spend = b_cons if target != pos else 0.0
            if agent.battery - spend >= b_cons * distance(graph, target, base):
                control.nodes[i] = target
                continue
            _send_home(i, crews, fleet, pos, base)  # its slot's prediction runs low: relieved
            role = crews.role[i]
        if role == Role.RELIEF or role == Role.HOMING:
            goal = base if role == Role.HOMING else crews.meet_node[crews.slot[i]]
            if pos == base and role == Role.HOMING:
                crews.role[i] = Role.AT_BASE
                planner.mode = Mode.CHARGING
                role = Role.AT_BASE
            else:
                control.nodes[i] = next_step(
                    graph, p, world.t_visit, now, pos, goal, params.path_rule, rng
                )
                continue
        if role == Role.AT_BASE:  # charge; a full robot goes on charging: it stays full
            control.kinds[i] = Act.CHARGE
            if planner.mode == Mode.CHARGING and agent.battery >= params.b_max:
                finish_charge(i, planner, fleet, params)  # counts the charge, once
    return 0


@kernel
def adopt_fleet(crews: Crews, world: World, fleet: Fleet, base: int) -> None:
    """Take over a fleet that another controller has run (a warm start).

    No slot is crewed yet, robots at the base charge, and the others go home first.
    """
    crews.crew[:] = -1
    crews.relief[:] = -1
    crews.slot[:] = -1
    for i in range(world.agents.shape[0]):
        _send_home(i, crews, fleet, world.agents[i].position, base)
