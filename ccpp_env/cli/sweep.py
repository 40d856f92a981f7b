"""``ccpp sweep``: run a grid of trials into a SQLite results file."""

from __future__ import annotations

import argparse
from typing import Any

from ccpp_env.cli.options import (
    SEEDS_HELP,
    UsageError,
    model_option_specs,
    parse_seeds,
    split_assignment,
)
from ccpp_env.sweep.runner import BACKENDS, run_sweep
from ccpp_env.sweep.spec import expand_grid, expand_tasks


def _options(items: list[str]) -> dict[str, list[Any]]:
    """``NAME=V1,V2`` items as {field: values}, each value read as the field's type."""
    specs = {spec.name: spec for spec in model_option_specs()}
    options: dict[str, list[Any]] = {}
    for item in items:
        name, text = split_assignment(item, "--option")
        if name not in specs:
            raise UsageError(f"--option {name}: unknown model option")
        if name in ("n_agents", "strategy", "regime"):
            flag = {"n_agents": "--agents", "strategy": "--strategies", "regime": "--regimes"}
            raise UsageError(f"--option {name}: the grid sets {name} with {flag[name]}")
        try:
            options[name] = [specs[name].parse(value) for value in text.split(",")]
        except argparse.ArgumentTypeError as error:
            raise UsageError(f"--option: {error}") from None
    return options


def add_sweep(commands: argparse._SubParsersAction) -> None:
    """Register ``ccpp sweep``."""
    parser = commands.add_parser(
        "sweep",
        help="run a grid of trials into a SQLite results file (resumable)",
        description="Run every missing trial of a grid; each finished trial is one row of --db.",
    )
    parser.add_argument("--maps", default=None, help="comma-separated maps or all (default: all)")
    parser.add_argument(
        "--task", default=None, metavar="NAME[,NAME...]",
        help="named tasks instead of --maps (ccpp tasks lists them): each sets its map, robots "
        "and model options",
    )  # fmt: skip
    parser.add_argument(
        "--strategies", default="all", help="comma-separated strategies or all (default: all)"
    )
    parser.add_argument(
        "--regimes", default="all", help="comma-separated regimes or all (default: all)"
    )
    parser.add_argument(
        "--return-modes",
        default="charge",
        help="for regime return: charge, dock or both (default: charge)",
    )
    parser.add_argument("--seeds", type=parse_seeds, default="0-4", metavar="SEEDS",
                        help=f"{SEEDS_HELP} (default: 0-4)")  # fmt: skip
    parser.add_argument(
        "--ticks", type=int, default=500_000, help="ticks per trial (default: 500000)"
    )
    parser.add_argument(
        "--agents", default=None,
        help="comma-separated numbers of agents (default: 20, or each task's)",
    )  # fmt: skip
    parser.add_argument(
        "--option",
        action="append",
        default=[],
        metavar="NAME=V1[,V2...]",
        help="a ModelConfig field and the values to sweep (repeatable)",
    )
    parser.add_argument("--workers", type=int, default=2, help="worker processes (default: 2)")
    parser.add_argument("--backend", choices=BACKENDS, default="local", help="where trials run")
    parser.add_argument(
        "--address", default=None, help="Ray cluster address (default: start a local one)"
    )
    parser.add_argument(
        "--db", default="results.sqlite", help="the SQLite results file (default: results.sqlite)"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(handler=sweep_command)


def _seed_text(seeds: list[int]) -> str:
    """``0-4`` for consecutive seeds, else ``0,3,7``."""
    if len(seeds) > 2 and seeds == list(range(seeds[0], seeds[-1] + 1)):
        return f"{seeds[0]}-{seeds[-1]}"
    return ",".join(map(str, seeds))


def sweep_command(args: argparse.Namespace) -> int:
    """Expand the grid of ``ccpp sweep`` and run what is missing."""
    modes = "charge,dock" if args.return_modes == "both" else args.return_modes
    agents = None if args.agents is None else [int(n) for n in str(args.agents).split(",")]
    options = _options(args.option)
    if args.task is not None:
        if args.maps is not None:
            raise UsageError(
                f"give --task or --maps, not both: the task sets the map (--task {args.task}, "
                f"--maps {args.maps})"
            )
        specs = expand_tasks(args.task, args.strategies, args.regimes, args.seeds, agents,
                             args.ticks, modes, options)  # fmt: skip
        where = f"tasks {args.task}"
    else:
        maps = args.maps or "all"
        specs = expand_grid(
            maps, args.strategies, args.regimes, args.seeds, agents or [20], args.ticks, modes,
            options,
        )  # fmt: skip
        where = f"maps {maps}"
    shown = args.agents or ("each task's" if args.task else "20")
    print(
        f"ccpp sweep: {len(specs)} trials of {args.ticks} ticks ({where}, strategies "
        f"{args.strategies}, regimes {args.regimes}, seeds {_seed_text(args.seeds)}, agents "
        f"{shown}) into {args.db}",
        flush=True,
    )
    summary = run_sweep(
        specs, args.db, args.workers, args.backend, not args.no_progress, args.address
    )
    print(
        f"{summary.requested} trials: {summary.already_stored} already in {args.db}, "
        f"{summary.ran} run now"
        + (
            f", {summary.claimed_elsewhere} left to another sweep running on this file"
            if summary.claimed_elsewhere
            else ""
        )
    )
    return 0


def add_report(commands: argparse._SubParsersAction) -> None:
    """Register ``ccpp report``."""
    parser = commands.add_parser(
        "report",
        help="figures (PNG) and tables (CSV, Markdown) of a results file",
        description="Fig. 3-style figures per map and tables of mean D and C over seeds.",
    )
    parser.add_argument(
        "--db", default="results.sqlite", help="the SQLite results file (default: results.sqlite)"
    )
    parser.add_argument("--out", default="report", help="folder for the figures and tables")
    parser.set_defaults(handler=report_command)


def report_command(args: argparse.Namespace) -> int:
    """Write the report of ``ccpp report``."""
    from ccpp_env.sweep.report import report

    for path in report(args.db, args.out):
        print(path)
    return 0
