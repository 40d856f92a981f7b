"""Env stepping through our VecEnv against SuperSuit's bridge, and PPO training throughput.

Both bridges step the same env (map b, 20 robots) with random legal actions (SuperSuit
passes no masks, so any action), in one process, one after the other, in each action mode;
then PPO trains with the default recipe of each mode (``baselines.learning``) on our VecEnv.
Targets: our VecEnv at least 3x SuperSuit's stepping rate, PPO at least 10,000 agent-steps/s.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ccpp_env.cli.args import parse_args
from ccpp_env.envs import CCPPEnv
from ccpp_env.vector import make_vec_env


@dataclass(frozen=True)
class Args:
    """Arguments of the benchmark."""

    map: str = "b"
    """Paper map."""
    agents: int = 20
    """Robots per copy."""
    copies: int = 4
    """Copies of the env in each vectorised env."""
    steps: int = 300
    """Vector steps per stepping measurement."""
    ppo_steps: int = 100_000
    """Agent-steps of PPO training to time, per action mode."""
    modes: str = "move,strategy"
    """Action modes to measure, comma-separated."""


def stepping_rate(venv, steps: int, masks) -> float:  # noqa: ANN001 - two bridges
    """Agent-steps per second of ``steps`` steps, each slot taking a random legal action."""
    rng = np.random.default_rng(0)
    venv.reset()
    start = time.perf_counter()
    for _ in range(steps):
        legal = masks()
        scores = rng.random(legal.shape) * legal  # the largest score is a random legal action
        venv.step(scores.argmax(axis=1))
    return steps * venv.num_envs / (time.perf_counter() - start)


def supersuit_env(copies: int, **kwargs):  # noqa: ANN001, ANN201
    """SuperSuit's bridge over the same env."""
    import supersuit as ss

    return ss.concat_vec_envs_v1(
        ss.pettingzoo_env_to_vec_env_v1(CCPPEnv(flat_observation=True, **kwargs)),
        copies, num_cpus=0, base_class="stable_baselines3",
    )  # fmt: skip


def training_rate(mode: str, args: Args) -> tuple[float, float]:
    """(agent-steps/s of the default recipe's training, seconds), after one warm-up rollout."""
    from baselines.learning import build_model, make_training_env
    from baselines.recipes import Recipe, default_recipe

    rollout = Recipe.n_steps * args.copies * args.agents
    recipe = default_recipe(mode, map=args.map, n_agents=args.agents, num_envs=args.copies,
                            batch_size=min(Recipe.batch_size, rollout))  # fmt: skip
    venv = make_training_env(recipe)
    model = build_model(recipe, venv)
    model.learn(total_timesteps=recipe.rollout_size)  # compile, warm up
    start = time.perf_counter()
    model.learn(total_timesteps=args.ppo_steps, reset_num_timesteps=False)
    seconds = time.perf_counter() - start
    steps = model.num_timesteps - recipe.rollout_size
    venv.close()
    return steps / seconds, seconds


def main() -> None:
    args = parse_args(Args, description=__doc__ or "")
    modes = [mode.strip() for mode in args.modes.split(",")]
    for mode in modes:
        kwargs = dict(map_name=args.map, n_agents=args.agents, max_cycles=10**9, action_mode=mode)
        ours = make_vec_env(args.copies, **kwargs)
        ours.seed(0)
        stepping_rate(ours, 5, ours.action_masks)  # compile or load the core
        ours_rate = stepping_rate(ours, args.steps, ours.action_masks)
        theirs = supersuit_env(args.copies, **kwargs)
        all_legal = np.ones((theirs.num_envs, 7), dtype=bool).copy  # SuperSuit has no masks
        stepping_rate(theirs, 5, all_legal)
        theirs_rate = stepping_rate(theirs, args.steps, all_legal)
        print(
            f"stepping, {mode} mode, {args.copies} copies x {args.agents} robots, map {args.map}:"
        )
        print(f"  ccpp_env.vector   {ours_rate:>10.0f} agent-steps/s")
        print(f"  SuperSuit         {theirs_rate:>10.0f} agent-steps/s   "
              f"ratio {ours_rate / theirs_rate:.2f} (target >= 3)")  # fmt: skip
    for mode in modes:
        rate, seconds = training_rate(mode, args)
        print(f"PPO training, default {mode} recipe: {rate:.0f} agent-steps/s "
              f"({args.ppo_steps} steps in {seconds:.1f} s; target >= 10000)")  # fmt: skip


if __name__ == "__main__":
    main()
