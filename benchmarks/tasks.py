"""The named tasks and the paper's agents on each; with ``--learn``, a learner on ``tiny-v0``.

Usage::

    python benchmarks/tasks.py                     # the table (500,000 ticks, seeds 3-7)
    python benchmarks/tasks.py --quick true        # the smoke test (seconds)
    python benchmarks/tasks.py --learn true        # also: PPO on tiny-v0 for about a minute

**Table.** Per registered task (``ccpp_env.tasks``), AMTDS/ESC under the usual and the
``both`` regime (Return with docking plus Wait), each seed one ``run_task`` trial: D/D_req,
the met share (windows with D <= D_req), C and the saving 1 - C / C_ref, means over the
windows after the burn-in (50,000 ticks of 500,000, as ``benchmarks/controllers.py``), then
over the seeds with standard errors. The trials run in ``--workers`` processes.

**Learning.** The default recipe of ``--learn-mode`` (``baselines.recipes.default_recipe``;
``move``: PPO, each robot's own reward scaled by VecNormalize, a 7 x 7 window and a 4 x 4
coarse map, staggered starts) with the task's robots, its env the recipe's with the task's env
options over it, trained on ``--learn-task`` for ``--learn-steps`` agent-steps (at most
``--learn-seconds``) in episodes of the task's ``max_cycles``. Before training and after, the
network plays ``--eval-seeds``, held out from training (its copies draw their seeds from the
recipe's seed 0), sampling its actions and taking the most likely one: the mean episode
reward per robot (unscaled), D/D_req and C of those episodes, beside a policy of uniformly
random legal actions; then the training episodes' reward, each slot's first against its last.
``docs/tasks.md`` has the results.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from ccpp_env.cli.args import parse_args
from ccpp_env.cli.options import parse_seeds
from ccpp_env.runs import RunSpec
from ccpp_env.sweep.runner import run_spec, run_tasks
from ccpp_env.sweep.spec import expand_tasks
from ccpp_env.tasks import get_task, task_names
from ccpp_env.trial import TrialResult, default_warmup, mean_se

#: The controllers of the table: label -> regime of AMTDS/ESC.
REGIMES = {"amtds-esc/usual": "usual", "amtds-esc/both": "both"}


@dataclass(frozen=True)
class Args:
    """Options of the benchmark (each field is a ``--field-name`` option)."""

    tasks: str = "all"
    """comma-separated task ids, or all"""
    seeds: str = "3-7"
    """seeds of every trial (the scoring seeds of benchmarks/controllers.py)"""
    ticks: int = 500_000
    """ticks per trial"""
    warmup: int = 50_000
    """burn-in left out of the means"""
    workers: int = 2
    """worker processes"""
    quick: bool = False
    """the smoke test: 20,000 ticks, seeds 3-4, one process, a learner of 5 s if --learn"""
    table: bool = True
    """print the table of the tasks (false: only the learner)"""
    learn: bool = False
    """train the default move recipe on --learn-task and print its reward before and after"""
    learn_task: str = "tiny-v0"
    """the task of the learner"""
    learn_mode: str = "move"
    """the action mode whose default recipe learns: move (PPO) or strategy (MaskablePPO)"""
    learn_reward: str = ""
    """the learner's env reward (paper, dirt, dirt_energy, constrained); empty: the task's"""
    learn_seconds: float = 90.0
    """the most wall time of the training"""
    learn_steps: int = 409_600
    """the training's budget in agent-steps (400 rollouts of tiny-v0: about a minute here)"""
    eval_seeds: str = "1000-1009"
    """held-out seeds of the evaluation episodes"""


def table(tasks: list[str], seeds: list[int], ticks: int, warmup: int, workers: int) -> None:
    """Print the Markdown table of the paper's agents on every task."""
    cells = {(name, regime): expand_tasks([name], "amtds-esc", regime, seeds, ticks=ticks)
             for name in tasks for regime in REGIMES.values()}  # fmt: skip
    specs = [spec for cell in cells.values() for spec in cell]
    results: dict[str, TrialResult] = {}

    def keep(spec: RunSpec, result: TrialResult) -> None:
        results[spec.key] = result

    start = time.perf_counter()
    run_tasks(run_spec, specs, keep, workers=workers)
    print(f"{len(specs)} trials of {ticks:,} ticks, seeds {seeds[0]}-{seeds[-1]}, means after "
          f"a burn-in of {warmup:,} ticks ({time.perf_counter() - start:.0f} s)\n")  # fmt: skip
    print("| task | map | robots | D_req | C_ref | controller | D/D_req | met share | C | saving |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name in tasks:
        task = get_task(name)
        for label, regime in REGIMES.items():
            runs = [_measured(results[spec.key], warmup) for spec in cells[name, regime]]
            d_req = runs[0]["d_req"]
            d, d_se = mean_se([r["D"] / d_req for r in runs])
            met, met_se = mean_se([r["met"] for r in runs])
            c, c_se = mean_se([r["C"] for r in runs])
            saving, saving_se = mean_se([r["saving"] for r in runs])
            print(f"| {task.id} | {task.map_label} | {task.n_agents} | {d_req:g} | "
                  f"{runs[0]['c_ref']:g} | {label} | {d:.3f} +- {d_se:.3f} | {met:.2f} +- "
                  f"{met_se:.2f} | {c:.3f} +- {c_se:.3f} | {100 * saving:.1f}% +- "
                  f"{100 * saving_se:.1f}% |")  # fmt: skip


def _measured(result: TrialResult, warmup: int) -> dict[str, float]:
    """D, C, the met share and the saving after ``warmup`` (one trial)."""
    result = dataclasses.replace(result, warmup=warmup)
    return {"D": result.D_mean, "C": result.C_mean, "met": result.met_share or 0.0,
            "saving": result.saving, "d_req": float(result.d_req or np.nan),
            "c_ref": result.c_reference}  # fmt: skip


def learn(
    task_name: str, mode: str, seconds: float, steps: int, seeds: list[int], reward: str = ""
) -> None:
    """Train the default recipe of ``mode`` on the task; print its scores before and after.

    Training ends after ``steps`` agent-steps or ``seconds``, whichever comes first.

    The env is the recipe's with the task's env options over it (``reward``, if given, over
    both), in episodes of the task's ``max_cycles`` ticks.
    """
    import torch
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from baselines.learning import LearnedPolicy, build_model
    from baselines.recipes import default_recipe, episode_length
    from ccpp_env.vector import make_vec_env

    torch.set_num_threads(1)
    task = get_task(task_name)
    length = int(task.env_options.get("max_cycles", 1_000))
    recipe = default_recipe(mode, n_agents=task.n_agents, episode_ticks=length)
    episodes: dict[str, Any] = {"max_ticks": None, **episode_length(mode, length)}
    own = {**task.env_options, **({"reward": reward} if reward else {})}
    env_config = dataclasses.replace(recipe.env, **{**own, **episodes})
    kwargs = task.env_kwargs(env_config=env_config)
    venv: Any = VecMonitor(make_vec_env(recipe.num_envs, **kwargs))
    if recipe.normalize_reward:
        venv = VecNormalize(venv, norm_obs=False, norm_reward=True, gamma=recipe.gamma)
    model = build_model(recipe, venv)
    model.ccpp_recipe = recipe.as_dict()
    sampled, likely = LearnedPolicy(model, deterministic=False), LearnedPolicy(model, True)
    rows = [("uniformly random legal actions", _evaluate(task.id, env_config, None, seeds))]
    rows += [("the network before training, sampled", _evaluate(task.id, env_config, sampled,
                                                                 seeds)),
             ("the network before training, most likely", _evaluate(task.id, env_config,
                                                                     likely, seeds))]  # fmt: skip
    curve: list[tuple[float, float]] = []  # (seconds, reward per robot) of training episodes

    class Budget(BaseCallback):
        def _on_training_start(self) -> None:
            self.start = time.perf_counter()

        def _on_step(self) -> bool:
            elapsed = time.perf_counter() - self.start
            curve.extend((elapsed, info["episode"]["r"]) for info in self.locals["infos"]
                         if "episode" in info)  # fmt: skip
            return elapsed < seconds and self.model.num_timesteps < steps

    start = time.perf_counter()
    model.learn(total_timesteps=steps, callback=Budget())
    trained = time.perf_counter() - start
    venv.close()
    rows += [(f"the network after {trained:.0f} s, sampled", _evaluate(task.id, env_config,
                                                                       sampled, seeds)),
             (f"the network after {trained:.0f} s, most likely",
              _evaluate(task.id, env_config, likely, seeds))]  # fmt: skip
    print(f"\nlearner: the default {mode} recipe ({recipe.algorithm}) on {task.id}, "
          f"{task.n_agents} robots, reward {env_config.reward!r}, {recipe.num_envs} copies, "
          f"episodes of {length} ticks; trained {trained:.0f} s ({model.num_timesteps:,} "
          f"agent-steps); scored on seeds {seeds[0]}-{seeds[-1]}\n")  # fmt: skip
    print("| policy | episode reward per robot | D/D_req | C |")
    print("|---|---|---|---|")
    for label, score in rows:
        mean, se = mean_se(score["reward"])
        print(f"| {label} | {mean:.2f} +- {se:.2f} | {np.mean(score['D']):.3f} | "
              f"{np.mean(score['C']):.3f} |")  # fmt: skip
    slots = recipe.num_envs * task.n_agents  # each slot's first and last training episode
    if len(curve) >= 2 * slots:
        first, last = [r for _, r in curve[:slots]], [r for _, r in curve[-slots:]]
        print(f"\ntraining episodes (sampled): reward per robot {np.mean(first):.2f} in each "
              f"slot's first, {np.mean(last):.2f} in its last ({len(curve)} episodes)")  # fmt: skip


def _evaluate(
    task_name: str, env_config: Any, policy: Any, seeds: list[int]
) -> dict[str, list[float]]:
    """Per seed: the episode's reward per robot, its mean D/D_req and mean C."""
    import ccpp_env

    rng = np.random.default_rng(0)
    scores: dict[str, list[float]] = {"reward": [], "D": [], "C": []}
    for seed in seeds:
        env = ccpp_env.parallel_env(task=task_name, env_config=env_config)
        observations, infos = env.reset(seed=seed)
        if policy is not None:
            policy.reset(env)
        first, total, windows = env.possible_agents[0], 0.0, []
        while env.agents:
            if policy is None:
                actions = {a: int(rng.choice(np.flatnonzero(o["action_mask"])))
                           for a, o in observations.items()}  # fmt: skip
            else:
                actions = policy.act(observations, infos)
            observations, rewards, _, _, infos = env.step(actions)
            total += sum(rewards.values())
            if infos[first]["window_closed"]:
                windows.append((infos[first]["D"], infos[first]["C"]))
        d, c = np.mean(windows, axis=0)
        scores["reward"].append(total / len(env.possible_agents))
        scores["D"].append(float(d) / float(env.d_req or np.nan))
        scores["C"].append(float(c))
    return scores


def main() -> None:
    args = parse_args(Args, description=__doc__ or "")
    tasks = list(task_names()) if args.tasks == "all" else args.tasks.split(",")
    for name in tasks:
        get_task(name)  # an unknown task fails before any trial
    seeds = parse_seeds("3-4" if args.quick else args.seeds)
    ticks = 20_000 if args.quick else args.ticks
    warmup = default_warmup(ticks) if args.quick else args.warmup
    if args.table:
        table(tasks, seeds, ticks, warmup, 1 if args.quick else args.workers)
    if args.learn:
        eval_seeds = parse_seeds(args.eval_seeds)
        if args.quick:
            eval_seeds = eval_seeds[:2]
        seconds = 5.0 if args.quick else args.learn_seconds
        learn(args.learn_task, args.learn_mode, seconds, args.learn_steps, eval_seeds,
              args.learn_reward)  # fmt: skip


if __name__ == "__main__":
    main()
