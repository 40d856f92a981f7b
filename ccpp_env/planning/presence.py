"""Robots that fail, get repaired and join mid-run (``docs/scenarios.md``).

A robot's ``status`` (``AGENT_DTYPE``) is ``Presence.ACTIVE``, ``ABSENT`` (not joined yet)
or ``FAILED`` (stopped, for good or until ``resume_at``). An inactive robot stands where it
is: it neither moves, nor charges, nor cleans, nor spends energy, and no planner plans it.
At the start of every tick, before anyone plans, scheduled joins, repairs and failures take
effect (a scheduled failure also hits a robot already under repair: its own repair time, or
for good, replaces the running one; a robot failed for good stays so), then each active
robot fails with probability ``failure_rate``.
"""

from __future__ import annotations

from enum import IntEnum
from typing import NamedTuple

import numpy as np

from ccpp_env.core.jit import inline_kernel, kernel
from ccpp_env.core.world import World
from ccpp_env.planning.codes import Check, Mode, Trip
from ccpp_env.planning.fleet import Fleet

#: ``resume_at`` of a robot that never comes back.
FOREVER = 2**62


class Presence(IntEnum):
    """Whether a robot takes part (``status`` of ``AGENT_DTYPE``); 0, the default, is active."""

    ACTIVE = 0  #: plans, moves, charges, cleans
    ABSENT = 1  #: has not joined yet (it joins at ``resume_at``, at its home, full)
    FAILED = 2  #: stopped where it stands until ``resume_at`` (``FOREVER``: for good)


class Events(NamedTuple):
    """The failure process of an episode (built from ``ModelConfig``).

    Attributes:
        fail_robot: (k,) int64 the robot of each scheduled failure.
        fail_tick: (k,) int64 the tick it fails at.
        fail_repair: (k,) int64 ticks until it works again (0: for good).
        rate: per robot and tick, the probability that an active robot fails.
        repair: ticks until a robot failed at random works again (0: for good).
        any: whether anything ever happens, a join included (else the tick loop skips this).
    """

    fail_robot: np.ndarray
    fail_tick: np.ndarray
    fail_repair: np.ndarray
    rate: float
    repair: int
    any: bool


def no_events() -> Events:
    """The paper's setting: every robot works from tick 1 to the end."""
    empty = np.zeros(0, dtype=np.int64)
    return Events(empty, empty, empty, 0.0, 0, False)


@inline_kernel
def fail_robot(world: World, i: int, t: int, repair: int) -> None:
    """Robot i stops where it stands at tick t, for ``repair`` ticks (0: for good)."""
    agent = world.agents[i]
    agent.status = Presence.FAILED
    agent.resume_at = t + repair if repair > 0 else FOREVER
    agent.vacuumed = 0
    agent.energy = 0.0


@inline_kernel
def resume_robot(world: World, fleet: Fleet, i: int, joined: bool) -> None:
    """Robot i works again: it decides afresh (a joining robot at its home, full)."""
    agent, planner = world.agents[i], fleet.planners[i]
    agent.status = Presence.ACTIVE
    agent.resume_at = 0
    if joined:
        agent.position = agent.home
        agent.battery = agent.b_max
    planner.mode = Mode.DECIDE
    planner.target = agent.position
    planner.trip_kind = Trip.PATROL
    planner.trip_strategy = -1
    planner.pending = Check.NONE
    planner.rest_left = 0
    planner.awaiting = False


@kernel
def update_presence(
    t: int, events: Events, world: World, fleet: Fleet, rng: np.random.Generator
) -> None:
    """Apply tick t's joins, repairs and failures (before any robot plans tick t)."""
    agents = world.agents
    for i in range(agents.shape[0]):
        agent = agents[i]
        if agent.status != Presence.ACTIVE and agent.resume_at == t:
            resume_robot(world, fleet, i, agent.status == Presence.ABSENT)
    for k in range(events.fail_robot.shape[0]):
        i = events.fail_robot[k]
        gone = agents[i].status == Presence.FAILED and agents[i].resume_at == FOREVER
        if events.fail_tick[k] == t and agents[i].status != Presence.ABSENT and not gone:
            fail_robot(world, i, t, events.fail_repair[k])  # also one under repair
    if events.rate > 0.0:
        for i in range(agents.shape[0]):
            if agents[i].status == Presence.ACTIVE and rng.random() < events.rate:
                fail_robot(world, i, t, events.repair)


def build_events(
    failure_schedule: tuple[tuple[int, ...], ...],
    failure_rate: float,
    repair_time: int | None,
    join_schedule: tuple[tuple[int, int], ...] = (),
) -> Events:
    """The ``Events`` of a config's failure and join options (validated by ``ModelConfig``).

    The joins themselves are the absent robots' ``resume_at`` (``new_episode``); they count
    in ``any``, so that ``update_presence`` runs to let them in.
    """
    rows = np.array([(*row, 0)[:3] for row in failure_schedule], dtype=np.int64).reshape(-1, 3)
    repair = 0 if repair_time is None else int(repair_time)
    happens = bool(len(rows)) or failure_rate > 0.0 or bool(join_schedule)
    return Events(rows[:, 0].copy(), rows[:, 1].copy(), rows[:, 2].copy(), float(failure_rate),
                  repair, happens)  # fmt: skip
