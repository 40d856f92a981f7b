"""Score any policy on the paper's measures: a scripted agent or a trained model, same seeds.

Every policy plays ``parallel_env`` on the same map and seeds, for the same ticks, under the
same reward; a score holds D and C (eqs. 7-8, means over the 100-tick windows after the
warm-up), the met share (the share of those windows with D <= D_req), C_ref = n B_cons /
(1 + k_charge B_cons) for the saving 1 - C / C_ref, and the fleet's reward per tick (the sum
over robots). Scripted agents play the strategy mode one decision at a time, which
repeats ``run_trial`` exactly (``tests/test_baselines.py``); so their D and C are the paper
experiment's. A controller that no action mode plays (``Unit.action_mode`` None, e.g. a
centralised planner) plays the same start state, seed and ticks in the simulation itself
(``_planner_score``), which is ``run_trial`` from the paper's start, and its reward is the
env's, from the same gains. Scores
go to the sweeps' SQLite store (table ``evaluations``).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

import ccpp_env
from baselines.recipes import episode_length
from ccpp_env.bounds import EnergyBound, energy_lower_bound, scored_bound
from ccpp_env.checks import check_choice, check_int
from ccpp_env.config import (
    BNPS_UPDATES,
    PAPER_STRATEGIES,
    REGIMES,
    RETURN_MODES,
    STRATEGIES,
    ModelConfig,
)
from ccpp_env.controllers.registry import check_regime, unit_named
from ccpp_env.envs.config import REWARDS, STARTS
from ccpp_env.maps import MAP_NAMES, MapSpec
from ccpp_env.runs import RunSpec
from ccpp_env.tasks import get_task
from ccpp_env.trial import last_fifth, mean_se, measured_windows


@dataclass(frozen=True)
class EvalSpec:
    """One scored episode: a policy on a map and seed.

    ``policy`` is a scripted strategy (``ccpp_env.STRATEGIES``, with ``regime`` and
    ``return_mode``) or the path of a ``model.zip`` written by ``baselines.learning.train``
    (then ``regime`` and ``return_mode`` are not used). A learned policy acts as its recipe
    says (``sample_actions``; sampled draws come from torch seeded with ``seed``);
    ``deterministic`` True takes the most likely action, False samples.

    ``task`` plays a named task (``ccpp_env.tasks``) instead of ``map``: its map, fleet and
    model options, under this spec's protocol (reward, start, episode length); ``map`` then
    becomes the task's id, which scores and summaries show. ``n_agents`` None is the task's
    fleet, or 20.
    """

    policy: str
    map: str = "b"
    seed: int = 0
    ticks: int = 20_000
    warmup: int = 0
    regime: str = "usual"
    return_mode: str = "charge"
    n_agents: int | None = None
    reward: str = "paper"
    energy_weight: float = 0.01
    requirement_penalty: float = 1.0
    deterministic: bool | None = None
    bnps_update: str = "every"
    """BNPS's threshold rule (``ModelConfig.bnps_update``): ``fallback`` replays the scores
    made before BNPS was revised."""
    start: str = "paper"
    """Where the episode starts, for every policy whatever its recipe says (the env's
    ``start``: ``paper``, ``staggered`` or ``warm``)."""
    warm_fleet: str = "amtds-esc"
    """``start="warm"``: the scripted fleet that warms up (usual regime)."""
    warm_ticks: int = 50_000
    """``start="warm"``: ticks of the warm-up (not counted in ``ticks``)."""
    task: str | None = None
    """A named task to play instead of ``map`` (``ccpp tasks`` lists them)."""

    def __post_init__(self) -> None:
        if self.task is not None:
            task = get_task(self.task)
            if self.map not in ("b", task.id):  # "b": the default, i.e. no map given
                raise ValueError(
                    f"task={self.task!r} and map={self.map!r} were both given; the task sets "
                    "the map: give one of them"
                )
            object.__setattr__(self, "map", task.id)
            object.__setattr__(self, "task", task.id)
        if self.n_agents is None:
            fleet = get_task(self.task).n_agents if self.task is not None else 20
            object.__setattr__(self, "n_agents", fleet)
        if self.scripted:
            check_regime(self.policy, self.regime)
        if not self.scripted and not Path(self.policy).is_file():
            raise ValueError(
                f"policy={self.policy!r} is not valid; give a strategy "
                f"({', '.join(STRATEGIES)}) or the path of a model.zip"
            )
        maps = MAP_NAMES if self.task is None else (self.map,)
        for name, allowed in (("map", maps), ("regime", REGIMES),
                              ("return_mode", RETURN_MODES), ("reward", REWARDS),
                              ("bnps_update", BNPS_UPDATES), ("start", STARTS),
                              ("warm_fleet", PAPER_STRATEGIES)):  # fmt: skip
            check_choice(name, getattr(self, name), allowed)
        for name, low in (("seed", 0), ("ticks", 1), ("warmup", 0), ("n_agents", 1),
                          ("warm_ticks", 1)):  # fmt: skip
            check_int(name, getattr(self, name), low)
        if self.warmup >= self.ticks:
            raise ValueError(
                f"warmup={self.warmup} is not valid; it must be less than ticks={self.ticks}"
            )

    @property
    def scripted(self) -> bool:
        """Whether the policy is one of the paper's scripted agents."""
        return self.policy in STRATEGIES

    @property
    def name(self) -> str:
        """A short name of the policy: ``amtds-esc/return`` or the model's folder name."""
        if self.scripted:
            regime = self.regime + ("-dock" if self.return_mode == "dock" else "")
            return f"{self.policy}/{regime}"
        path = Path(self.policy)
        name = path.parent.name if path.name == "model.zip" else path.stem
        suffix = {None: "", True: " (deterministic)", False: " (sampled)"}[self.deterministic]
        return name + suffix

    def identity(self) -> dict[str, Any]:
        """What makes two scores the same: the spec, and a learned model's file contents.

        A task enters with its whole definition (``Task.as_dict``), so a redefined task never
        reuses old scores; without one, the identity is that of the specs before tasks.
        """
        data = asdict(self)
        if self.task is None:
            del data["task"]
        else:
            data["task_definition"] = get_task(self.task).as_dict()
        if not self.scripted:
            data["policy"] = hashlib.sha256(Path(self.policy).read_bytes()).hexdigest()
        else:
            data["policy"] = self.name
        return data

    def run_spec(self) -> RunSpec:
        """The run a scripted agent's or a planner's score repeats: ``run_trial`` of the spec.

        The same map, fleet, model options, seed and ticks, from the paper's start: the run
        of a sweep (``expand_grid``, ``expand_tasks``) with the same key.

        Raises:
            ValueError: for a learned policy, or a start other than the paper's.
        """
        if not self.scripted or self.start != "paper":
            raise ValueError(
                f"policy={self.policy!r} with start={self.start!r} repeats no run_trial; a "
                "scripted agent or a planner from start='paper' does"
            )
        options: dict[str, Any] = {}  # the defaults left out: the keys of a sweep's runs
        if self.bnps_update != "every":
            options["bnps_update"] = self.bnps_update
        if self.regime == "return" and self.return_mode != "charge":
            options["return_mode"] = self.return_mode
        assert self.n_agents is not None  # set on construction
        if self.task is not None:
            return get_task(self.task).run_spec(self.policy, self.regime, self.ticks, self.seed,
                                                n_agents=self.n_agents, **options)  # fmt: skip
        return RunSpec(MapSpec(self.map), self.policy, self.regime, self.seed, self.n_agents,
                       self.ticks, tuple(options.items()))  # fmt: skip

    @property
    def key(self) -> str:
        """SHA-256 of the canonical JSON of ``identity``."""
        text = json.dumps(self.identity(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:32]


def _env_options(spec: EvalSpec) -> dict[str, Any]:
    """The env arguments every policy of ``spec`` plays under: reward, BNPS rule, start."""
    options = {"reward": spec.reward, "energy_weight": spec.energy_weight,
               "requirement_penalty": spec.requirement_penalty,
               "bnps_update": spec.bnps_update, "start": spec.start}  # fmt: skip
    if spec.start == "warm":
        options.update(warm_fleet=spec.warm_fleet, warm_ticks=spec.warm_ticks)
    return options


def _where(spec: EvalSpec) -> dict[str, Any]:
    """The env's map arguments: ``task`` or ``map_name``."""
    return {"task": spec.task} if spec.task is not None else {"map_name": spec.map}


def _policy_and_env(spec: EvalSpec) -> tuple[Any, Any]:
    options = {**_env_options(spec), "info_windows": True}  # the score reads every window
    if spec.scripted:
        from baselines.policies import ScriptedPolicy

        env = ccpp_env.parallel_env(
            **_where(spec), n_agents=spec.n_agents, action_mode="strategy",
            **episode_length("strategy", spec.ticks), sequential_decisions=True,
            return_mode=spec.return_mode, **options,
        )  # fmt: skip
        return ScriptedPolicy(spec.policy, spec.regime, spec.return_mode), env
    import torch

    from baselines.learning import load_policy

    torch.set_num_threads(1)  # one batch of robots per step: threads cost more than they give
    torch.manual_seed(spec.seed)  # the draws of a sampling policy
    policy = load_policy(spec.policy, deterministic=spec.deterministic)
    length = episode_length(policy.recipe.action_mode, spec.ticks)
    kwargs = policy.env_kwargs(n_agents=spec.n_agents, **length, **options)
    kwargs.pop("map_name", None)  # the recipe's map gives way to the spec's
    return policy, ccpp_env.parallel_env(**_where(spec), **kwargs)


def _planner_score(
    spec: EvalSpec,
) -> tuple[Any, list[tuple[float, float]], float, int, np.ndarray]:
    """Play a controller that no action mode plays from the env's start state.

    The env of the spec (move mode) gives the config, the map, D_req and the reward's weights;
    the planner's episode starts as the env's would (the same generator, the same warm-up) and
    its reward sums the same per-tick gains after the warm-up.

    Returns:
        (the env, the windows, the reward after the warm-up, its ticks, the dirt counters).
    """
    from ccpp_env.planning.codes import Gain
    from ccpp_env.simulation import Simulation, advance, build_static, warm_start

    env = ccpp_env.parallel_env(**_where(spec), n_agents=spec.n_agents, action_mode="move",
                                max_cycles=spec.ticks, **_env_options(spec))  # fmt: skip
    config = dataclasses.replace(env.config, strategy=spec.policy, regime=spec.regime,
                                 return_mode=spec.return_mode, d_req=env.d_req)  # fmt: skip
    capacity = spec.ticks // config.window + 1
    sim = Simulation(env.grid_map, config, spec.seed, capacity)
    if spec.start == "warm":
        warm = dataclasses.replace(config, strategy=spec.warm_fleet)
        warm_static = build_static(sim.static.graph, warm, env.d_req)
        sim.episode = warm_start(warm_static, sim.static, sim.episode, sim.rng, spec.warm_ticks,
                                 config, capacity)  # fmt: skip
    weights, gains = env.reward_params(), sim.episode.control.gains
    advance(sim.static, sim.episode, sim.rng, spec.warmup)
    gains[:] = 0.0
    advance(sim.static, sim.episode, sim.rng, spec.ticks - spec.warmup)
    sim.close()
    reward = float(weights.dirt_weight * gains[:, Gain.DIRT].sum()
                   - weights.energy_weight * gains[:, Gain.ENERGY].sum()
                   - weights.requirement_penalty * gains[:, Gain.EXCESS].sum())  # fmt: skip
    metrics = sim.episode.metrics
    n_windows = int(metrics.window[0].n_closed)
    windows = list(zip(metrics.D[:n_windows].tolist(), metrics.C[:n_windows].tolist(),
                       strict=True))  # fmt: skip
    return env, windows, reward, spec.ticks - spec.warmup, sim.episode.dirt.counters.copy()


def evaluate(spec: EvalSpec, progress: bool = False) -> dict[str, Any]:
    """Play ``spec`` and return its score (the columns of the store's ``evaluations``).

    ``progress`` shows a bar of the episode's ticks on stderr when it is a terminal.
    """
    start = time.perf_counter()
    if spec.scripted and unit_named(spec.policy).action_mode is None:
        return _score(spec, *_planner_score(spec), start=start)
    policy, env = _policy_and_env(spec)
    observations, infos = env.reset(seed=spec.seed)
    policy.reset(env)
    windows: list[tuple[float, float]] = []
    reward_sum, reward_ticks = 0.0, 0
    bar = _tick_bar(spec, env.tick) if progress else None
    try:
        while env.agents:
            before = env.tick  # from the episode's start, warm or not
            observations, rewards, _, _, infos = env.step(policy.act(observations, infos))
            windows += infos[env.possible_agents[0]]["windows"]
            if before >= spec.warmup:  # the steps that start after the warm-up, whole
                reward_sum += sum(rewards.values())
                reward_ticks += env.tick - before
            if bar is not None:
                bar.update(env.tick - bar.n)
    finally:
        if bar is not None:
            bar.close()
    return _score(spec, env, windows, reward_sum, reward_ticks, start=start)


def _tick_bar(spec: EvalSpec, tick: int) -> Any:
    """A tqdm bar of one episode's ticks on stderr, shown only when stderr is a terminal."""
    from tqdm import tqdm

    return tqdm(total=spec.ticks, initial=tick, unit="tick", leave=False,
                desc=f"{spec.name} map {spec.map} seed {spec.seed}", file=sys.stderr,
                disable=not sys.stderr.isatty(), mininterval=0.5)  # fmt: skip


def _score(
    spec: EvalSpec,
    env: Any,
    windows: list[tuple[float, float]],
    reward_sum: float,
    reward_ticks: int,
    counters: np.ndarray | None = None,
    *,
    start: float,
) -> dict[str, Any]:
    """The score's columns; ``counters`` are the dirt counters (default: the env's)."""
    d_all, c_all = (np.array(column, dtype=float) for column in zip(*windows, strict=True))
    measured = measured_windows(spec.warmup, env.config.window)
    d, c = d_all[measured], c_all[measured]
    d_req = float(env.d_req) if env.d_req else None
    counters = env.episode.dirt.counters if counters is None else counters
    return {
        "key": spec.key, "policy": spec.name, "kind": "scripted" if spec.scripted else "learned",
        "map": spec.map, "seed": spec.seed, "ticks": spec.ticks, "warmup": spec.warmup,
        "n_agents": spec.n_agents, "spec": json.dumps(spec.identity(), sort_keys=True),
        "code_version": ccpp_env.__version__, "D_mean": float(d.mean()),
        "C_mean": float(c.mean()), "d_req": d_req,
        "met_share": float(np.mean(d <= d_req)) if d_req else None,
        "c_reference": env.config.c_reference,
        "reward_per_tick": reward_sum / max(reward_ticks, 1),
        "dirt_arrived": int(counters[0]), "dirt_vacuumed": int(counters[1]),
        "dirt_remaining": int(counters[2]), "seconds": time.perf_counter() - start,
        "D": d_all, "C": c_all,
    }  # fmt: skip


def evaluate_all(
    specs: list[EvalSpec],
    store_path: str | Path | None = None,
    progress: bool = False,
    *,
    workers: int = 1,
    backend: str = "local",
) -> list[dict[str, Any]]:
    """Score every spec; with a store, skip those already in it and store each one at once.

    ``workers`` and ``backend`` run the scores through the sweeps' executor
    (``ccpp_env.sweep.runner.run_tasks``: processes here, or Ray). An interrupted call loses
    no finished score: each is committed as it completes.
    """
    from baselines.scores import ScoreStore
    from ccpp_env.sweep.runner import run_tasks

    store = ScoreStore(store_path) if store_path is not None else None
    scores = []

    def keep(spec: EvalSpec, score: dict[str, Any]) -> None:
        scores.append(score)
        if store:
            store.add_evaluation(score)
        if progress:
            print(f"  {spec.name:<22} map {spec.map} seed {spec.seed}: D {score['D_mean']:.1f}"
                  f" C {score['C_mean']:.2f} reward/tick {score['reward_per_tick']:.3f}"
                  f" ({score['seconds']:.1f} s)", flush=True)  # fmt: skip

    try:
        done = store.evaluation_keys() if store else set()
        todo = list({spec.key: spec for spec in specs if spec.key not in done}.values())
        play = functools.partial(evaluate, progress=progress and workers == 1)  # a bar here only
        run_tasks(play, todo, keep, workers=workers, backend=backend)
        if store:
            keys = {spec.key for spec in specs}
            return [row for row in store.evaluations() if row["key"] in keys]
    finally:
        if store:
            store.close()
    return scores


def summarise(scores: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (policy, map): means over seeds and their standard errors (NaN for one seed).

    D, C, the met share and the saving (1 - C / C_ref) are over the windows after each
    score's warm-up; ``c_min`` is the protocol's energy bound (``protocol_bound``) and
    ``bound_fraction`` the share of its possible saving reached (None where the mean D
    exceeds D_req: the bound holds only within it); ``D_tail`` and ``C_tail``
    are over the last fifth of the episode, so a saving that fades is seen. Scores stored
    before C_ref was kept have no saving (None).
    """
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for score in scores:
        groups.setdefault((score["policy"], score["map"]), []).append(score)
    rows = []
    for (policy, map_name), group in sorted(
        groups.items(), key=lambda item: (item[0][1], item[0][0])
    ):
        known = [s for s in group if s["c_reference"]]
        c_reference = known[0]["c_reference"] if known else None
        savings = [1.0 - s["C_mean"] / s["c_reference"] for s in known]
        tails = [last_fifth(len(s["D"])) for s in group]
        row: dict[str, Any] = {
            "policy": policy, "map": map_name, "seeds": len(group), "ticks": group[0]["ticks"],
            "warmup": group[0]["warmup"],
            "start": json.loads(group[0]["spec"]).get("start", "paper"),
            "d_req": group[0]["d_req"],
        }  # fmt: skip
        for name, values in (
            ("D", [s["D_mean"] for s in group]),
            ("met", [s["met_share"] for s in group if s["met_share"] is not None]),
            ("C", [s["C_mean"] for s in group]),
            ("saving", savings),
        ):
            mean, se = _mean_se(values)
            column = {"D": "D_mean", "C": "C_mean", "met": "met_share"}.get(name, name)
            row[column], row[name + "_se"] = mean, se
            if name == "C":
                row["c_reference"] = c_reference
        bound = _bound(map_name, group[0]["d_req"], group[0]["n_agents"])
        row["c_min"] = bound.c_min if bound else None
        reached = None
        if bound is not None and row["saving"] is not None:
            reached = bound.reached_within(row["saving"], row["saving_se"], row["D_mean"])
        row["bound_fraction"], row["bound_fraction_se"] = reached or (None, None)
        row["D_tail"] = float(
            np.mean([s["D"][t].mean() for s, t in zip(group, tails, strict=True)])
        )
        row["C_tail"] = float(
            np.mean([s["C"][t].mean() for s, t in zip(group, tails, strict=True)])
        )
        row["reward_per_tick"], row["reward_per_tick_se"] = _mean_se(
            [s["reward_per_tick"] for s in group]
        )
        rows.append(row)
    return rows


@functools.cache
def _bound(map_name: str, d_req: float | None, n_agents: int) -> EnergyBound | None:
    """The protocol's bound of a paper map, or of a task's map and model (None without D_req)."""
    if map_name in MAP_NAMES or not d_req:
        return scored_bound(map_name, d_req, n_agents)
    try:
        task = get_task(map_name)
    except ValueError:  # a score of a task no longer registered: no bound
        return None
    config = ModelConfig.from_options(**{**task.model_arguments(), "n_agents": n_agents})
    standing = not config.heterogeneous  # the bound of mixed batteries stands no robot
    return energy_lower_bound(task.grid_map(), d_req, n_agents, standing=standing, config=config)


def _mean_se(values: list[float]) -> tuple[float | None, float | None]:
    """``mean_se`` of ``values``, (None, None) for none (no D_req, or no C_ref stored)."""
    return mean_se(values) if values else (None, None)
