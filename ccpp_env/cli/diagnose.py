"""``ccpp diagnose``: the energy-saving tests of a cell (``ccpp_env.diagnostics``), printed."""

from __future__ import annotations

import argparse
from typing import Any

from ccpp_env.cli.options import add_model_options, model_options, parse_seeds, window_of
from ccpp_env.diagnostics import diagnose
from ccpp_env.maps import MAP_NAMES
from ccpp_env.trial import default_warmup, run_trial


def add_diagnose(commands: argparse._SubParsersAction) -> None:
    """``ccpp diagnose``: the energy-saving tests of a cell, summarised."""
    parser = commands.add_parser(
        "diagnose",
        help="summarise the Return, Wait and docking tests of a cell",
        description="Run trials with record_checks=True and print, per kind of test, the "
        "estimator's bias |V| EV / D_t, 'met' against the truth, U_l = 0, P_act, the share "
        "acted on and the tests per charging cycle, after the burn-in.",
    )
    parser.add_argument("--map", choices=MAP_NAMES, default="b", help="paper map (default: b)")
    parser.add_argument("--ticks", type=int, default=500_000, help="ticks (default: 500000)")
    parser.add_argument("--seeds", type=parse_seeds, default=[0], help="e.g. 0-2 (default: 0)")
    parser.add_argument("--warmup", type=int, default=None, help="burn-in (default: a tenth)")
    add_model_options(parser)
    parser.set_defaults(handler=diagnose_command)


def diagnose_command(args: argparse.Namespace) -> int:
    """Run the cell of ``ccpp diagnose`` and print its table."""
    options: dict[str, Any] = model_options(args)
    options.setdefault("regime", "both")
    warmup = args.warmup
    if warmup is None:  # the default burn-in, of the window the user set
        warmup = default_warmup(args.ticks, window_of(options))
    results = [
        run_trial(
            args.map, ticks=args.ticks, seed=seed, warmup=warmup, record_checks=True, **options
        )  # fmt: skip
        for seed in args.seeds
    ]
    table = diagnose(results)
    cfg = results[0].config
    print(f"map {args.map}  strategy {cfg.strategy}  regime {cfg.regime}  seeds {args.seeds}  "
          f"ticks {args.ticks}, tests after a burn-in of {warmup} ticks")  # fmt: skip
    columns = ("tests", "per_cycle", "bias_mean", "bias_median", "met", "truly_met", "agree",
               "u_l_zero", "p_act_median", "acted")  # fmt: skip
    print(f"{'kind':<7}" + "".join(f"{c:>13}" for c in columns))
    for kind, row in table.items():
        print(f"{kind:<7}" + "".join(f"{row.get(c, float('nan')):>13.3f}" for c in columns))
    return 0
