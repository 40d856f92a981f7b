"""Scripted-baseline benchmark: the paper's five strategies on one map, D and C side by side.

Runs R, PGS, RS, BNPS and AMTDS/ESC under the usual and Return regimes (Sec. 5.2) for a short
trial each and prints mean D (eq. 7, with D/D_req) and mean C (eq. 8, against the theoretical
15 for 20 agents) over the windows after a warm-up: every agent leaves the base at tick 1 with
a full battery, and the fleet needs some 20,000 ticks to lose that rhythm. ``make demo`` runs it
with the defaults below.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import ccpp_env
from ccpp_env.cli_args import parse_args


@dataclass(frozen=True)
class Args:
    """Arguments of the benchmark."""

    map: str = "b"
    """Paper map a, b, c or d."""
    strategies: str = "r,pgs,rs,bnps,amtds-esc"
    """Comma-separated strategies."""
    regimes: str = "usual,return"
    """Comma-separated regimes (usual, return, wait, both)."""
    ticks: int = 100_000
    """Ticks per trial (the paper's trials have 500,000)."""
    warmup: int = 20_000
    """Ticks at the start left out of the means (a multiple of the 100-tick window)."""
    seeds: int = 2
    """Seeds per cell; the table shows means over them."""
    agents: int = 20
    """Number of agents."""
    return_mode: str = "charge"
    """What follows a Return: charge (as printed) or dock."""


def main(argv: Sequence[str] | None = None) -> None:
    """Run the benchmark and print its table."""
    args = parse_args(Args, argv, description=__doc__ or "")
    start = time.perf_counter()
    print(
        f"map {args.map}, {args.agents} agents, {args.ticks} ticks x {args.seeds} seeds per cell;"
        f" means over ticks {args.warmup}-{args.ticks}"
    )
    header = f"{'strategy':<10} {'regime':<7} {'D':>9} {'D/D_req':>8} {'C':>7} {'C/15':>6}"
    print(header)
    print("-" * len(header))
    for strategy in args.strategies.split(","):
        for regime in args.regimes.split(","):
            results = [
                ccpp_env.run_trial(
                    args.map,
                    strategy,
                    regime,
                    args.ticks,
                    seed,
                    args.agents,
                    return_mode=args.return_mode,
                )  # fmt: skip
                for seed in range(args.seeds)
            ]
            skip = args.warmup // 100
            d = sum(float(r.D[skip:].mean()) for r in results) / len(results)
            c = sum(float(r.C[skip:].mean()) for r in results) / len(results)
            d_req = results[0].d_req or float("nan")
            print(
                f"{strategy:<10} {regime:<7} {d:>9.1f} {d / d_req:>8.3f} {c:>7.2f} {c / 15:>6.3f}"
            )
    print(f"done in {time.perf_counter() - start:.1f} s (first call includes compilation)")


if __name__ == "__main__":
    main()
