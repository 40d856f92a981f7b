"""``ccpp compile``: compile (or load) the simulation and the env's step ahead of a first run.

numba compiles the package's code on its first call after an install or a change of the
compiled code and caches it (``docs/performance.md``), once per controller: the tick loop
is compiled with the plan of the controller it plays. ``ccpp compile`` makes those calls
now, a trial of every controller that has strategy names and the env's reset and step in
every action mode, and prints what each took: a build step (a container image, a CI job,
``make test``) runs it once so that no test or user waits later.
"""

from __future__ import annotations

import argparse
import functools
import time
from collections.abc import Callable

import numpy as np


def _trial(strategy: str) -> None:
    from ccpp_env.trial import run_trial

    run_trial("d", strategy, "usual", ticks=200, seed=0)


def _env(mode: str) -> None:
    from ccpp_env.ccpp_v0 import parallel_env

    env = parallel_env(map_name="d", action_mode=mode, max_cycles=20)
    observations, _ = env.reset(seed=0)
    rng = np.random.default_rng(0)
    while env.agents:  # random legal actions, so robots move
        actions = {
            agent: int(rng.choice(np.flatnonzero(observations[agent]["action_mask"])))
            for agent in env.agents
        }
        observations, *_ = env.step(actions)
    from ccpp_env.envs.copies import CopyBatch

    batch = CopyBatch(env.static, [env.copy, env.copy])  # the vector env's lists of copies
    batch.replace(1, env.copy)


def steps() -> list[tuple[str, Callable[[], None]]]:
    """What ``warm`` runs, in order: (what, the call), for every controller of the registry."""
    from ccpp_env.controllers.registry import CONTROLLERS

    out: list[tuple[str, Callable[[], None]]] = []
    for unit in CONTROLLERS:
        if unit.names:
            out.append((f"a trial of {', '.join(unit.names)}",
                        functools.partial(_trial, unit.names[0])))  # fmt: skip
        if unit.action_mode is not None:
            out.append((f"the env's reset and step, {unit.action_mode} mode",
                        functools.partial(_env, unit.action_mode)))  # fmt: skip
    return out


def warm(report: Callable[[str, float], None] | None = None) -> float:
    """Compile or load every step of ``steps()``; ``report(what, seconds)`` after each.

    Returns:
        The seconds it all took.
    """
    total = 0.0
    for what, call in steps():
        start = time.perf_counter()
        call()
        seconds = time.perf_counter() - start
        total += seconds
        if report is not None:
            report(what, seconds)
    return total


def add_compile(commands: argparse._SubParsersAction) -> None:
    """``ccpp compile``: compile (or load from the cache) what a first run calls."""
    parser = commands.add_parser(
        "compile",
        help="compile (or load from the cache) the simulation and the env's step",
        description="Compile, or load from numba's cache, what a first trial and a first env "
        "step call, and print the seconds of each: a few when the cache holds them.",
    )
    parser.set_defaults(handler=compile_command)


def compile_command(args: argparse.Namespace) -> int:
    """Run ``warm`` and print a line per step."""
    import numba

    def report(what: str, seconds: float) -> None:
        print(f"{what}: {seconds:.1f} s", flush=True)

    total = warm(report)
    print(f"done in {total:.1f} s; cache: {numba.config.CACHE_DIR}")  # type: ignore[attr-defined]
    return 0
