"""Scripted-baseline benchmark: the paper's five strategies on one map, D and C side by side.

Runs R, PGS, RS, BNPS and AMTDS/ESC under the usual and Return regimes (Sec. 5.2) for a short
trial each and prints mean D (eq. 7, with its standard error over seeds, D/D_req and the share
of windows within D_req) and
mean C (eq. 8, with the saving against C_ref = n B_cons / (1 + k_charge B_cons), 15 for 20
agents) over the windows after the burn-in: every agent leaves the base at tick 1 with a full
battery, and the fleet needs some 20,000 ticks to lose that rhythm. ``make demo`` runs it with
the defaults below.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from dataclasses import dataclass

import ccpp_env
from ccpp_env.cli.args import parse_args
from ccpp_env.cli.options import parse_seeds
from ccpp_env.core.jit import NOTICE
from ccpp_env.trial import default_warmup, mean_se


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
    warmup: int = -1
    """Burn-in in ticks, left out of the means (-1: the package's default, a tenth of a trial
    up to 50,000 ticks)."""
    seeds: str = "0-1"
    """The seeds of each cell (one seed N, A-B or a,b,c); the table shows means over them."""
    agents: int = 20
    """Number of agents."""
    return_mode: str = "charge"
    """What follows a Return: charge (as printed) or dock."""


def main(argv: Sequence[str] | None = None) -> None:
    """Run the benchmark and print its table."""
    args = parse_args(Args, argv, description=__doc__ or "")
    try:
        seeds = parse_seeds(args.seeds)
    except argparse.ArgumentTypeError as error:
        raise SystemExit(f"benchmark: error: --seeds: {error}") from None
    warmup = default_warmup(args.ticks) if args.warmup < 0 else args.warmup
    start = time.perf_counter()
    print(
        f"map {args.map}, {args.agents} agents, {args.ticks} ticks x seeds {args.seeds} per cell;"
        f" means after a burn-in of {warmup} ticks"
    )
    header = (
        f"{'strategy':<10} {'regime':<7} {'D':>9} {'+- se':>7} {'D/D_req':>8} {'met':>5}"
        f" {'C':>7} {'+- se':>6} {'saving':>7}"
    )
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
                    warmup=warmup,
                )  # fmt: skip
                for seed in seeds
            ]
            d, d_se = mean_se([r.D_mean for r in results])
            c, c_se = mean_se([r.C_mean for r in results])
            met = sum(r.met_share or 0.0 for r in results) / len(results)
            saving = sum(r.saving for r in results) / len(results)
            d_req = results[0].d_req or float("nan")
            print(
                f"{strategy:<10} {regime:<7} {d:>9.1f} {d_se:>7.1f} {d / d_req:>8.3f} {met:>5.2f}"
                f" {c:>7.2f} {c_se:>6.2f} {saving:>7.1%}"
            )
    print(
        f"\nD_req = {d_req:g} on map {args.map}; C_ref = {results[0].c_reference:g}, the energy"
        " per tick of a fleet that never rests.\nGood: D/D_req at most 1 in nearly every"
        " window (met near 1) with the largest saving = 1 - C/C_ref."
    )
    if "return" in args.regimes.split(",") and args.return_mode == "charge":
        print(
            "Regime return is the paper's printed reading here (a returned robot recharges and"
            " leaves again),\nwhich saves nothing; --return-mode dock rests robots at the base"
            " instead (docs/model.md)."
        )
    note = " (the first run compiled the core)" if NOTICE.announced else ""
    print(f"done in {time.perf_counter() - start:.1f} s{note}")


if __name__ == "__main__":
    main()
