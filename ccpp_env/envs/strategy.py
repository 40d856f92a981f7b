"""Strategy-level control (``action_mode="strategy"``): the paper's decisions, taken outside.

An agent decides when the scripted agent would: at the start, on reaching its target, after a
full charge or a rest, and at the Return checkpoints (after every T_check ticks of moving with
b < k_return B_max). It picks one of ``Choice``; GPG, the battery check and charging run
inside. ``ccpp_env.simulation.advance`` plays ticks until some agent must decide, so one
env step can span many ticks.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np

from ccpp_env.core.graph import Graph
from ccpp_env.core.jit import kernel
from ccpp_env.core.world import World
from ccpp_env.envs.observations import CoarseMap, ObsParams, observe
from ccpp_env.planning.fleet import CHARGING, PATROL, TRAVEL, Fleet


class Choice(IntEnum):
    """The actions of ``action_mode="strategy"``."""

    NOOP = 0  #: not deciding; at a checkpoint: keep going to the current target
    R = 1  #: random target (Sec. 3.3.1)
    PGS = 2  #: probabilistic greedy selection
    RS = 3  #: repulsive selection, eq. (6)
    BNPS = 4  #: balanced neighbour-preferential selection
    RETURN = 5  #: go home (cleaning on the way) and charge to full
    WAIT = 6  #: rest T_wait ticks at the base


N_CHOICES = len(Choice)


@kernel
def fill_choice_masks(
    world: World, fleet: Fleet, base: int, b_max: float, masks: np.ndarray
) -> None:
    """Legal choices: only NOOP for robots the env does not ask; see ``Choice``."""
    masks[:] = 0
    for i in range(world.agents.shape[0]):
        planner, agent = fleet.planners[i], world.agents[i]
        at_base = agent.position == base
        if not planner.awaiting:
            masks[i, Choice.NOOP] = 1
            continue
        masks[i, Choice.NOOP] = planner.checkpoint  # at a checkpoint: keep going
        for choice in range(Choice.R, Choice.BNPS + 1):
            masks[i, choice] = 1
        masks[i, Choice.RETURN] = not at_base or agent.battery < b_max
        masks[i, Choice.WAIT] = at_base and not planner.checkpoint


@kernel
def strategy_status(fleet: Fleet, charging: np.ndarray, homing: np.ndarray) -> None:
    """Per robot: charging at the base; on a trip home (a RETURN or the battery check)."""
    for i in range(fleet.planners.shape[0]):
        planner = fleet.planners[i]
        charging[i] = planner.mode == CHARGING
        homing[i] = planner.mode == TRAVEL and planner.trip_kind != PATROL


@kernel
def observe_fleet(
    graph: Graph,
    world: World,
    fleet: Fleet,
    obs_params: ObsParams,
    coarse_map: CoarseMap,
    obs_rng: np.random.Generator,
    observations: np.ndarray,
    masks: np.ndarray,
) -> None:
    """Masks and observations of the robots in strategy mode."""
    n = world.agents.shape[0]
    charging = np.empty(n, dtype=np.bool_)
    homing = np.empty(n, dtype=np.bool_)
    strategy_status(fleet, charging, homing)
    recent_count = np.empty(n, dtype=np.int64)
    for i in range(n):
        recent_count[i] = fleet.planners[i].recent_count
    fill_choice_masks(world, fleet, graph.base, obs_params.b_max, masks)
    observe(graph, world, charging, homing, fleet.recent, recent_count, obs_params, coarse_map,
            obs_rng, observations)  # fmt: skip
