"""Copies of the env's episode, and the one compiled call that starts and steps them.

``run_copies`` is the env's only compiled entry: its reset and its step, in both action
modes; the env steps a batch of one, the vector env a batch of K. Every compiled caller of
the tick loop ``advance`` holds a copy of its machine code (numba links callees into each
caller), so one entry rather than one per phase halves what the env's first step compiles.

A compiled call pays a price to take in its arguments: numba types a tuple of arrays by
walking it in Python at every call (about 20 us for the few dozen state arrays of one
copy, measured on map b), more than a tick of 20 robots costs. A numba typed list is typed by
a tag instead, so ``CopyBatch`` keeps the constants and every copy in typed lists. The lists
hold the same arrays as the ``EnvCopy`` tuples of the envs.
"""

from __future__ import annotations

from collections.abc import Sequence
from enum import IntEnum
from typing import Any, NamedTuple

import numpy as np
from numba.typed import List

from ccpp_env.controllers.registry import fill_masks
from ccpp_env.controllers.tick import advance
from ccpp_env.core.dirt import REMAINING
from ccpp_env.core.jit import allocating_entry, kernel
from ccpp_env.envs.observations import CoarseMap, ObsParams, observe
from ccpp_env.planning.codes import NO_CHOICE, Gain, Mode, Trip
from ccpp_env.planning.episode import Episode, Static


class Flag(IntEnum):
    """Columns of ``EnvCopy.flags``: what each robot's info says about it."""

    FORCED_RETURN = 0  #: on a trip home forced by the battery check
    DECIDING = 1  #: its action is taken this step (strategy: it awaits a choice)
    CHECKPOINT = 2  #: the choice awaited is a Return check
    CHARGED = 3  #: the decision awaited follows a full charge (the Wait check's cue)


N_FLAGS = len(Flag)


class Phase(IntEnum):
    """What ``run_copies`` does with its copies."""

    START = 0  #: from tick 0 to the first observation (strategy mode: the first decisions)
    STEP = 1  #: the env's step: take the actions, play, reward, observe


class Status(IntEnum):
    """Entries of ``EnvCopy.status``: what the env's bookkeeping reads after a step."""

    TICK = 0  #: the last completed tick
    WINDOWS = 1  #: D/C windows closed so far
    DIRT = 2  #: dirt on the floor now, D_t


N_STATUS = len(Status)


class RewardParams(NamedTuple):
    """The reward of every robot and step (see the env's Rewards).

    r_i = ``dirt_weight`` L(i) - ``energy_weight`` E(i) - ``requirement_penalty`` excess,
    summed over the step's ticks; the weights are 0 where the reward leaves a term out; with
    ``team`` every robot receives the fleet's mean. A reward beyond the float range is held at
    +-``FLOAT_MAX``.
    """

    dirt_weight: float
    energy_weight: float
    requirement_penalty: float
    team: bool


class EnvStatic(NamedTuple):
    """The constants of the env's episodes.

    Attributes:
        sim: the simulation's constants; its controller is the one the action mode plays.
        obs: what the robots observe.
        reward: the reward's weights.
        max_ticks: the ticks an episode may play.
        every_tick: whether every robot acts at every tick (the mode's ``Unit.every_tick``).
    """

    sim: Static
    obs: ObsParams
    reward: RewardParams
    max_ticks: int
    every_tick: bool


class EnvCopy(NamedTuple):
    """One running episode of the env and what its robots observe.

    Attributes:
        episode: the simulation state.
        rng: the simulation's random generator.
        obs_rng: the generator of the observation's sample of eq. (9) (in strategy mode not
            the simulation's, so that watching never changes the run).
        coarse_map: the running sums of the coarse EL map.
        observations: (n, k) float32, written by every step.
        masks: (n, n_actions) int8, written by every step.
        flags: (n, N_FLAGS) bool, columns ``Flag``, written by every step.
        rewards: (n,) float64 each robot's reward for the last step.
        status: (N_STATUS,) int64, entries ``Status``, written by every step.
    """

    episode: Episode
    rng: np.random.Generator
    obs_rng: np.random.Generator
    coarse_map: CoarseMap
    observations: np.ndarray
    masks: np.ndarray
    flags: np.ndarray
    rewards: np.ndarray
    status: np.ndarray


@kernel
def observe_copy(static: EnvStatic, copy: EnvCopy, one_tick: bool) -> None:
    """Masks, flags and observations of the copy's current state."""
    sim, episode = static.sim, copy.episode
    graph, world, fleet = sim.graph, episode.world, episode.fleet
    moves = static.every_tick
    fill_masks(sim, episode, copy.masks)
    copy.status[Status.TICK] = world.clock[0]
    copy.status[Status.WINDOWS] = episode.metrics.window[0].n_closed
    copy.status[Status.DIRT] = episode.dirt.counters[REMAINING]
    for i in range(fleet.planners.shape[0]):
        planner, flags = fleet.planners[i], copy.flags[i]
        travel = planner.mode == Mode.TRAVEL
        flags[Flag.FORCED_RETURN] = travel and planner.trip_kind == Trip.HOME_BATTERY
        flags[Flag.DECIDING] = planner.mode == Mode.DECIDE if moves else planner.awaiting
        flags[Flag.CHECKPOINT] = planner.awaiting and planner.checkpoint
        flags[Flag.CHARGED] = planner.awaiting and planner.charged
    observe(graph, episode.rates.p, world, fleet, static.obs, copy.coarse_map, copy.obs_rng,
            copy.observations, one_tick, not sim.params.known_p)  # fmt: skip


#: The largest float. A reward beyond it is held there, so that every reward is finite: the
#: excess D_t / D_req - 1 overflows to inf under a subnormal D_req, and a huge price overflows.
FLOAT_MAX = float(np.finfo(np.float64).max)


@kernel
def _saturate(x: float) -> float:
    """``x`` held within [-FLOAT_MAX, FLOAT_MAX] (a finite ``x`` is returned as it is)."""
    return min(max(x, -FLOAT_MAX), FLOAT_MAX)


@kernel
def _reward(params: RewardParams, gains: np.ndarray, rewards: np.ndarray) -> None:
    total = 0.0
    for i in range(rewards.shape[0]):
        reward = (
            params.dirt_weight * gains[i, Gain.DIRT] - params.energy_weight * gains[i, Gain.ENERGY]
        )
        if params.requirement_penalty != 0.0:  # a weight of 0 leaves the term out (0 inf: NaN)
            reward -= params.requirement_penalty * gains[i, Gain.EXCESS]
        rewards[i] = _saturate(reward)
        total += rewards[i]
    if params.team:
        rewards[:] = _saturate(total / rewards.shape[0])


@allocating_entry
def run_copies(
    statics: Sequence[EnvStatic],
    copies: Sequence[EnvCopy],
    actions: np.ndarray,
    played: np.ndarray,
    phase: int,
    only: int,
) -> None:
    """Do ``phase`` (a ``Phase``) to every copy k, or to copy ``only`` alone if it is >= 0.

    ``START`` brings a copy from tick 0 to its first observation (in strategy mode it plays
    tick 1, where every robot decides). ``STEP`` takes ``actions[k]`` (n,), out of range as
    action 0: in move mode a step is one tick; in strategy mode the awaiting robots take
    their choices and the copy plays on to the next decision, within the episode's
    ``max_ticks``. ``played[k]`` gets the ticks played, each copy's ``control.gains`` their
    gains.
    """
    static = statics[0]
    moves, n_actions = static.every_tick, copies[0].masks.shape[1]
    for k in range(len(copies)):
        if only >= 0 and k != only:
            continue
        copy = copies[k]
        episode = copy.episode
        if phase == Phase.START:
            wanted = 1  # strategy mode: every robot decides at tick 1 (move mode: no tick)
        else:
            control, planners = episode.control, episode.fleet.planners
            for i in range(planners.shape[0]):
                action = actions[k, i]
                if action < 0 or action >= n_actions:
                    action = 0  # out of range: STAY or NOOP
                control.choices[i] = action if moves or planners[i].awaiting else NO_CHOICE
            control.gains[:] = 0.0
            wanted = 1 if moves else static.max_ticks - episode.world.clock[0]
        # advance completes an open tick (robots awaiting choices) even when wanted is 0
        plays = phase == Phase.STEP or not moves
        played[k] = advance(static.sim, episode, copy.rng, wanted)[0] if plays else 0
        if phase == Phase.STEP:
            _reward(static.reward, episode.control.gains, copy.rewards)
        observe_copy(static, copy, moves and phase == Phase.STEP)


def new_copy(
    episode: Episode,
    rng: np.random.Generator,
    obs_rng: np.random.Generator,
    coarse_map: CoarseMap,
    n_observations: int,
    n_actions: int,
) -> EnvCopy:
    """A copy of ``episode`` whose robots observe ``n_observations`` values each."""
    n = episode.world.agents.shape[0]
    return EnvCopy(
        episode=episode,
        rng=rng,
        obs_rng=obs_rng,
        coarse_map=coarse_map,
        observations=np.zeros((n, n_observations), dtype=np.float32),
        masks=np.zeros((n, n_actions), dtype=np.int8),
        flags=np.zeros((n, N_FLAGS), dtype=np.bool_),
        rewards=np.zeros(n),
        status=np.zeros(N_STATUS, dtype=np.int64),
    )


class CopyBatch:
    """K copies of one env's episode (one map, one config, one mode), stepped together.

    Args:
        static: the constants of every copy.
        copies: the K copies.
    """

    def __init__(self, static: EnvStatic, copies: Sequence[EnvCopy]) -> None:
        self._statics = _list_of(static)
        self._copies = _list_of(copies[0])
        for copy in copies[1:]:
            _append(self._copies, copy)
        self._played = np.zeros(len(copies), dtype=np.int64)

    def replace(self, k: int, copy: EnvCopy) -> None:
        """Take in copy k's new episode."""
        _set(self._copies, k, copy)

    def start(self, k: int) -> None:
        """Bring copy k from tick 0 to its first observation."""
        run_copies(self._statics, self._copies, _NO_ACTIONS, self._played, _START, k)

    def step(self, actions: np.ndarray) -> np.ndarray:
        """Step every copy with ``actions`` (K, n); an action out of range counts as 0.

        Returns:
            The ticks each copy played (K,), an array reused by the next call.
        """
        run_copies(self._statics, self._copies, actions, self._played, _STEP, -1)
        return self._played


# The typed lists are made and changed in compiled, cached functions: numba compiles a
# typed list's own methods, called from Python, afresh in every process (about 2 s for the
# env's two item types, when a process makes its first env).


@allocating_entry
def _list_of(item: Any) -> Any:
    """A typed list holding ``item``."""
    items = List()
    items.append(item)
    return items


@allocating_entry
def _append(items: Any, item: Any) -> None:
    items.append(item)


@allocating_entry
def _set(items: Any, k: int, item: Any) -> None:
    items[k] = item


#: The actions of a call that takes none (every call passes the same array type).
_NO_ACTIONS = np.zeros((0, 0), dtype=np.int64)
#: The phases as plain ints: numba types an IntEnum argument in Python at every call (about
#: 10 us, against 1 us for an int).
_START, _STEP = int(Phase.START), int(Phase.STEP)
