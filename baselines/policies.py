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
from ccpp_env.planning.codes import CHOICE_OF_STRATEGY, Choice, Controller, Stat, Trip
from ccpp_env.planning.decisions import choose_target, wants_to_save
from ccpp_env.planning.meta import select_strategy, trip_reward, update_q
from ccpp_env.planning.paths import can_reach
from ccpp_env.simulation import Episode, Static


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
        self.rng = env.rng if self.seed is None else np.random.default_rng(self.seed)
        self.q = np.zeros((n, 4))
        self.updated_trip = np.full(n, -1)  # the trip whose reward Q already has
        self.returned = np.zeros(n, dtype=bool)  # the running charge ended a Return
        self.docking = np.zeros(n, dtype=bool)
        self.dock_left = np.zeros(n, dtype=np.int64)  # ticks of the docking period left

    def act(self, observations: dict[str, Any], infos: dict[str, Any]) -> dict[str, int]:
        """Choices of every robot: NOOP, unless ``infos[agent]["deciding"]``.

        ``infos`` are the env's last infos: ``deciding``, ``checkpoint`` (a Return check)
        and ``charged`` (the decision follows a full charge) say what each robot is asked.
        """
        env = self._env
        assert env is not None, "call reset(env) first"
        actions = {}
        for i, agent in enumerate(env.possible_agents):
            if agent not in observations:
                continue
            actions[agent] = int(Choice.NOOP)
            info = infos[agent]
            if info["deciding"]:
                decision = self._checkpoint(i) if info["checkpoint"] else self._decide(i, info)
                actions[agent] = int(decision)
        return actions

    @property
    def _episode(self) -> Episode:
        assert self._env is not None, "call reset(env) first"
        return self._env.episode

    @property
    def _static(self) -> Static:
        assert self._env is not None, "call reset(env) first"
        return self._env.static.sim

    def _save(self, i: int, target: int) -> bool:
        e, s = self._episode, self._static
        tick = int(e.world.clock[0])
        return bool(wants_to_save(i, tick, target, s.graph, e.world, e.fleet, s.params, self.rng))

    def _checkpoint(self, i: int) -> Choice:
        """The Return check (Sec. 4.3.1); the env asks only when b < k_return B_max."""
        if self.use_return and self._save(i, int(self._episode.fleet.planners[i].target)):
            self.returned[i] = True
            return Choice.RETURN
        return Choice.NOOP

    def _learn(self, i: int) -> None:
        """On arrival at a strategy's target: the reward of eq. (14), the update of eq. (15)."""
        fleet, params = self._episode.fleet, self._static.params
        planner, stats = fleet.planners[i], fleet.stats[i]
        trip = int(stats[Stat.TRIPS] + stats[Stat.FORCED_HOME] + stats[Stat.RETURNS])
        if (
            self.controller >= Controller.AMTDS
            and planner.trip_kind == Trip.PATROL
            and planner.trip_strategy >= 0
            and self.updated_trip[i] != trip
        ):
            u = trip_reward(
                float(planner.trip_dirt), float(planner.trip_energy), int(planner.trip_len),
                self.controller == Controller.AMTDS_ESC,
            )  # fmt: skip
            if not math.isnan(u):
                update_q(self.q[i], int(planner.trip_strategy), u, params.q_alpha)
        self.updated_trip[i] = trip

    def _strategy(self, i: int) -> int:
        if self.controller >= Controller.AMTDS:
            return int(select_strategy(self.q[i], self._static.params.epsilon, self.rng))
        return self.controller

    def _decide(self, i: int, info: dict[str, Any]) -> Choice:
        """A decision, in the scripted agent's order of draws (``plan_fleet``)."""
        env, graph = self._env, self._static.graph
        assert env is not None
        self._learn(i)
        agent, config = self._episode.world.agents[i], env.config
        charged = info["charged"]
        if charged and self.returned[i] and self.dock:  # a Return's charge: dock T_check
            self.docking[i], self.dock_left[i] = True, config.t_check
        self.returned[i] = False
        if self.docking[i] and self.dock_left[i] > 0:
            self.dock_left[i] -= config.t_wait
            return Choice.WAIT
        check = self.docking[i] or (charged and self.use_wait)
        strategy = self._strategy(i)
        if not check:
            return Choice(strategy + CHOICE_OF_STRATEGY)
        target = self._preview(i, strategy)  # U_f (eq. 11) needs the next target first
        reachable = can_reach(graph, agent.battery, config.b_cons, agent.position, target)
        if reachable and target != agent.position and self._save(i, target):
            if self.docking[i]:
                self.dock_left[i] = config.t_check - config.t_wait
            return Choice.WAIT
        self.docking[i] = False
        env.preset_target(i, target if reachable else graph.base)
        return Choice(strategy + CHOICE_OF_STRATEGY)

    def _preview(self, i: int, strategy: int) -> int:
        e, s = self._episode, self._static
        return int(
            choose_target(
                strategy,
                i,
                int(e.world.clock[0]),
                s.graph,
                s.rows,
                e.world.agents,
                e.world.t_visit,
                e.order,
                e.fleet.planners[i],
                s.params,
                self.rng,
            )  # fmt: skip
        )
