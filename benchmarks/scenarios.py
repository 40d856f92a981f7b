"""The scenarios beyond the paper (``docs/scenarios.md``): AMTDS/ESC on each, in one run.

Per map and scenario, AMTDS/ESC under the usual regime and ``both`` (Return with docking plus
Wait), under the scoring protocol: the paper's start, ``--ticks`` ticks (500,000), means over
the windows after the burn-in (50,000), then over ``--seeds`` (3-7) with standard errors. Each
row gives D/D_req, the share of windows within D_req, C, and the saving 1 - C/C_ref with the
scenario's own C_ref (a fleet of lighter robots has a smaller one). Trials run in ``--workers``
processes through the sweeps' executor.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import ccpp_env
from ccpp_env.cli.args import parse_args
from ccpp_env.cli.options import parse_seeds
from ccpp_env.sweep.runner import run_tasks
from ccpp_env.trial import mean_se

#: Every other robot is light: half the battery and half the cost per move (the same range
#: and duty cycle), so C_ref is 3/4 of the paper's.
MIXED = {"b_max": (2700.0, 1350.0) * 10, "b_cons": (3.0, 1.5) * 10, "k_charge": (1.0, 2.0) * 10}
#: Scenario -> (map variant option, model options).
SCENARIOS: dict[str, tuple[dict[str, Any], dict[str, Any]]] = {
    "paper": ({}, {}),
    "mixed batteries": ({}, MIXED),
    "4 bases, corners": ({"bases": "corners"}, {}),
    "4 bases, corners, nearest": ({"bases": "corners"}, {"charge_at": "nearest"}),
    "4 bases, blocks": ({"bases": "blocks"}, {}),
    "failures (1e-5, repair 5000)": ({}, {"failure_rate": 1e-5, "repair_time": 5000}),
    "5 fail at 200,000": ({}, {"failure_schedule": tuple((i, 200_000) for i in range(5))}),
    "unknown P_v": ({}, {"known_p": False}),
}


@dataclass(frozen=True)
class Args:
    """Arguments of the scenario benchmark."""

    maps: str = "b,d"
    """Comma-separated paper maps."""
    scenarios: str = "all"
    """Comma-separated scenario names (``all``: every one)."""
    ticks: int = 500_000
    """Ticks per trial."""
    warmup: int = 50_000
    """Burn-in in ticks, left out of the means."""
    seeds: str = "3-7"
    """The seeds (N, A-B or a,b,c)."""
    workers: int = 2
    """Worker processes."""


def play(job: tuple[str, str, str, int, int, int]) -> tuple[float, float, float, float, float]:
    """One trial: (D/D_req, met share, C, saving, D_req) of map x scenario x regime x seed."""
    map_name, scenario, regime, ticks, warmup, seed = job
    variant, options = SCENARIOS[scenario]
    grid = ccpp_env.get_map(map_name, **variant)
    result = ccpp_env.run_trial(grid, "amtds-esc", regime, ticks, seed, warmup=warmup, **options)
    d_req = result.d_req or math.nan
    met = result.met_share if result.met_share is not None else math.nan
    return result.D_mean / d_req, met, result.C_mean, result.saving, d_req


def main(argv: Sequence[str] | None = None) -> None:
    """Run every map x scenario x regime x seed and print the table."""
    args = parse_args(Args, argv, description=__doc__ or "")
    seeds = parse_seeds(args.seeds)
    names = list(SCENARIOS) if args.scenarios == "all" else args.scenarios.split(",")
    unknown = sorted(set(names) - set(SCENARIOS))
    if unknown:
        known = ", ".join(SCENARIOS)
        raise SystemExit(f"--scenarios: unknown {', '.join(unknown)}; known: {known}")
    jobs = [(m, s, r, args.ticks, args.warmup, seed) for m in args.maps.split(",")
            for s in names for r in ("usual", "both") for seed in seeds]  # fmt: skip
    results: dict[tuple[str, str, str, int, int, int], tuple[float, ...]] = {}
    run_tasks(play, jobs, results.__setitem__, workers=args.workers)
    print(f"AMTDS/ESC, {args.ticks} ticks, means after {args.warmup} ticks, seeds {args.seeds}\n")
    print("| map | scenario | regime | D/D_req | met share | C | saving |")
    print("|---|---|---|---|---|---|---|")
    for m in args.maps.split(","):
        for s in names:
            for r in ("usual", "both"):
                rows = [results[(m, s, r, args.ticks, args.warmup, seed)] for seed in seeds]
                (d, d_se), (met, _), (c, c_se), (saving, saving_se) = (
                    mean_se([row[k] for row in rows]) for k in range(4)
                )
                print(f"| {m} | {s} | {r} | {d:.3f} ± {d_se:.3f} | {met:.2f} | "
                      f"{c:.2f} ± {c_se:.2f} | {saving:.1%} ± {saving_se:.1%} |")  # fmt: skip


if __name__ == "__main__":
    main()
