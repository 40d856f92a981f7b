"""Command-line options generated from a dataclass whose fields carry docstrings.

Scripts describe their arguments once, as a dataclass ``Args`` with one docstring per field
(CleanRL style); ``parse_args(Args)`` turns it into an argparse parser whose ``--help`` shows
those docstrings and the defaults.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import textwrap
from collections.abc import Iterable, Mapping, Sequence
from typing import Any, TypeVar

T = TypeVar("T")


def field_docs(cls: type) -> dict[str, str]:
    """The docstring written under each field of dataclass ``cls``."""
    source = textwrap.dedent(inspect.getsource(cls))
    body = ast.parse(source).body[0]
    assert isinstance(body, ast.ClassDef)
    docs: dict[str, str] = {}
    statements = body.body
    for node, after in zip(statements, statements[1:], strict=False):
        if (
            isinstance(node, ast.AnnAssign)
            and isinstance(node.target, ast.Name)
            and isinstance(after, ast.Expr)
            and isinstance(after.value, ast.Constant)
            and isinstance(after.value.value, str)
        ):
            docs[node.target.id] = " ".join(after.value.value.split())
    return docs


#: Words read as True and as False on the command line.
TRUE_WORDS, FALSE_WORDS = ("true", "yes", "on", "1"), ("false", "no", "off", "0")


def parse_bool(text: str) -> bool:
    """Read a command-line truth value (``true``/``false``, ``yes``/``no``, ``on``/``off``, 1/0)."""
    lowered = text.strip().lower()
    if lowered in TRUE_WORDS + FALSE_WORDS:
        return lowered in TRUE_WORDS
    raise argparse.ArgumentTypeError(f"expected true or false, got {text!r}")


def add_dataclass_arguments(
    parser: argparse.ArgumentParser,
    cls: type,
    unset: bool = False,
    *,
    only: Iterable[str] | None = None,
    skip: Iterable[str] = (),
    defaults: Mapping[str, Any] | None = None,
) -> None:
    """Add one ``--field-name`` option per field of dataclass ``cls`` (defaults as given).

    With ``unset`` an option not given is left out of the parsed namespace, so the caller
    can fill it from defaults of its own; the help still shows the field's default, or the
    one in ``defaults``. ``only`` and ``skip`` choose the fields.
    """
    docs = field_docs(cls)
    hints = {f.name: f.type for f in dataclasses.fields(cls)}
    chosen = set(only) if only is not None else None
    for field in dataclasses.fields(cls):
        if field.name in skip or (chosen is not None and field.name not in chosen):
            continue
        default = (defaults or {}).get(field.name, field.default)
        kind = str(hints[field.name])
        convert: Any = str
        if "bool" in kind:
            convert = parse_bool
        elif "int" in kind:
            convert = int
        elif "float" in kind:
            convert = float
        parser.add_argument(
            "--" + field.name.replace("_", "-"),
            dest=field.name,
            type=convert,
            default=argparse.SUPPRESS if unset else default,
            help=f"{docs.get(field.name, '')} (default: {default})".replace("%", "%%"),
        )


def parse_args(cls: type[T], argv: Sequence[str] | None = None, description: str = "") -> T:
    """Parse ``argv`` into an instance of dataclass ``cls``."""
    parser = argparse.ArgumentParser(description=description)
    add_dataclass_arguments(parser, cls)
    return cls(**vars(parser.parse_args(argv)))
