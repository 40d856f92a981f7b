"""How ``ModelConfig`` fields are read from the command line, shared by every ``ccpp`` command.

Every field is an option ``--<field-name>`` whose help is the field's docstring;
``--option NAME=VALUE`` sets one by name. A ``UsageError`` is a bad command line argparse
cannot detect.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import functools
import types
import typing
from typing import Any

from ccpp_env.cli.args import FALSE_WORDS, TRUE_WORDS, field_docs
from ccpp_env.config import CHOICES, ModelConfig
from ccpp_env.controllers import registry
from ccpp_env.maps import MapSpec, map_spec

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
    """One :class:`OptionSpec` per model option, read from the dataclasses and their source.

    ModelConfig's fields, then each controller's options (``Unit.options``).

    Docstrings are the string literals after each field; the choices of a ``str`` field are
    ``ccpp_env.config.CHOICES``.
    """
    specs = []
    for owner in (ModelConfig, *registry.OPTION_CLASSES):
        specs += _option_specs(owner)
    return tuple(spec for spec in specs if spec.name != "controller_options")


def _option_specs(owner: Any) -> list[OptionSpec]:
    """The specs of the fields of a dataclass of options."""
    docs = field_docs(owner)
    choices = CHOICES
    hints = typing.get_type_hints(owner)
    specs = []
    for field in dataclasses.fields(owner):
        kind, optional = hints[field.name], False
        if isinstance(kind, types.UnionType) or typing.get_origin(kind) is typing.Union:
            args = [a for a in typing.get_args(kind) if a is not type(None)]
            kind, optional = args[0], True
        doc = docs.get(field.name, field.name.replace("_", " ")).replace("``", "")
        specs.append(
            OptionSpec(field.name, kind, optional, choices.get(field.name, ()), field.default, doc)
        )
    return specs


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


def map_of(args: argparse.Namespace) -> MapSpec:
    """The map of ``--map`` (default ``b``), ``--map-file`` or ``--map-option NAME=VALUE``.

    ``--map`` beside ``--map-file`` is refused; a ``--map-option`` value is a Python literal
    (``0.5``, ``'corners'``) or, failing that, the text as given.
    """
    text = None
    if args.map_file is not None:
        if args.map is not None:
            raise UsageError("give --map or --map-file, not both")
        try:
            text = args.map_file.read_text(encoding="utf-8")
        except OSError as error:
            raise UsageError(f"--map-file: cannot read {args.map_file}: {error.strerror}") from None
    layout: dict[str, Any] = {}
    for item in getattr(args, "map_option", ()):
        name, value = split_assignment(item, "--map-option")
        try:
            layout[name] = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            layout[name] = value
    return map_spec(None if text is not None else args.map, text, layout)


def split_assignment(item: str, what: str) -> tuple[str, str]:
    """``NAME=VALUE`` as (name with ``_`` for ``-``, value); ``what`` names the option."""
    name, sep, value = item.partition("=")
    if not sep or not name.strip():
        raise UsageError(f"{what} expects NAME=VALUE, got {item!r}")
    return name.strip().replace("-", "_"), value


def model_options(args: argparse.Namespace) -> dict[str, Any]:
    """The model options given on the command line (fields left out keep their default)."""
    specs = {spec.name: spec for spec in model_option_specs()}
    options = {name: getattr(args, name) for name in specs if hasattr(args, name)}
    for item in args.option:
        name, text = split_assignment(item, "--option")
        if name in options:
            raise UsageError(f"model option {name} is given twice")
        try:  # an unknown name is passed on: ModelConfig names it in a TypeError
            options[name] = specs[name].parse(text) if name in specs else text
        except argparse.ArgumentTypeError as error:
            raise UsageError(f"--option: {error}") from None
    return options


def window_of(options: dict[str, Any]) -> int:
    """The D/C window of a trial with the model ``options`` of the command line.

    The one the user set (``--window``, ``--option window=...``), else the default: what the
    default burn-in, ``default_warmup(ticks, window)``, must follow. A bad option raises the
    error ``run_trial`` would.
    """
    return int(ModelConfig.from_options(**options).window)


#: What ``--seeds`` takes, in every command's help.
SEEDS_HELP = "one seed N, seeds A-B (both included) or a list a,b,c"


def parse_seeds(text: str) -> list[int]:
    """Seeds on the command line, one syntax for every command (``SEEDS_HELP``).

    ``0-4`` (both ends included), ``0,3,7``, or one seed ``3``: a bare number is a seed,
    never a count.
    """
    try:
        if "-" in text.strip()[1:]:
            low, high = (int(part) for part in text.split("-", 1))
            if low > high:
                raise argparse.ArgumentTypeError(
                    f"seeds {text!r} are not valid: the first seed must not exceed the last"
                )
            seeds = list(range(low, high + 1))
        else:
            seeds = [int(part) for part in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"seeds {text!r} are not valid; give FIRST-LAST, a,b,c or one seed"
        ) from None
    if any(seed < 0 for seed in seeds):
        raise argparse.ArgumentTypeError(f"seeds {text!r} are not valid; seeds are >= 0")
    return seeds
