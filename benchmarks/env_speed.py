"""Agent-steps per second through the PettingZoo ParallelEnv, against a do-nothing env.

The do-nothing env has the same agents, spaces and dictionaries but no simulation: what any
ParallelEnv of this shape costs in Python. Both run the same loop, in the same process, one
after the other; the policy takes each agent's first legal action (``argmax`` of its mask).
Target: the CCPP env in move mode at least half as fast as the do-nothing env.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from pettingzoo import ParallelEnv

import ccpp_env
from ccpp_env.cli_args import parse_args


@dataclass(frozen=True)
class Args:
    """Arguments of the benchmark."""

    map: str = "b"
    """Paper map."""
    agents: int = 20
    """Robots."""
    steps: int = 2000
    """Env steps per measurement."""
    repeats: int = 3
    """Measurements per env; the best is reported."""


class DoNothingEnv(ParallelEnv):
    """A ParallelEnv with the spaces of ``like`` that simulates nothing."""

    metadata = {"name": "do_nothing_v0"}

    def __init__(self, like: ccpp_env.envs.CCPPEnv) -> None:
        self.possible_agents = like.possible_agents[:]
        self._observation_space = like.observation_space(like.possible_agents[0])
        self._action_space = like.action_space(like.possible_agents[0])
        sample = self._observation_space.sample()
        self._obs = {a: sample for a in self.possible_agents}
        self._mask = np.ones(self._action_space.n, dtype=np.int8)

    def observation_space(self, agent: str) -> Any:
        """The CCPP env's observation space."""
        return self._observation_space

    def action_space(self, agent: str) -> Any:
        """The CCPP env's action space."""
        return self._action_space

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        """Nothing to reset."""
        self.agents = self.possible_agents[:]
        return self._observations(), {a: {} for a in self.agents}

    def _observations(self) -> dict[str, Any]:
        return {
            a: {"observation": o["observation"].copy(), "action_mask": self._mask.copy()}
            for a, o in self._obs.items()
        }

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """The same dictionaries as the CCPP env, filled with nothing new."""
        agents = self.agents
        return (
            self._observations(),
            dict.fromkeys(agents, 0.0),
            dict.fromkeys(agents, False),
            dict.fromkeys(agents, False),
            {a: {} for a in agents},
        )


def agent_steps_per_second(env: ParallelEnv, steps: int, repeats: int) -> tuple[float, int]:
    """Best rate over ``repeats`` runs of ``steps`` steps, and the ticks of the last run."""
    best, ticks = 0.0, 0
    for repeat in range(repeats):
        observations, _ = env.reset(seed=repeat)
        start, done = time.perf_counter(), 0
        for _ in range(steps):
            if not env.agents:
                observations, _ = env.reset(seed=repeat)
            actions = {a: int(o["action_mask"].argmax()) for a, o in observations.items()}
            observations, *_ = env.step(actions)
            done += len(actions)
        best = max(best, done / (time.perf_counter() - start))
        ticks = getattr(env, "tick", 0)
    return best, ticks


def main() -> None:
    args = parse_args(Args, description=__doc__ or "")
    print(f"map {args.map}, {args.agents} agents, {args.steps} steps x {args.repeats} repeats")
    for mode in ("move", "strategy"):
        env = ccpp_env.parallel_env(
            map_name=args.map, n_agents=args.agents, action_mode=mode, max_cycles=10**9
        )
        agent_steps_per_second(env, 20, 1)  # compile or load the core
        ours, ticks = agent_steps_per_second(env, args.steps, args.repeats)
        base, _ = agent_steps_per_second(DoNothingEnv(env), args.steps, args.repeats)
        print(
            f"{mode:<8} ccpp_v0 {ours:>9.0f} agent-steps/s   do-nothing {base:>9.0f}   "
            f"ratio {ours / base:.2f}   ({ticks} ticks in the last {args.steps} steps)"
        )


if __name__ == "__main__":
    main()
