"""Agent-steps per second through the PettingZoo ParallelEnv, against two do-nothing envs.

The do-nothing env has the same agents, spaces and dictionaries (fresh observation arrays,
infos of the same keys) but no simulation. The minimal env is the floor of any ParallelEnv
of this shape: the same spaces, one observation object reused for every step, empty infos.
All run the same loop, in the same process, one after the other; the policy takes a random
legal action per robot (the same stream of random numbers for every env). Targets: move mode
at least 0.15 of the minimal env; strategy mode no slower per tick than before.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from pettingzoo import ParallelEnv

import ccpp_env
from ccpp_env.checks import check_choice
from ccpp_env.cli.args import parse_args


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
    policy: str = "random"
    """``random``: a random legal action per robot; ``first``: its first legal action (cheap;
    in move mode every robot then stays at the base)."""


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


class MinimalEnv(DoNothingEnv):
    """The floor: the spaces of ``like``, one observation dict reused, empty infos."""

    metadata = {"name": "minimal_v0"}

    def __init__(self, like: ccpp_env.envs.CCPPEnv) -> None:
        super().__init__(like)
        self._fixed = {
            a: {"observation": o["observation"], "action_mask": self._mask}
            for a, o in self._obs.items()
        }
        self._zeros = dict.fromkeys(self.possible_agents, 0.0)
        self._false = dict.fromkeys(self.possible_agents, False)
        self._empty: dict[str, dict] = {a: {} for a in self.possible_agents}

    def _observations(self) -> dict[str, Any]:
        return self._fixed

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """The same objects every step."""
        return self._fixed, self._zeros, self._false, self._false, self._empty


def agent_steps_per_second(
    env: ParallelEnv, steps: int, repeats: int, policy: str = "random"
) -> tuple[float, int]:
    """Best rate over ``repeats`` runs of ``steps`` steps, and the ticks of the last run."""
    best, ticks = 0.0, 0
    n = len(env.possible_agents)
    for repeat in range(repeats):
        scores = np.random.default_rng(repeat).random((steps, n, 7))
        observations, _ = env.reset(seed=repeat)
        start, done = time.perf_counter(), 0
        for k in range(steps):
            if not env.agents:
                observations, _ = env.reset(seed=repeat)
            if policy == "first":
                actions = {a: int(o["action_mask"].argmax()) for a, o in observations.items()}
            else:
                row = scores[k]
                actions = {
                    a: int((row[i] * o["action_mask"]).argmax())
                    for i, (a, o) in enumerate(observations.items())
                }
            observations, *_ = env.step(actions)
            done += len(actions)
        best = max(best, done / (time.perf_counter() - start))
        ticks = getattr(env, "tick", 0)
    return best, ticks


def main() -> None:
    args = parse_args(Args, description=__doc__ or "")
    check_choice("policy", args.policy, ("random", "first"))
    print(
        f"map {args.map}, {args.agents} agents, {args.steps} steps x {args.repeats} repeats, "
        f"{args.policy} legal actions"
    )
    for mode in ("move", "strategy"):
        env = ccpp_env.parallel_env(
            map_name=args.map, n_agents=args.agents, action_mode=mode, max_cycles=10**9
        )
        agent_steps_per_second(env, 20, 1)  # compile or load the core
        measure = (args.steps, args.repeats, args.policy)
        ours, ticks = agent_steps_per_second(env, *measure)
        base, _ = agent_steps_per_second(DoNothingEnv(env), *measure)
        floor, _ = agent_steps_per_second(MinimalEnv(env), *measure)
        per_step = 1e6 * args.agents / ours
        print(
            f"{mode:<8} ccpp_v0 {ours:>9.0f} agent-steps/s ({per_step:.1f} us/step, "
            f"{ticks / args.steps:.1f} ticks/step, {per_step * args.steps / ticks:.1f} us/tick)"
            f"   do-nothing {base:>9.0f} (ratio {ours / base:.2f})"
            f"   minimal {floor:>9.0f} (ratio {ours / floor:.3f})"
        )


if __name__ == "__main__":
    main()
