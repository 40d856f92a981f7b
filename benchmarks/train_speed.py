"""Env stepping through our VecEnv against SuperSuit's bridge, and PPO training throughput.

Both bridges step the same env (map b, 20 robots, move mode) with random legal actions
(SuperSuit passes no masks, so any action), in one process, one after the other; then SB3
PPO trains on our VecEnv. Targets: our VecEnv at least 3x SuperSuit's stepping rate, PPO at
least 10,000 agent-steps/s.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ccpp_env.cli_args import parse_args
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
    ppo_steps: int = 20_000
    """Agent-steps of PPO training to time."""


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


def main() -> None:
    args = parse_args(Args, description=__doc__ or "")
    import supersuit as ss

    kwargs = dict(map_name=args.map, n_agents=args.agents, max_cycles=10**9)
    ours = make_vec_env(args.copies, **kwargs)
    ours.seed(0)
    stepping_rate(ours, 5, ours.action_masks)  # compile or load the core
    ours_rate = stepping_rate(ours, args.steps, ours.action_masks)

    theirs = ss.concat_vec_envs_v1(
        ss.pettingzoo_env_to_vec_env_v1(CCPPEnv(flat_observation=True, **kwargs)),
        args.copies, num_cpus=0, base_class="stable_baselines3",
    )  # fmt: skip
    n = theirs.num_envs
    all_legal = lambda: np.ones((n, 7), dtype=bool)  # noqa: E731 - SuperSuit passes no masks
    theirs_rate = stepping_rate(theirs, args.steps, all_legal)
    print(f"stepping, {args.copies} copies x {args.agents} robots, map {args.map}:")
    print(f"  ccpp_env.vector   {ours_rate:>10.0f} agent-steps/s")
    ratio = ours_rate / theirs_rate
    print(f"  SuperSuit         {theirs_rate:>10.0f} agent-steps/s   ratio {ratio:.2f}")

    from stable_baselines3 import PPO

    model = PPO("MlpPolicy", ours, n_steps=128, batch_size=1024, n_epochs=2, device="cpu", seed=0)
    start = time.perf_counter()
    model.learn(total_timesteps=args.ppo_steps)
    seconds = time.perf_counter() - start
    print(f"PPO training: {model.num_timesteps / seconds:.0f} agent-steps/s "
          f"({model.num_timesteps} steps in {seconds:.1f} s)")  # fmt: skip


if __name__ == "__main__":
    main()
