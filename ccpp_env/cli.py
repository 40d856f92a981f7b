"""The ``ccpp`` command line.

``ccpp run`` plays one trial of the paper's scripted agents (:func:`ccpp_env.run_trial`) and
prints its summary or, with ``--json``, its scalar results. Every field of
:class:`ccpp_env.config.ModelConfig` is an option ``--<field-name>`` whose help is the field's
docstring; ``--option NAME=VALUE`` sets one by name.

A subcommand is one ``add_<name>`` function in :data:`COMMANDS`: it adds its parser to the
subparsers and registers its handler, ``handler(args) -> exit code``, with ``set_defaults``.
Errors of the user (a ``ValueError`` or ``TypeError`` of the package, an unreadable file) end
as ``ccpp: error: <message>`` on stderr with exit code 2, as argparse's own errors do.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import functools
import json
import os
import sys
import types
import typing
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from baselines.commands import add_evaluate, add_train
from baselines.learning import MissingExtraError
from ccpp_env.cli_args import FALSE_WORDS, TRUE_WORDS, field_docs
from ccpp_env.config import CHOICES, ModelConfig
from ccpp_env.maps import MAP_NAMES
from ccpp_env.sweep.cli import add_report, add_sweep
from ccpp_env.trial import run_trial

#: Extra spellings of model options (``--agents`` as in ``run_trial(n_agents=...)``).
ALIASES = {"n_agents": ("--agents",)}


class UsageError(ValueError):
    """A bad command line that argparse cannot detect."""


@dataclasses.dataclass(frozen=True)
class OptionSpec:
    """How one ModelConfig field is read from the command line.

    Attributes:
        name: the field name.
        kind: ``int``, ``float``, ``bool`` or ``str``.
        optional: whether ``none`` stands for None (a field typed ``X | None``).
        choices: the allowed strings of a ``str`` field (empty: any).
        default: the field's default.
        doc: the field's docstring.
    """

    name: str
    kind: type
    optional: bool
    choices: tuple[str, ...]
    default: Any
    doc: str

    @property
    def flag(self) -> str:
        """The option string, ``--field-name``."""
        return "--" + self.name.replace("_", "-")

    def parse(self, text: str) -> Any:
        """Convert a command-line value; raise ``ArgumentTypeError`` naming the field."""
        word = text.strip().lower()
        if self.optional and word == "none":
            return None
        if self.kind is bool:
            if word in TRUE_WORDS + FALSE_WORDS:
                return word in TRUE_WORDS
            raise argparse.ArgumentTypeError(f"{self.name}={text!r} is not valid; use true/false")
        if self.choices and text not in self.choices:
            raise argparse.ArgumentTypeError(
                f"{self.name}={text!r} is not valid; choose one of {', '.join(self.choices)}"
            )
        try:
            return self.kind(text)
        except ValueError:
            kind = {int: "an integer", float: "a number"}.get(self.kind, self.kind.__name__)
            none = " or none" if self.optional else ""
            raise argparse.ArgumentTypeError(
                f"{self.name}={text!r} is not valid; it must be {kind}{none}"
            ) from None

    def help(self) -> str:
        """The docstring and the default, escaped for argparse."""
        plain = self.default is None or isinstance(self.default, bool)
        shown = str(self.default).lower() if plain else self.default
        return f"{self.doc} (default: {shown})".replace("%", "%%")


@functools.cache
def model_option_specs() -> tuple[OptionSpec, ...]:
    """One :class:`OptionSpec` per ModelConfig field, read from the dataclass and its source.

    Docstrings are the string literals after each field; the choices of a ``str`` field are
    ``ccpp_env.config.CHOICES``.
    """
    docs = field_docs(ModelConfig)
    choices = CHOICES
    hints = typing.get_type_hints(ModelConfig)
    specs = []
    for field in dataclasses.fields(ModelConfig):
        kind, optional = hints[field.name], False
        if isinstance(kind, types.UnionType) or typing.get_origin(kind) is typing.Union:
            args = [a for a in typing.get_args(kind) if a is not type(None)]
            kind, optional = args[0], True
        doc = docs.get(field.name, field.name.replace("_", " ")).replace("``", "")
        specs.append(
            OptionSpec(field.name, kind, optional, choices.get(field.name, ()), field.default, doc)
        )
    return tuple(specs)


def add_model_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--<field>`` for every ModelConfig field and ``--option NAME=VALUE``."""
    group = parser.add_argument_group("model options (ModelConfig fields)")
    for spec in model_option_specs():
        flags = (spec.flag, *ALIASES.get(spec.name, ()))
        common: dict[str, Any] = {"dest": spec.name, "default": argparse.SUPPRESS}
        if spec.kind is bool and not spec.optional:
            group.add_argument(
                *flags, action=argparse.BooleanOptionalAction, help=spec.help(), **common
            )
        else:
            metavar = "{" + ",".join(spec.choices) + "}" if spec.choices else spec.kind.__name__
            metavar += "|none" if spec.optional else ""
            group.add_argument(*flags, type=spec.parse, metavar=metavar, help=spec.help(), **common)
    group.add_argument(
        "--option",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="set a model option by its field name, e.g. return_mode=dock (repeatable)",
    )


def _split(item: str, what: str) -> tuple[str, str]:
    name, sep, value = item.partition("=")
    if not sep or not name.strip():
        raise UsageError(f"{what} expects NAME=VALUE, got {item!r}")
    return name.strip().replace("-", "_"), value


def model_options(args: argparse.Namespace) -> dict[str, Any]:
    """The model options given on the command line (fields left out keep their default)."""
    specs = {spec.name: spec for spec in model_option_specs()}
    options = {name: getattr(args, name) for name in specs if hasattr(args, name)}
    for item in args.option:
        name, text = _split(item, "--option")
        if name in options:
            raise UsageError(f"model option {name} is given twice")
        try:  # an unknown name is passed on: ModelConfig names it in a TypeError
            options[name] = specs[name].parse(text) if name in specs else text
        except argparse.ArgumentTypeError as error:
            raise UsageError(f"--option: {error}") from None
    return options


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
        "--no-progress", action="store_true", help="no progress bar (shown from 100000 ticks)"
    )
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    add_model_options(parser)
    parser.set_defaults(handler=run_command)


def run_command(args: argparse.Namespace) -> int:
    """Run the trial of ``ccpp run`` and print its results."""
    map_str = None
    if args.map_file is not None:
        if args.map is not None:
            raise UsageError("give --map or --map-file, not both")
        try:
            map_str = args.map_file.read_text(encoding="utf-8")
        except OSError as error:
            raise UsageError(f"--map-file: cannot read {args.map_file}: {error.strerror}") from None
    map_options = {}
    for item in args.map_option:
        name, text = _split(item, "--map-option")
        try:
            map_options[name] = ast.literal_eval(text)
        except (ValueError, SyntaxError):
            map_options[name] = text
    result = run_trial(
        args.map or "b",
        ticks=args.ticks,
        seed=args.seed,
        map_str=map_str,
        map_options=map_options,
        progress=not args.no_progress and args.ticks >= 100_000,
        **model_options(args),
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
        "D_mean": result.D_mean,
        "C_mean": result.C_mean,
        "dirt_arrived": result.dirt_arrived,
        "dirt_vacuumed": result.dirt_vacuumed,
        "dirt_remaining": result.dirt_remaining,
        "energy": result.energy,
        "selections": dict(result.selections),
        "actions": dict(result.actions),
        "seconds": result.seconds,
        "config": dataclasses.asdict(result.config),
    }
    print(json.dumps(scalars, indent=2))
    return 0


#: The subcommands, each an ``add_<name>(subparsers)`` function.
COMMANDS: tuple[Callable[[argparse._SubParsersAction], None], ...] = (
    add_run,
    add_sweep,
    add_report,
    add_train,
    add_evaluate,
)


def build_parser() -> argparse.ArgumentParser:
    """The ``ccpp`` parser with all subcommands."""
    parser = argparse.ArgumentParser(
        prog="ccpp",
        description="The continuous cooperative patrolling problem (Wu, Sugiyama & Sugawara).",
    )
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for add in COMMANDS:
        add(commands)
    return parser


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
    except (ValueError, TypeError, MissingExtraError) as error:  # they say what is wrong
        print(f"ccpp: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
