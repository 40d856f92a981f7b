"""Argument checks shared by every config: each error names the parameter, value and allowed.

For example ``n_agents=0 is not valid; it must be an integer >= 1``.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable
from typing import Any


def invalid(name: str, value: Any, allowed: str) -> ValueError:
    """The error for ``name=value``: ``allowed`` says what would be valid."""
    return ValueError(f"{name}={value!r} is not valid; {allowed}")


def check_choice(name: str, value: Any, allowed: Iterable[Any], *, none_ok: bool = False) -> None:
    """``value`` is one of ``allowed`` (or None, with ``none_ok``)."""
    allowed = tuple(allowed)
    if value is None and none_ok:
        return
    if value not in allowed:
        listed = ", ".join(str(a) for a in allowed)
        raise invalid(name, value, f"choose {'None or ' if none_ok else ''}one of {listed}")


def check_int(name: str, value: Any, minimum: int = 1, *, none_ok: bool = False) -> None:
    """``value`` is an integer (not a bool) >= ``minimum`` (or None, with ``none_ok``)."""
    if value is None and none_ok:
        return
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise invalid(name, value, f"it must be an integer >= {minimum}")


def check_number(
    name: str,
    value: Any,
    *,
    minimum: float | None = None,
    maximum: float | None = None,
    above: bool = False,
) -> None:
    """``value`` is a finite real number within the bounds (``above``: strictly > minimum)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        raise invalid(name, value, "it must be a finite number")
    value = float(value)
    if minimum is not None and maximum is not None and not minimum <= value <= maximum:
        raise invalid(name, value, f"it must lie in [{minimum:g}, {maximum:g}]")
    if minimum is not None and (value < minimum or (above and value == minimum)):
        raise invalid(name, value, f"it must be {'>' if above else '>='} {minimum:g}")
    if maximum is not None and value > maximum:
        raise invalid(name, value, f"it must be <= {maximum:g}")


def check_bool(name: str, value: Any, *, error: type[Exception] = ValueError) -> None:
    """``value`` is True or False (not 1, 0 or "yes")."""
    if not isinstance(value, bool):
        raise error(f"{name}={value!r} is not valid; use True or False")
