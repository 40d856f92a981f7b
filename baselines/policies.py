"""The paper's scripted agents as policies of ``parallel_env(action_mode="strategy")``.

``ScriptedPolicy`` decides for every robot the env asks with the paper's agent itself, the
compiled ``scripted_decision`` and ``scripted_return`` that ``run_trial``'s planner calls
(strategy choice, target, the energy-saving tests of eqs. 9-13), and its Q update
(``finish_trip``, eqs. 14-15). What it keeps is the agent's memory the env does not: Q(s),
which trip Q has learned from, and a docking period under way. By default it draws from the
env's own generator in the scripted order, so that with ``sequential_decisions=True`` an
episode repeats ``run_trial`` exactly; with the env's default (all robots that must decide at
a tick decide in one step) the draws come in another order and episodes match ``run_trial``
in distribution (``tests/test_baselines.py`` checks both).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ccpp_env.checks import check_choice
from ccpp_env.config import PAPER_STRATEGIES, REGIMES, RETURN_MODES, STRATEGIES
from ccpp_env.envs import CCPPEnv
from ccpp_env.planning.codes import CHOICE_OF_STRATEGY, N_STRATEGIES, Check, Choice, Stat
from ccpp_env.planning.decisions import finish_trip, scripted_decision, scripted_return
from ccpp_env.planning.fleet import PlanParams
from ccpp_env.simulation import Episode, Static


class ScriptedPolicy:
    """R, PGS, RS, BNPS, AMTDS or AMTDS/ESC, with the usual, Return, Wait or both behaviours.

    Docking (``return_mode="dock"``, ``both``) rests T_check ticks as WAITs of T_wait ticks,
    which lands on the same ticks when T_wait divides T_check (20 and 100 in the paper).

    Args:
        strategy: one of the paper's strategies (``ccpp_env.PAPER_STRATEGIES``).
        regime: ``usual``, ``return``, ``wait``, ``both`` or ``release`` (with the env's
            ``release_*`` options).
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
            ("strategy", strategy, PAPER_STRATEGIES),
            ("regime", regime, REGIMES),
            ("return_mode", return_mode, RETURN_MODES),
        ):
            check_choice(name, value, allowed)
        self.controller = int(STRATEGIES[strategy])
        self.use_return = regime in ("return", "both")
        self.use_wait = regime in ("wait", "both", "release")
        self.release = regime == "release"
        self.dock = regime == "both" or return_mode == "dock"
        self.seed = seed
        self.params: PlanParams | None = None
        self._env: CCPPEnv | None = None
        self._agent_static: Static | None = None  # the env's constants, this agent's params

    def reset(self, env: CCPPEnv) -> None:
        """Start a new episode of ``env`` (call after ``env.reset``)."""
        n = env.config.n_agents
        self._env = env
        self.rng = env.rng if self.seed is None else np.random.default_rng(self.seed)
        # The env's planner parameters, with this agent's controller and regime.
        sim = env.static.sim
        self.params = sim.params._replace(
            controller=self.controller, use_return=self.use_return, use_wait=self.use_wait,
            dock=self.dock,
        )  # fmt: skip
        release = sim.controller.release._replace(active=self.release)
        self._agent_static = sim._replace(  # built once
            params=self.params, controller=sim.controller._replace(release=release)
        )
        self.q = np.zeros((n, N_STRATEGIES))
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

    def _checkpoint(self, i: int) -> Choice:
        """The Return test (Sec. 4.3.1); the env asks only when b < k_return B_max."""
        e, static = self._episode, self._agent_static
        assert static is not None
        if scripted_return(i, int(e.world.clock[0]), static, e, self.rng):
            self.returned[i] = True
            return Choice.RETURN
        return Choice.NOOP

    def _learn(self, i: int) -> None:
        """Once per trip, on arrival at a strategy's target: eqs. (14)-(15) on Q(s)."""
        fleet = self._episode.fleet
        stats = fleet.stats[i]
        assert self.params is not None
        trip = int(stats[Stat.TRIPS] + stats[Stat.FORCED_HOME] + stats[Stat.RETURNS])
        if self.updated_trip[i] != trip:
            finish_trip(fleet.planners[i], self.q[i], self.params)
        self.updated_trip[i] = trip

    def _decide(self, i: int, info: dict[str, Any]) -> Choice:
        """A decision, in the scripted agent's order of draws (``plan_fleet``)."""
        env, e, static = self._env, self._episode, self._agent_static
        assert env is not None and static is not None
        self._learn(i)
        config, charged = env.config, info["charged"]
        pending = Check.NONE
        if charged and self.returned[i] and self.dock:
            pending = Check.DOCK_NOW  # a Return's charge: dock T_check without a test
        self.returned[i] = False
        if self.docking[i] and self.dock_left[i] > 0:  # docking on, as WAITs of T_wait
            self.dock_left[i] -= config.t_wait
            return Choice.WAIT
        if pending == Check.NONE and self.docking[i]:
            pending = Check.DOCK
        elif pending == Check.NONE and charged and self.use_wait:
            pending = Check.WAIT
        strategy, target, rest = scripted_decision(
            i, int(e.world.clock[0]), pending, static, e, self.q[i], self.rng
        )
        if rest == Check.DOCK:
            self.docking[i], self.dock_left[i] = True, config.t_check - config.t_wait
            return Choice.WAIT
        if rest == Check.WAIT:
            return Choice.WAIT
        self.docking[i] = False
        env.preset_target(i, target)  # the strategy has chosen: the env goes there
        return Choice(strategy + CHOICE_OF_STRATEGY)
