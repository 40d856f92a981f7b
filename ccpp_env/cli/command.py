"""The ``ccpp`` command line.

``ccpp run`` plays one trial of the paper's scripted agents (:func:`ccpp_env.run_trial`) and
prints its summary or, with ``--json``, its scalar results. Every field of
:class:`ccpp_env.config.ModelConfig` is an option ``--<field-name>`` whose help is the field's
docstring; ``--option NAME=VALUE`` sets one by name.

A subcommand is one ``add_<name>`` function in :data:`COMMANDS`, or one contributed by another
package through the entry-point group :data:`COMMAND_GROUP`: it adds its parser to the
subparsers and registers its handler, ``handler(args) -> exit code``, with ``set_defaults``.
Errors of the user (a ``ValueError`` or ``TypeError`` of the package, an unreadable file) end
as ``ccpp: error: <message>`` on stderr with exit code 2, as argparse's own errors do.
"""

from __future__ import annotations

import argparse
import json
import os
import sqlite3
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from ccpp_env.cli.compile import add_compile
from ccpp_env.cli.diagnose import add_diagnose
from ccpp_env.cli.options import (
    add_model_options,
    map_of,
    model_options,
    window_of,
)
from ccpp_env.cli.record import add_record
from ccpp_env.cli.sweep import add_report, add_sweep
from ccpp_env.cli.tasks import add_tasks
from ccpp_env.extras import DependencyNotInstalled
from ccpp_env.maps import MAP_NAMES
from ccpp_env.trial import default_warmup, run_trial


def add_run(commands: argparse._SubParsersAction) -> None:
    """``ccpp run``: one trial of the paper's scripted agents."""
    parser = commands.add_parser(
        "run",
        help="run one trial and print D, C and the fleet's actions",
        description="Run one trial of the paper's scripted agents (ccpp_env.run_trial).",
        usage="%(prog)s [--map NAME | --map-file PATH] [--ticks N] [--seed N] [--json] "
        "[--no-progress] [MODEL OPTIONS] (see --help)",
    )
    parser.add_argument("--map", choices=MAP_NAMES, default=None, help="paper map (default: b)")
    parser.add_argument(
        "--map-file", type=Path, metavar="PATH", help="an ASCII map file instead of --map"
    )
    parser.add_argument(
        "--map-option",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="layout option of the paper map, e.g. share=0.5 for map a (repeatable)",
    )
    parser.add_argument(
        "--ticks", type=int, default=500_000, help="ticks to simulate (default: 500000)"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the trial (default: 0)")
    parser.add_argument(
        "--warmup", type=int, default=None, metavar="TICKS",
        help="burn-in: the means are over the windows after it (default: 50000, or a tenth "
        "of a shorter trial, at most the start of the last --window)",
    )  # fmt: skip
    parser.add_argument(
        "--no-progress", action="store_true", help="no progress bar (shown from 100000 ticks)"
    )
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    add_model_options(parser)
    parser.set_defaults(handler=run_command)


def run_command(args: argparse.Namespace) -> int:
    """Run the trial of ``ccpp run`` and print its results."""
    options = model_options(args)
    warmup = args.warmup
    if warmup is None:  # the default burn-in, of the window the user set
        warmup = default_warmup(args.ticks, window_of(options))
    result = run_trial(
        map_of(args),
        ticks=args.ticks,
        seed=args.seed,
        warmup=warmup,
        progress=not args.no_progress and args.ticks >= 100_000,
        **options,
    )
    if not args.json:
        print(result.summary())
        return 0
    scalars = {
        "map": result.map_name,
        "strategy": result.config.strategy,
        "regime": result.config.regime,
        "n_agents": result.config.n_agents,
        "ticks": result.ticks,
        "seed": result.seed,
        "d_req": result.d_req,
        "warmup": result.warmup,
        "D_mean": result.D_mean,
        "C_mean": result.C_mean,
        "met_share": result.met_share,
        "c_reference": result.c_reference,
        "saving": result.saving,
        "D_tail": result.tail[0],
        "C_tail": result.tail[1],
        "theta": [None if t != t else t for t in result.theta.tolist()],
        "dirt_arrived": result.dirt_arrived,
        "dirt_vacuumed": result.dirt_vacuumed,
        "dirt_remaining": result.dirt_remaining,
        "energy": result.energy,
        "selections": dict(result.selections),
        "actions": dict(result.actions),
        "seconds": result.seconds,
        "config": result.config.as_options(),
    }
    print(json.dumps(scalars, indent=2))
    return 0


#: The subcommands of this package, each an ``add_<name>(subparsers)`` function.
COMMANDS: tuple[Callable[[argparse._SubParsersAction], None], ...] = (
    add_run,
    add_sweep,
    add_report,
    add_diagnose,
    add_record,
    add_tasks,
    add_compile,
)
#: Entry-point group through which other packages contribute subcommands (the baselines
#: contribute ``train`` and ``evaluate``): each entry point is an ``add_<name>`` function.
COMMAND_GROUP = "ccpp_env.commands"


def contributed_commands() -> list[Callable[[argparse._SubParsersAction], None]]:
    """The ``add_<name>`` functions registered in :data:`COMMAND_GROUP`, by name."""
    from importlib.metadata import entry_points

    found = sorted(entry_points(group=COMMAND_GROUP), key=lambda point: point.name)
    return [point.load() for point in found]


def build_parser() -> argparse.ArgumentParser:
    """The ``ccpp`` parser with all subcommands, this package's and the contributed ones."""
    parser = argparse.ArgumentParser(
        prog="ccpp",
        description="The continuous cooperative patrolling problem (Wu, Sugiyama & Sugawara).",
    )
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for add in (*COMMANDS, *contributed_commands()):
        add(commands)
    return parser


#: The commands that run the simulation core (a first run compiles it).
def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``ccpp`` command line; return the exit code (2 for a bad command line)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        return int(args.handler(args))
    except SystemExit as exit_:  # argparse: --help (0) or a usage error (2, already printed)
        return exit_.code if isinstance(exit_.code, int) else 2
    except BrokenPipeError:  # e.g. `ccpp run | head`: the reader has gone; silence the flush
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except (ValueError, TypeError, DependencyNotInstalled) as error:  # they say what is wrong
        print(f"ccpp: error: {error}", file=sys.stderr)
        return 2
    except sqlite3.DatabaseError as error:  # damaged past the pages a store checks on opening
        print(f"ccpp: error: a results database cannot be read or written ({error}); check the "
              "file given to --db or --store, or start a new one", file=sys.stderr)  # fmt: skip
        return 2
    except OSError as error:  # a folder or file that cannot be written (permissions, full disk)
        print(f"ccpp: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("ccpp: interrupted; everything finished is kept (the same command resumes)",
              file=sys.stderr)  # fmt: skip
        return 130
    except MemoryError as error:
        print(f"ccpp: error: out of memory ({error or 'an allocation failed'}); use fewer "
              "ticks, robots or workers", file=sys.stderr)  # fmt: skip
        return 1
