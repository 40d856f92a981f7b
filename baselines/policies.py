"""The paper's scripted agents as policies of ``parallel_env(action_mode="strategy")``.

``ScriptedPolicy`` decides for every robot the env asks, with the planning layer's own code:
AMTDS's epsilon-greedy choice and Q update (eqs. 14-15), the requirement estimate and the
self-contribution test (eqs. 9-13) for Return, Wait and docking. By default it draws from the
env's own generator in the scripted order, so that with ``sequential_decisions=True`` an
episode repeats ``run_trial`` exactly; with the env's default (all robots that must decide at
a tick decide in one step) the draws come in another order and episodes match ``run_trial``
in distribution (``tests/test_baselines.py`` checks both).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ccpp_env.config import REGIMES, RETURN_MODES, STRATEGIES
from ccpp_env.envs import CCPPEnv
from ccpp_env.envs.strategy import Choice
from ccpp_env.planning.controller import choose_target, wants_to_save
from ccpp_env.planning.fleet import (
    AMTDS,
    AMTDS_ESC,
    PATROL,
    STAT_CHARGES,
    STAT_FORCED_HOME,
    STAT_RETURNS,
    STAT_TRIPS,
)
from ccpp_env.planning.meta import select_strategy, trip_reward, update_q
from ccpp_env.planning.paths import can_reach


class ScriptedPolicy:
    """R, PGS, RS, BNPS, AMTDS or AMTDS/ESC, with the usual, Return, Wait or both behaviours.

    Docking (``return_mode="dock"``, ``both``) rests T_check ticks as WAITs of T_wait ticks,
    which lands on the same ticks when T_wait divides T_check (20 and 100 in the paper).

    Args:
        strategy: a name of ``ccpp_env.STRATEGIES``.
        regime: ``usual``, ``return``, ``wait`` or ``both``.
        return_mode: ``charge`` or ``dock`` (``both`` always docks after a Return).
        seed: seed of an own random generator; None (default) draws from the env's generator,
            so that with ``sequential_decisions=True`` an episode repeats ``run_trial`` with
            the same seed exactly.
    """

    def __init__(
        self, strategy: str = "amtds-esc", regime: str = "usual", return_mode: str = "charge",
        seed: int | None = None,
    ) -> None:  # fmt: skip
        for name, value, allowed in (
            ("strategy", strategy, STRATEGIES),
            ("regime", regime, REGIMES),
            ("return_mode", return_mode, RETURN_MODES),
        ):
            if value not in allowed:
                raise ValueError(
                    f"{name}={value!r} is not valid; choose one of {', '.join(allowed)}"
                )
        self.controller = STRATEGIES[strategy]
        self.use_return = regime in ("return", "both")
        self.use_wait = regime in ("wait", "both")
        self.dock = regime == "both" or return_mode == "dock"
        self.seed = seed
        self._env: CCPPEnv | None = None

    def reset(self, env: CCPPEnv) -> None:
        """Start a new episode of ``env`` (call after ``env.reset``)."""
        n = env.config.n_agents
        self._env = env
        self.rng = env.driver.rng if self.seed is None else np.random.default_rng(self.seed)
        self.q = np.zeros((n, 4))
        self.updated_trip = np.full(n, -1)  # the trip whose reward Q already has
        self.returned = np.zeros(n, dtype=bool)  # the running charge ended a Return
        self.docking = np.zeros(n, dtype=bool)
        self.dock_left = np.zeros(n, dtype=np.int64)  # ticks of the docking period left

    def act(self, observations: dict[str, Any]) -> dict[str, int]:
        """Choices of every robot (NOOP for those the env does not ask)."""
        env = self._env
        assert env is not None, "call reset(env) first"
        planners = env.driver.fleet.planners
        actions = {}
        for i, agent in enumerate(env.possible_agents):
            if agent not in observations:
                continue
            actions[agent] = int(Choice.NOOP)
            if planners[i].awaiting:
                checkpoint = planners[i].checkpoint
                actions[agent] = int(self._checkpoint(i) if checkpoint else self._decide(i))
        return actions

    @property
    def _driver(self) -> Any:
        assert self._env is not None, "call reset(env) first"
        return self._env.driver

    def _save(self, i: int, target: int) -> bool:
        d = self._driver
        return bool(wants_to_save(i, d.tick, target, d.graph, d.world, d.fleet, d.params, self.rng))

    def _checkpoint(self, i: int) -> Choice:
        """The Return check (Sec. 4.3.1); the env asks only when b < k_return B_max."""
        if self.use_return and self._save(i, int(self._driver.fleet.planners[i].target)):
            self.returned[i] = True
            return Choice.RETURN
        return Choice.NOOP

    def _learn(self, i: int) -> None:
        """On arrival at a strategy's target: the reward of eq. (14), the update of eq. (15)."""
        d = self._driver
        planner, stats = d.fleet.planners[i], d.fleet.stats[i]
        trip = int(stats[STAT_TRIPS] + stats[STAT_FORCED_HOME] + stats[STAT_RETURNS])
        if (
            self.controller >= AMTDS
            and planner.trip_kind == PATROL
            and planner.trip_strategy >= 0
            and self.updated_trip[i] != trip
        ):
            u = trip_reward(
                float(planner.trip_dirt), float(planner.trip_energy), int(planner.trip_len),
                self.controller == AMTDS_ESC,
            )  # fmt: skip
            if not math.isnan(u):
                update_q(self.q[i], int(planner.trip_strategy), u, d.params.q_alpha)
        self.updated_trip[i] = trip

    def _strategy(self, i: int) -> int:
        if self.controller >= AMTDS:
            return int(select_strategy(self.q[i], self._driver.params.epsilon, self.rng))
        return self.controller

    def _decide(self, i: int) -> Choice:
        """A decision, in the scripted agent's order of draws (``plan_fleet``)."""
        d = self._driver
        self._learn(i)
        agent, planner = d.world.agents[i], d.fleet.planners[i]
        charged = (
            agent.position == d.graph.base
            and agent.battery >= d.config.b_max
            and planner.moved_since_charge == 0
            and d.fleet.stats[i, STAT_CHARGES] > 0
        )
        if charged and self.returned[i] and self.dock:  # a Return's charge: dock T_check
            self.docking[i], self.dock_left[i] = True, d.config.t_check
        self.returned[i] = False
        if self.docking[i] and self.dock_left[i] > 0:
            self.dock_left[i] -= d.config.t_wait
            return Choice.WAIT
        check = self.docking[i] or (charged and self.use_wait)
        strategy = self._strategy(i)
        if not check:
            return Choice(strategy + 1)
        target = self._preview(i, strategy)  # U_f (eq. 11) needs the next target first
        base = d.graph.base
        reachable = can_reach(d.graph, agent.battery, d.config.b_cons, agent.position, target)
        if reachable and target != agent.position and self._save(i, target):
            if self.docking[i]:
                self.dock_left[i] = d.config.t_check - d.config.t_wait
            return Choice.WAIT
        self.docking[i] = False
        d.preset_target(i, target if reachable else base)
        return Choice(strategy + 1)

    def _preview(self, i: int, strategy: int) -> int:
        d = self._driver
        return int(
            choose_target(
                strategy,
                i,
                d.tick,
                d.graph,
                d.rows,
                d.world.agents,
                d.world.t_visit,
                d.order,
                d.fleet.planners[i],
                d.params,
                self.rng,
            )  # fmt: skip
        )
