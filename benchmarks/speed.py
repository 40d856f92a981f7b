"""Speed of ``run_trial`` per strategy and regime, and of the dirt process alone.

Usage::

    python benchmarks/speed.py                      # the full benchmark (a few minutes)
    python benchmarks/speed.py --ticks 2000 --repeats 1 --reference-ticks 200   # seconds

First one tiny trial compiles the numba kernels (or loads them from numba's cache); its time
is reported on its own. Then every strategy x regime runs ``--repeats`` trials and the best
``TrialResult.seconds`` is reported with the target "< 1 s for 500,000 ticks" (scaled to
``--ticks``). Last, the dirt process of eq. (1) alone on the same map: the fast core
(``init_dirt``/``arrive_dirt`` in a compiled loop over ``--ticks`` ticks) against
``ccpp_env.reference.BernoulliDirt`` (numpy, one draw per node per tick) and its plain-Python
loop, each timed over fewer ticks and projected to ``--ticks``. Only numbers are printed.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from functools import partial

import numpy as np
from numba import njit

from ccpp_env import MAP_NAMES, STRATEGIES, get_map, run_trial
from ccpp_env.cli import args as cli_args
from ccpp_env.config import REGIMES
from ccpp_env.controllers.registry import unit_named
from ccpp_env.core.dirt import DirtState, arrive_dirt, init_dirt
from ccpp_env.reference import BernoulliDirt

#: The speed target: one trial of this many ticks in under TARGET_SECONDS.
TARGET_TICKS, TARGET_SECONDS = 500_000, 1.0


@dataclass(frozen=True)
class Args:
    """Options of the benchmark (each field is a ``--field-name`` option)."""

    ticks: int = 500_000
    """ticks per trial (and for the fast dirt core)"""
    map: str = "b"
    """paper map a, b, c or d"""
    agents: int = 20
    """number of agents"""
    repeats: int = 2
    """trials per strategy and regime; the best time is reported"""
    strategies: str = ",".join(STRATEGIES)
    """comma-separated target strategies"""
    regimes: str = ",".join(REGIMES)
    """comma-separated energy-saving regimes"""
    reference_ticks: int = 20_000
    """ticks timed for the numpy reference BernoulliDirt"""
    python_ticks: int = 2_000
    """ticks timed for the plain-Python loop (at most --reference-ticks; it is slow)"""
    seed: int = 0
    """seed of every trial"""


def parse_args(argv: list[str] | None = None) -> Args:
    """Build ``Args`` from the command line (the field docstrings are the help)."""
    args = cli_args.parse_args(Args, argv, description=__doc__.split("\n\n")[0])
    for name, allowed in (("map", MAP_NAMES), ("strategies", STRATEGIES), ("regimes", REGIMES)):
        bad = [value for value in getattr(args, name).split(",") if value not in allowed]
        if bad:
            message = f"--{name}: unknown {', '.join(bad)}; choose from {', '.join(allowed)}"
            print(f"speed.py: error: {message}", file=sys.stderr)
            raise SystemExit(2)
    return args


@njit(nogil=True)
def arrive_all(dirt: DirtState, ticks: int, rng: np.random.Generator) -> int:
    """The fast core's dirt process alone: ``arrive_dirt`` at ticks 1..ticks."""
    total = 0
    for t in range(1, ticks + 1):
        total += arrive_dirt(dirt, t, rng)
    return total


def time_trials(args: Args) -> None:
    """Print the compile time and the table of trial speeds."""
    start = time.perf_counter()
    run_trial(args.map, ticks=200, seed=args.seed, n_agents=args.agents)
    first = time.perf_counter() - start
    tiny = run_trial(args.map, ticks=200, seed=args.seed, n_agents=args.agents).seconds
    print(f"first call (compile or numba cache load, map build): {first:.2f} s")
    print(f"second call of 200 ticks (simulation only): {tiny * 1e3:.2f} ms\n")

    target = TARGET_SECONDS * args.ticks / TARGET_TICKS
    print(
        f"trials: map {args.map}, {args.agents} agents, {args.ticks} ticks, best of {args.repeats}"
    )
    header = f"{'strategy':<10} {'regime':<7} {'s/trial':>9} {'ticks/s':>11} {'agent-steps/s':>14}"
    print(f"{header}  target < {target:.3g} s")
    for strategy in args.strategies.split(","):
        for regime in args.regimes.split(","):
            runs = unit_named(strategy).regimes  # None: every regime
            if runs is not None and regime not in runs:
                continue
            seconds = min(
                run_trial(args.map, strategy, regime, args.ticks, args.seed, args.agents).seconds
                for _ in range(args.repeats)
            )
            rate = args.ticks / seconds
            print(
                f"{strategy:<10} {regime:<7} {seconds:>9.3f} {rate:>11.3e} "
                f"{rate * args.agents:>14.3e}  {'yes' if seconds < target else 'NO'}"
            )


def time_dirt(args: Args) -> None:
    """Print the speed of the dirt process alone: fast core vs the references."""
    p = get_map(args.map).p
    expected = float(p.sum())
    start = time.perf_counter()
    arrive_all(init_dirt(p, np.random.default_rng(args.seed)), 1, np.random.default_rng(0))
    print(f"\ndirt process alone on map {args.map}: {len(p)} nodes, sum P_v = {expected:.4f}")
    print(f"(compiling the fast core's loop: {time.perf_counter() - start:.2f} s)")
    python_ticks = min(args.python_ticks, args.reference_ticks)

    def fast(ticks: int) -> tuple[int, float]:
        rng = np.random.default_rng(args.seed)
        dirt = init_dirt(p, rng)
        start = time.perf_counter()
        return arrive_all(dirt, ticks, rng), time.perf_counter() - start

    def reference(ticks: int, python: bool = False) -> tuple[int, float]:
        dirt = BernoulliDirt(p, np.random.default_rng(args.seed))
        start = time.perf_counter()
        return dirt.run(ticks, python=python), time.perf_counter() - start

    methods = (
        ("fast core (numba)", fast, args.ticks),
        ("BernoulliDirt numpy", reference, args.reference_ticks),
        ("BernoulliDirt python", partial(reference, python=True), python_ticks),
    )
    print(
        f"{'method':<21} {'ticks':>8} {'ticks/s':>11} {'pieces/tick':>11} "
        f"{f's/{args.ticks} ticks':>16} {'fast core x':>11}"
    )
    fast_rate = 0.0
    for name, method, ticks in methods:
        pieces, seconds = method(ticks)
        rate = ticks / seconds
        fast_rate = fast_rate or rate
        print(
            f"{name:<21} {ticks:>8} {rate:>11.3e} {pieces / ticks:>11.4f} "
            f"{args.ticks / rate:>16.4g} {fast_rate / rate:>11.1f}"
        )


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    time_trials(args)
    time_dirt(args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
