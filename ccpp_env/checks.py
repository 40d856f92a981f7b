"""Argument checks shared by every config: each error names the parameter, value and allowed.

For example ``n_agents=0 is not valid; it must be an integer >= 1``.
"""

from __future__ import annotations

import math
import numbers
import sys
from collections.abc import Iterable
from typing import Any

#: The largest integer option (a count of ticks, nodes or samples): the compiled core holds
#: them in 64-bit integers and adds a tick to a period, so each must stay below 2**62.
MAX_INTEGER = 2**62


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


def check_int(
    name: str,
    value: Any,
    minimum: int = 1,
    *,
    none_ok: bool = False,
    maximum: int | None = None,
) -> None:
    """``value`` is an integer (not a bool) >= ``minimum`` (or None, with ``none_ok``).

    With ``maximum``, it must also be at most that.
    """
    if value is None and none_ok:
        return
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise invalid(name, value, f"it must be an integer >= {minimum}")
    if maximum is not None and int(value) > maximum:
        raise invalid(name, value, f"it must be an integer in [{minimum}, {maximum:,}]")


#: What a finite number must also be: within a float's range (10**400 is not).
FLOAT_RANGE = f" (a float, of size at most {sys.float_info.max:.1e})"


def finite(value: numbers.Real) -> bool:
    """Whether the real ``value`` is finite as a float (10**400 is not: no float holds it)."""
    try:
        return math.isfinite(value)
    except OverflowError:  # an int (or a Fraction) beyond the largest float
        return False


def check_number(
    name: str,
    value: Any,
    *,
    minimum: float | None = None,
    maximum: float | None = None,
    above: bool = False,
) -> None:
    """``value`` is a finite real number within the bounds (``above``: strictly > minimum)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not finite(value):
        raise invalid(name, value, f"it must be a finite number{FLOAT_RANGE}")
    value = float(value)
    if minimum is not None and maximum is not None and not minimum <= value <= maximum:
        raise invalid(name, value, f"it must lie in [{minimum:g}, {maximum:g}]")
    if minimum is not None and (value < minimum or (above and value == minimum)):
        raise invalid(name, value, f"it must be {'>' if above else '>='} {minimum:g}")
    if maximum is not None and value > maximum:
        raise invalid(name, value, f"it must be <= {maximum:g}")


def plain_number(value: Any) -> Any:
    """A numpy scalar as the Python int or float it holds (anything else unchanged).

    A config then holds the same values whether they came from Python or numpy.
    """
    if type(value) in (bool, int, float):  # np.float64 is a float subclass: converted below
        return value
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        return float(value)
    return value


def normalize_numbers(config: Any) -> None:
    """Replace every numpy scalar field of a frozen dataclass by its Python value."""
    for name, value in vars(config).items():
        plain = plain_number(value)
        if plain is not value:
            object.__setattr__(config, name, plain)


def check_bool(name: str, value: Any, *, error: type[Exception] = ValueError) -> None:
    """``value`` is True or False (not 1, 0 or "yes")."""
    if not isinstance(value, bool):
        raise error(f"{name}={value!r} is not valid; use True or False")
