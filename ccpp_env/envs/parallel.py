"""The PettingZoo ParallelEnv ``ccpp_v0``."""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math
from typing import Any

import gymnasium
import numpy as np
from pettingzoo import ParallelEnv

from ccpp_env.config import ModelConfig
from ccpp_env.controllers.registry import unit_for_mode
from ccpp_env.core.graph import build_graph
from ccpp_env.envs.config import RENDER_MODES, EnvConfig, split_env_arguments
from ccpp_env.envs.copies import (
    FLOAT_MAX,
    CopyBatch,
    EnvCopy,
    EnvStatic,
    RewardParams,
    Status,
    new_copy,
)
from ccpp_env.envs.observations import ObsParams, init_coarse_map, observation_size
from ccpp_env.envs.rendering import FrameStatus, ansi_frame, rgb_frame
from ccpp_env.maps import resolve_map, resolve_requirement
from ccpp_env.planning.codes import Gain
from ccpp_env.planning.presence import FOREVER, Presence
from ccpp_env.simulation import Episode, build_static, new_episode, warm_start


class CCPPEnv(ParallelEnv):
    """The continuous cooperative patrolling problem as a PettingZoo ParallelEnv, ``ccpp_v0``.

    ## Description

    The continuous cooperative patrolling problem of Wu, Sugiyama & Sugawara (2019): robots
    share one charging base on a grid graph, dirt appears on every node v with probability P_v
    per tick (eq. 1), moving costs battery (eqs. 3-5), and the fleet should keep the total dirt
    D under a requirement D_req while spending as little energy C as possible (Sec. 3.4).
    With ``action_mode="move"`` every robot acts at every tick; with ``action_mode="strategy"``
    robots take the paper's decisions and the env plays the ticks in between.

    ## Action Space

    ``action_mode="move"``: ``Discrete(7)`` per robot (``ccpp_env.envs.Action``): 0 STAY
    (clean the node, no energy), 1 NORTH, 2 SOUTH, 3 WEST, 4 EAST (one edge, B_cons energy),
    5 RETURN (the env drives the robot home along a
    shortest path, cleaning on the way, then charges it to full), 6 WAIT (rest at the base
    this tick: no cleaning, no energy). ``action_mask`` marks the legal ones; an illegal
    action is played as STAY. A move is legal only if the battery left after it still
    reaches the base; when the battery just suffices the env takes the robot home itself
    (``infos[agent]["forced_return"]``). While the env drives a robot only STAY is legal.

    ``action_mode="strategy"``: ``Discrete(7)`` (``ccpp_env.envs.Choice``): 0 NOOP, 1 R, 2 PGS,
    3 RS, 4 BNPS (target decision strategies, Sec. 3.3.1: the robot then follows GPG to the
    target, after the battery check), 5 RETURN (home and charge to full), 6 WAIT (rest T_wait
    ticks at the base). A robot decides when the paper's agent would: at the start, on reaching
    its target, after a full charge or a rest; and at each Return checkpoint (every T_check
    ticks of moving with b < k_return B_max), where NOOP keeps the current trip. A step plays
    ticks until some robot must decide (``infos[agent]["ticks"]``); robots not deciding may
    only NOOP. With ``sequential_decisions=True`` one robot decides per step, in the order of
    the scripted agents; ``baselines.policies.ScriptedPolicy`` then repeats ``run_trial``.

    ## Observation Space

    ``Dict(observation=Box(0, 1, (k,), float32), action_mask=Box(0, 1, (7,), int8))``, or the
    ``Box`` alone with ``flat_observation=True``. ``observation`` holds, in this order
    (x / (1 + x) squashes unbounded values):

    | channels | content |
    |---|---|
    | 1-2 | row / (H - 1), column / (W - 1) of the robot |
    | 3 | battery b / B_max |
    | 4-6 | charging, at the base, on its way home to charge (0 or 1) |
    | 7 | requirement estimate: x / (1 + x), x = m EV / D_req, m nodes (eq. 9; 0 without D_req) |
    | 8 | self-contribution Imp (eq. 12, U_f = 0) |
    | next (2r+1)^2 | EL_t squashed, in the window of radius ``obs_radius`` = r around it |
    | next (2r+1)^2 | other robots per cell / (n - 1) in that window |
    | next (2r+1)^2 | 1 where the window cell is a wall or off the map |
    | last c^2 | mean EL_t squashed over a c x c grid of blocks of the whole floor |

    EL_t = P_v (t - t_visit^v) everywhere; with ``known_p=False`` P_v is the fleet's estimate
    (``docs/scenarios.md``), in the observations and in ``state()`` alike.

    ``state()`` (``state_space``) is the global state for centralised critics: the squashed
    true dirt L_t(v) and EL_t(v) of every cell (H x W each), then per robot its row, column
    and battery, all in [0, 1].

    ## Rewards

    ``reward="paper"`` (default): L_t(i) - ``energy_weight`` E_t(i) - ``requirement_penalty``
    max(0, D_t / D_req - 1), the dirt robot i vacuumed, its energy at a price, and a penalty
    shared by all robots while the total dirt D_t exceeds D_req: least energy subject to
    D <= D_req. ``"dirt"``: L_t(i). ``"dirt_energy"``: L_t(i) - ``energy_weight`` E_t(i).
    ``"constrained"``: -E_t(i) / C_ref with C_ref = n B_cons / (1 + k_charge B_cons), so the
    fleet's rewards sum to -C_t / C_ref; the requirement is not priced but returned as the
    constraint signal ``infos[agent]["cost"]`` (max(0, D_t / D_req - 1)) for constrained RL
    (Lagrangian PPO, CPO), which holds its mean under a budget instead of trading it at a
    fixed price (``docs/rewards.md``: why the fixed price of ``paper`` misorders policies).
    It needs a D_req. With ``team_reward=True`` every robot receives the mean of these over
    the fleet: a robot's own energy and dirt then weigh 1/n, as they do in the fleet's
    objective, and a policy trained on it is not paid for leaving the shared requirement to
    the others. Rewards and ``cost`` stay finite: one beyond the float range (a subnormal
    D_req makes D_t / D_req inf) is held at +-1.8e308, the largest float.

    ## Starting State

    ``start="paper"`` (default): all robots at the base with full batteries, no dirt, every
    node last cleaned at tick 0. ``"staggered"``: the same with b^i(0) = B_max (n - i) / n,
    near the fleet's steady duty cycle. ``"warm"``: the state the scripted fleet
    ``warm_fleet`` (usual regime) reaches after ``warm_ticks`` ticks from the paper's start,
    drawn from the episode's seed: the floor's dirt, the robots' places, batteries and trips
    (in move mode a robot on its way to a scripted target decides afresh). It skips the
    start's transient, for training and for scoring; ``tick`` and the windows count from it.

    ## Episode End

    No termination: the task is continuous. All robots are truncated after ``max_cycles``
    steps of the env or ``max_ticks`` ticks of the simulation, whichever comes first (in move
    mode a step is a tick).

    ## Information

    ``infos[agent]`` has the same keys, each of one type and shape, at every step of both
    modes and at ``reset`` (so clients that stack infos into arrays, like TorchRL and
    Tianshou, can):

    | key | type | meaning |
    |---|---|---|
    | ``tick`` | int | ticks played since the start |
    | ``ticks`` | int | ticks played by this step (1 in move mode) |
    | ``window_closed`` | bool | a 100-tick window ended during this step |
    | ``window_count`` | int | windows closed since the start |
    | ``D``, ``C`` | float | the last closed window's D and C (eqs. 7-8); 0.0 before the first |
    | ``dirt`` | int | D_t now |
    | ``energy`` | float | the robot's energy used during this step |
    | ``cost`` | float | the fleet's max(0, D_t / D_req - 1) over the step's ticks (0: no D_req) |
    | ``cost_indicator`` | float | the step's ticks with D_t > D_req |
    | ``forced_return`` | bool | on a trip home forced by the battery |
    | ``deciding`` | bool | move mode: its action applies; strategy mode: it must choose |
    | ``checkpoint`` | bool | the choice is a Return check (NOOP keeps the trip) |
    | ``charged`` | bool | the decision follows a full charge (the paper's Wait check is due) |
    | ``in_repair`` | bool | the robot has failed and stands still (see Robots that fail) |
    | ``action_mask`` | int8 array (n_actions,) | the legal actions, as in the observation |

    ``info_windows=True`` adds ``windows``: every (D, C) closed during the step, a list whose
    length changes from step to step (a strategy-mode step can close several windows; the
    evaluation and the learning curves read it).

    ## Arguments

    | argument | default | meaning |
    |---|---|---|
    | ``map_name`` | ``"b"`` | paper map a-d, a ``GridMap`` or a ``MapSpec`` |
    | ``map_str`` | None | an ASCII map instead (``legend`` adds dirt symbols) |
    | ``n_agents`` | 20 | robots ``robot_0`` .. ``robot_{n-1}`` |
    | ``action_mode`` | ``"move"`` | ``"move"`` or ``"strategy"`` |
    | ``sequential_decisions`` | False | strategy mode: one deciding robot per step |
    | ``max_cycles`` | 10000 | env steps per episode |
    | ``max_ticks`` | None | simulation ticks per episode (None: no limit but max_cycles) |
    | ``start`` | ``"paper"`` | ``"paper"``, ``"staggered"`` or ``"warm"`` (see Starting State) |
    | ``warm_fleet`` | ``"amtds-esc"`` | the scripted strategy of a warm start's warm-up |
    | ``warm_ticks`` | 50000 | ticks of a warm start's warm-up |
    | ``info_windows`` | False | add ``infos[agent]["windows"]`` (see Information) |
    | ``render_mode`` | None | ``"human"`` (prints the ANSI frame), ``"rgb_array"``, ``"ansi"`` |
    | ``flat_observation`` | False | observations without the action mask |
    | ``reward`` | ``"paper"`` | see Rewards; ``energy_weight`` 0.01, ``requirement_penalty`` 1.0 |
    | ``team_reward`` | False | every robot receives the fleet's mean reward |
    | ``obs_radius``, ``coarse_size`` | 5, 8 | local window radius, coarse map size |
    | ``env_config`` | None | an ``EnvConfig`` with the arguments from ``action_mode`` on, at once |
    | any ``ModelConfig`` field | paper | e.g. ``b_max``, ``b_cons``, ``k_charge``, ``d_req`` |

    ## Robots that fail and join

    With ``failure_schedule``, ``failure_rate`` or ``join_schedule`` (``ModelConfig``; see
    ``docs/scenarios.md``) the fleet changes during an episode. ``possible_agents`` always
    lists every robot; ``agents`` lists the working ones. A robot that fails is reported once
    with ``terminations[agent] = True`` (its last observation, reward and info with it) and
    leaves ``agents`` when it fails for good; a robot under repair stays in ``agents``,
    stands still with only action 0 legal, and its info says ``in_repair`` (PettingZoo
    agents cannot come back once terminated). A robot that joins enters ``agents`` and
    appears in that step's dicts. A failed robot never moves. An action for a robot outside
    ``agents`` is accepted and ignored. Without these options every robot is
    in ``agents`` until the episode is truncated, as before. As PettingZoo ends an episode
    whose ``agents`` is empty, at least one robot must be in it when the episode starts (tick
    0, or the warm start's tick; one tick later in strategy mode, at the first decisions): a
    ``join_schedule`` in which every robot joins later is a ``ValueError``. In move mode an
    episode also ends when the last robot in it fails for good, even if another was still to
    join; in strategy mode that step plays on to the joining robot's first decision.

    ## Version History

    * v0: move and strategy modes, observations, rewards, rendering.
    * v0 (after 0.1.0): infos add ``deciding``, ``checkpoint`` and ``charged``;
      ``forced_return`` holds for the whole trip home in move mode too (it held for its
      first tick only); in move mode the recent history behind the Imp channel honours
      ``contribution_ticks`` as in strategy mode (the default, ``moving``, is unchanged).

    Example:
        >>> import ccpp_env
        >>> env = ccpp_env.parallel_env(map_name="d", n_agents=3, max_cycles=50)
        >>> observations, infos = env.reset(seed=0)
        >>> while env.agents:
        ...     actions = {a: env.action_space(a).sample(observations[a]["action_mask"])
        ...                for a in env.agents}
        ...     observations, rewards, terminations, truncations, infos = env.step(actions)
        >>> infos["robot_0"]["tick"]
        50
    """

    metadata = {
        "name": "ccpp_v0",
        "render_modes": list(RENDER_MODES),
        "render_fps": 10,
        "is_parallelizable": True,
    }

    def __init__(self, **kwargs: Any) -> None:
        env_config, map_arguments, model_options = split_env_arguments(kwargs)
        self.env_config: EnvConfig = env_config
        s = env_config
        self.grid_map = resolve_map(**map_arguments)
        batteries = "staggered" if s.start == "staggered" else "full"
        self.config = ModelConfig.from_options(**model_options, initial_battery=batteries)
        self.d_req = resolve_requirement(self.config.d_req, self.grid_map)
        self.render_mode = s.render_mode
        self.action_mode: str = s.action_mode
        self.max_cycles: int = s.max_cycles
        ticks = s.max_cycles if s.moves else s.max_ticks
        self.max_ticks: int = 2**62 if ticks is None else ticks
        #: the simulation's clock at an episode's start (the warm-up's ticks, or 0)
        self.start_tick: int = s.warm_ticks if s.start == "warm" else 0
        self.graph = build_graph(
            self.grid_map.floor, self.grid_map.p_grid, self.grid_map.base, self.grid_map.bases,
            robots=self.config.n_agents,
        )  # fmt: skip
        mode = unit_for_mode(s.action_mode)
        moves = mode.every_tick
        assert mode.actions is not None  # an action mode declares its actions
        self.n_actions = len(mode.actions)
        d_req = float(self.d_req) if self.d_req is not None else math.inf
        self._static = EnvStatic(
            sim=build_static(
                self.graph, self.config, self.d_req,
                action_mode=s.action_mode,
                sequential=s.sequential_decisions,
            ),
            obs=ObsParams(d_req, self.config.n_range, self.config.t_s, s.obs_radius),
            reward=self.reward_params(),
            max_ticks=self.start_tick + self.max_ticks,  # on the simulation's clock
            every_tick=moves,
        )  # fmt: skip
        self._warm_static = (
            build_static(self.graph, dataclasses.replace(self.config, strategy=s.warm_fleet,
                                                         regime="usual"), self.d_req)
            if s.start == "warm" else None
        )  # fmt: skip
        window_ticks = min(self.max_ticks, 10**7)  # sizes the ring of D/C windows
        self._capacity = math.ceil(window_ticks / self.config.window) + 1
        self.possible_agents = [f"robot_{i}" for i in range(self.config.n_agents)]
        self._events = self.config.has_events  # whether agents leave and join mid-episode
        self._shown: set[str] | None = None
        self._agent_index = {agent: i for i, agent in enumerate(self.possible_agents)}
        self.agents: list[str] = []
        self._obs_size = observation_size(s.obs_radius, s.coarse_size)
        self._rng: np.random.Generator | None = None
        self._copy: EnvCopy | None = None
        self._batch: CopyBatch | None = None
        self._moves = moves
        self._check_fleet_at_start()

    def _check_fleet_at_start(self) -> None:
        """Refuse schedules that leave ``agents`` empty when the episode starts.

        PettingZoo ends an episode whose ``agents`` is empty, so at least one robot must be in
        it at the first observation: tick ``start_tick`` in move mode, ``start_tick + 1`` in
        strategy mode (``reset`` plays on to the first decisions). A robot is in it then
        unless it joins later or a scheduled failure stops it for good by then.

        Raises:
            ValueError: naming ``join_schedule`` (and ``failure_schedule``) if none is.
        """
        config = self.config
        if not config.join_schedule:
            return
        start = self.start_tick + (0 if self._moves else 1)
        joined = {robot: 0 for robot in range(config.n_agents)} | dict(config.join_schedule)
        present = {robot for robot, tick in joined.items() if tick <= start}
        failed = {  # for good (a row without repair ticks), once joined, by the start
            row[0] for row in config.failure_schedule
            if len(row) == 2 and joined[row[0]] <= row[1] <= start
        }  # fmt: skip
        if present - failed:
            return
        what = f"join_schedule={config.join_schedule!r}"
        fix = "leave a robot out of join_schedule"
        if start > 0:
            fix += f" or let one join by tick {start}"
        if failed:
            what += f" with failure_schedule={config.failure_schedule!r}"
            fix += ", and keep it from failing for good by then"
        when = f"tick {start}" if self._moves else f"tick {start}, its first decisions"
        raise ValueError(
            f"{what} is not valid for the env: no robot would be in the episode when it "
            f"starts ({when}), and PettingZoo ends an episode whose agents is empty; at least "
            f"one robot must be present then: {fix}"
        )

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_batch"] = None  # numba's typed lists do not pickle; rebuilt from the copy
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        if self._copy is not None:
            self._batch = CopyBatch(self._static, [self._copy])

    # ---------------------------------------------------------------- spaces
    @functools.cache  # noqa: B019 - one space object per agent, as PettingZoo asks
    def observation_space(self, agent: str) -> gymnasium.spaces.Space:
        """The observation space (the same object for every call)."""
        box = gymnasium.spaces.Box(0.0, 1.0, (self._obs_size,), np.float32)
        if self.env_config.flat_observation:
            return box
        mask = gymnasium.spaces.Box(0, 1, (self.n_actions,), np.int8)
        return gymnasium.spaces.Dict({"observation": box, "action_mask": mask})

    @functools.cache  # noqa: B019 - one space object per agent, as PettingZoo asks
    def action_space(self, agent: str) -> gymnasium.spaces.Space:
        """``Discrete(7)``, see the class docstring."""
        return gymnasium.spaces.Discrete(self.n_actions)

    @functools.cached_property
    def state_space(self) -> gymnasium.spaces.Box:
        """The global state's space (see ``state``)."""
        size = 2 * self.grid_map.height * self.grid_map.width + 3 * self.config.n_agents
        return gymnasium.spaces.Box(0.0, 1.0, (size,), np.float32)

    # ---------------------------------------------------------------- dynamics
    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        """Start an episode; ``seed`` reseeds the env's random generators.

        The simulation draws from ``default_rng(seed)``, as ``run_trial`` does; observations
        (the sample of eq. 9) from a generator spawned from the same seed. The env takes no
        ``options``: every setting is an argument of ``parallel_env``, and options given here
        are ignored (PettingZoo's API test passes some, and expects them to be accepted).
        """
        if seed is not None or self._rng is None:
            self._rng = np.random.default_rng(seed)
            self._obs_rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])
        static = self._static
        episode = new_episode(static.sim, self.config, self._rng, self._capacity)
        if self._warm_static is not None:
            episode = warm_start(self._warm_static, static.sim, episode, self._rng,
                                 self.start_tick, self.config, self._capacity)  # fmt: skip
        self._copy = new_copy(
            episode,
            self._rng,
            self._rng if self._moves else self._obs_rng,  # move mode: one generator
            init_coarse_map(self.graph, self.env_config.coarse_size, episode.rates.p),
            self._obs_size,
            self.n_actions,
        )
        self._batch = CopyBatch(static, [self._copy])
        self._batch.start(0)
        self._windows_seen = 0
        self._steps = 0
        self._last_window: tuple[float, float] = (0.0, 0.0)
        self.agents, self._shown = self._working(), None
        infos = self._infos(self.tick, 0, [], int(self._copy.status[Status.DIRT]))
        return self._pick(self._observations()), self._pick(
            dict(zip(self.possible_agents, infos, strict=True))
        )

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """Play one tick (move mode) or up to the next decision (strategy mode).

        An agent missing from ``actions`` takes action 0 (``STAY`` in move mode, ``NOOP`` in
        strategy mode: what a robot does when nobody tells it anything). After the episode has
        ended (``agents`` is empty) a step plays nothing and returns five empty dicts, as
        PettingZoo's parallel wrappers do; call ``reset`` to play on.

        Raises:
            RuntimeError: before the first ``reset``.
            ValueError: for an unknown agent, or an action out of range.
            TypeError: for an action that is not an integer (1.7, "2", True).
        """
        if self._batch is None or self._copy is None:
            raise RuntimeError("step() before reset(): call reset() first")
        if not self.agents:
            return {}, {}, {}, {}, {}
        agents, before = self.possible_agents, self.agents
        self._check_actions(actions)
        chosen = np.fromiter(map(actions.get, agents, itertools.repeat(0)), np.int64, len(agents))
        played = self._batch.step(chosen[None])
        reward, truncated, info = self.conclude_step(played[0])
        if self._events:  # robots fail (terminated, leave agents) and join (enter agents)
            working = self._working()
            self._shown = set(before) | set(working)
            terminations = {a: a not in working for a in agents}
            if not truncated:
                self.agents = working
        else:
            self._shown, terminations = None, dict.fromkeys(agents, False)
        return (
            self._pick(self._observations()),
            self._pick(dict(zip(agents, reward.tolist(), strict=True))),
            self._pick(terminations),
            self._pick(dict.fromkeys(agents, truncated)),
            self._pick(dict(zip(agents, info, strict=True))),
        )

    def _working(self) -> list[str]:
        """The robots in the episode: all but those not joined yet and those failed for good.

        A robot under repair stays (PettingZoo agents cannot come back once terminated): it
        stands still, only action 0 is legal, and its info says ``in_repair``.
        """
        if not self._events:
            return self.possible_agents[:]
        agents = self.world.agents
        gone = (agents["status"] == Presence.ABSENT) | (
            (agents["status"] == Presence.FAILED) & (agents["resume_at"] == FOREVER)
        )
        return [a for a, out in zip(self.possible_agents, gone.tolist(), strict=True) if not out]

    def _pick(self, values: dict[str, Any]) -> dict[str, Any]:
        """``values`` of the robots a step reports: the working ones, and those just stopped."""
        if not self._events:
            return values
        shown = self._shown if self._shown is not None else set(self.agents)
        return {a: v for a, v in values.items() if a in shown}

    def _check_actions(self, actions: dict[str, Any]) -> None:
        if not isinstance(actions, dict):
            raise TypeError(f"actions={actions!r} is not valid; give a dict agent -> action")
        known = self._agent_index
        n_actions = self.n_actions
        for agent, action in actions.items():
            if agent not in known:
                raise ValueError(
                    f"actions has an unknown agent {agent!r}; the agents are robot_0 .. "
                    f"robot_{len(known) - 1}"
                )
            value = action[()] if isinstance(action, np.ndarray) and action.shape == () else action
            integer = isinstance(value, (int, np.integer)) and not isinstance(
                value, (bool, np.bool_)
            )
            if not integer or not 0 <= int(value) < n_actions:
                error = ValueError if integer else TypeError  # wrong value, or wrong type
                raise error(f"actions[{agent!r}]={action!r} is not valid; an action is an "
                            f"integer in [0, {n_actions - 1}]")  # fmt: skip

    def reward_params(self) -> RewardParams:
        """The weights of the configured reward (see Rewards).

        r_i = ``dirt_weight`` L(i) - ``energy_weight`` E(i) - ``requirement_penalty`` excess,
        per tick.
        """
        s = self.env_config
        if s.reward == "constrained":
            if self.d_req is None:
                raise ValueError(
                    f"reward='constrained' needs a D_req, and map {self.grid_map.name!r} has "
                    "none: give d_req"
                )
            return RewardParams(0.0, 1.0 / self.config.c_reference, 0.0, s.team_reward)
        energy = float(s.energy_weight) if s.reward in ("paper", "dirt_energy") else 0.0
        penalty = float(s.requirement_penalty) if s.reward == "paper" else 0.0
        return RewardParams(1.0, energy, penalty, s.team_reward)

    def conclude_step(self, ticks: int) -> tuple[np.ndarray, bool, list[dict[str, Any]]]:
        """The bookkeeping after the episode played a step: rewards, truncation, infos.

        ``step`` calls it; so does the vector env, which steps the episodes of all its copies
        in one compiled call (``ccpp_env.envs.copies``), which also computes the rewards.

        Args:
            ticks: ticks the step played.

        Returns:
            (rewards (n,), whether the episode is truncated, the info of each robot).
        """
        self._steps += 1
        copy = self.copy
        tick, closed, dirt = copy.status.tolist()
        tick -= self.start_tick
        truncated = tick >= self.max_ticks or self._steps >= self.max_cycles
        infos = self._infos(tick, int(ticks), self._new_windows(closed), dirt)
        if truncated:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return copy.rewards, truncated, infos

    @property
    def ticks_left(self) -> int:
        """Ticks the episode may still play."""
        return self.max_ticks - self.tick

    @property
    def copy(self) -> EnvCopy:
        """The running episode with its observation and mask arrays (see ``EnvCopy``)."""
        if self._copy is None:
            raise RuntimeError("the env has no episode yet: call reset() first")
        return self._copy

    @property
    def static(self) -> EnvStatic:
        """The constants of the env's episodes (graph, planner and observation parameters)."""
        return self._static

    @property
    def episode(self) -> Episode:
        """The running episode's state (``ccpp_env.simulation.Episode``), read-only by contract."""
        return self.copy.episode

    @property
    def tick(self) -> int:
        """Ticks played in this episode (from its start, warm or not)."""
        return int(self.copy.status[Status.TICK]) - self.start_tick

    @property
    def world(self) -> Any:
        """The world state of the running episode (positions, batteries, visit times)."""
        return self.episode.world

    @property
    def rng(self) -> np.random.Generator:
        """The simulation's random generator (scripted policies may draw from it)."""
        return self.copy.rng

    def preset_target(self, agent: int, target: int) -> None:
        """Hand robot ``agent``'s next strategy choice a target already chosen with it.

        For scripted policies that, like the paper's agent, choose the target before testing
        Wait on it (U_f needs it): going there then spends no second choice.
        """
        self.episode.control.presets[agent] = target

    def _new_windows(self, closed: int) -> list[tuple[float, float]]:
        metrics = self.episode.metrics
        windows = [
            (float(metrics.D[k % len(metrics.D)]), float(metrics.C[k % len(metrics.C)]))
            for k in range(self._windows_seen, closed)
        ]
        self._windows_seen = closed
        if windows:
            self._last_window = windows[-1]
        return windows

    def _observations(self) -> dict[str, Any]:
        # Rows of fresh arrays: what a caller keeps is never overwritten by a later step.
        obs, masks = self.copy.observations.copy(), self.copy.masks.copy()
        if self.env_config.flat_observation:
            return dict(zip(self.possible_agents, obs, strict=True))
        return {
            a: {"observation": o, "action_mask": m}
            for a, o, m in zip(self.possible_agents, obs, masks, strict=True)
        }

    def _infos(
        self, tick: int, ticks: int, windows: list[tuple[float, float]], dirt: int
    ) -> list[dict[str, Any]]:
        d, c = self._last_window
        common: dict[str, Any] = {
            "tick": int(tick), "ticks": int(ticks), "window_closed": bool(windows),
            "window_count": self._windows_seen, "D": float(d), "C": float(c), "dirt": int(dirt),
        }  # fmt: skip
        if self.env_config.info_windows:
            common["windows"] = windows
        gains = self.copy.episode.control.gains
        # the same for every robot: the fleet's; finite, as the rewards (``copies.FLOAT_MAX``)
        common["cost"] = min(float(gains[0, Gain.EXCESS]), FLOAT_MAX)
        common["cost_indicator"] = float(gains[0, Gain.VIOLATED])
        infos = []
        masks = self.copy.masks.copy()  # rows of a fresh array: never overwritten later
        status = self.world.agents["status"]
        for (forced, deciding, checkpoint, charged), used, mask in zip(
            self.copy.flags.tolist(), gains[:, Gain.ENERGY].tolist(), masks, strict=True
        ):
            info = common.copy()  # a dict per robot: a caller may change its own
            info["forced_return"] = forced
            info["energy"] = used
            info["deciding"] = deciding
            info["checkpoint"] = checkpoint
            info["charged"] = charged
            info["action_mask"] = mask
            infos.append(info)
        for info, failed in zip(infos, (status == Presence.FAILED).tolist(), strict=True):
            info["in_repair"] = failed  # (for good: reported once, with its termination)
        return infos

    def state(self) -> np.ndarray:
        """The global state (see the class docstring)."""
        grid, graph = self.grid_map, self.graph
        cells = np.zeros((2, grid.height, grid.width), dtype=np.float32)
        amount = self.episode.dirt.amount.astype(np.float64)
        el = self.episode.rates.p * (int(self.world.clock[0]) - self.world.t_visit)
        cells[0][graph.rc[:, 0], graph.rc[:, 1]] = amount / (1 + amount)
        cells[1][graph.rc[:, 0], graph.rc[:, 1]] = el / (1 + el)
        agents = self.world.agents
        rc = graph.rc[agents["position"]]
        robots = np.stack(
            [
                rc[:, 0] / max(grid.height - 1, 1),
                rc[:, 1] / max(grid.width - 1, 1),
                agents["battery"] / agents["b_max"],
            ],
            axis=1,
        )
        return np.concatenate([cells.ravel(), robots.ravel()]).astype(np.float32)

    # ---------------------------------------------------------------- rendering
    def render(self) -> np.ndarray | str | None:
        """Render the current tick in ``render_mode`` (``human`` prints the ANSI frame).

        Frames show the tick, the last closed window's D and C (``infos[agent]["D"]``, ``["C"]``)
        and D_req; the ``rgb_array`` frame adds the base bay and a legend (docs/rendering.md).
        """
        if self.render_mode is None:
            gymnasium.logger.warn("render() without a render_mode; pass render_mode=...")
            return None
        positions = self.world.agents["position"]
        args = (self.grid_map.floor, self.graph.rc, self.episode.dirt.amount, self.grid_map.bases)
        d_req = None if self.d_req is None else float(self.d_req)
        status = FrameStatus(self.tick, *self._last_window, d_req)  # the infos' tick, D and C
        if self.render_mode == "rgb_array":
            battery = self.world.agents["battery"] / self.world.agents["b_max"]
            return rgb_frame(*args, positions, np.clip(battery, 0.0, 1.0), status=status)
        frame = ansi_frame(*args, positions, status)
        if self.render_mode == "ansi":
            return frame
        print(f"{frame}\n")
        return None

    def close(self) -> None:
        """Nothing to release (rendering opens no window)."""
