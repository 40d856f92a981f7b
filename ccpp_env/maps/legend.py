"""The one legend of map symbols and their dirt probabilities.

Every map of the project, packaged or user-made, is an ASCII grid read with this legend:

========  ==========================================================================
symbol    meaning
========  ==========================================================================
``#``     wall: not a node of the graph
``B``     the charging base, a node whose P_v is the map's ``base_p`` (default 1e-6)
``.``     floor, P_v = 1e-6 (eq. 16, "elsewhere")
``g``     gray, P_v = 1e-4 (eq. 16)
``r``     red, P_v = 1e-3 (eq. 16)
``u``     uniform-map dirt, P_v = 5e-6 (map (a))
``o``     clean floor, P_v = 0
========  ==========================================================================

:func:`merge_legend` adds or overrides dirt symbols (any single character except ``#``,
``B``, ``-`` and whitespace) with a validated probability.
"""

from __future__ import annotations

from collections.abc import Mapping
from numbers import Real
from types import MappingProxyType

from ccpp_env.checks import finite

WALL = "#"
BASE = "B"
FLOOR = "."
GRAY = "g"
RED = "r"
UNIFORM = "u"
CLEAN = "o"

P_FLOOR = 1e-6
P_GRAY = 1e-4
P_RED = 1e-3
P_UNIFORM = 5e-6
P_CLEAN = 0.0
DEFAULT_BASE_P = 1e-6

#: Reserved characters that can never be dirt symbols.
RESERVED = frozenset({WALL, BASE, "-"})

#: Symbol -> dirt probability P_v; ``None`` for the two structural symbols (wall, base).
LEGEND: Mapping[str, float | None] = MappingProxyType(
    {
        WALL: None,
        BASE: None,
        FLOOR: P_FLOOR,
        GRAY: P_GRAY,
        RED: P_RED,
        UNIFORM: P_UNIFORM,
        CLEAN: P_CLEAN,
    }
)


def check_probability(value: object, what: str) -> float:
    """Return ``value`` as a float if it is a finite probability in [0, 1].

    Args:
        value: The candidate probability (a real number, not a bool).
        what: How to name the value in the error message.

    Returns:
        The value as a Python float.

    Raises:
        ValueError: If the value is not a real number, not finite or outside [0, 1].
    """
    if isinstance(value, bool) or not isinstance(value, Real) or not finite(value):
        raise ValueError(f"{what} must be a finite float in [0, 1], got {value!r}")
    p = float(value)
    if not 0.0 <= p <= 1.0:
        raise ValueError(f"{what} must be a finite float in [0, 1], got {value!r}")
    return p


def merge_legend(extra: Mapping[str, float] | None = None) -> dict[str, float | None]:
    """Return :data:`LEGEND` with user dirt symbols added or overridden.

    Args:
        extra: Symbol -> P_v. Symbols are single non-whitespace characters other than
            ``#`` (wall), ``B`` (base) and ``-`` (used by the ``---`` header separator).

    Returns:
        A new dict, the full legend to parse a map with.

    Raises:
        ValueError: If a symbol or a probability is invalid; the message names ``legend``,
            the symbol and the value.
    """
    merged = dict(LEGEND)
    if extra is None:
        return merged
    if not isinstance(extra, Mapping):
        raise ValueError(f"legend must be a mapping of symbol -> P_v, got {extra!r}")
    for symbol, value in extra.items():
        if not isinstance(symbol, str) or len(symbol) != 1 or symbol.isspace():
            raise ValueError(
                f"legend symbol {symbol!r} (value {value!r}) must be a single "
                "non-whitespace character"
            )
        if symbol in RESERVED:
            raise ValueError(
                f"legend symbol {symbol!r} (value {value!r}) is reserved; "
                f"reserved symbols are {sorted(RESERVED)} ('#' wall, 'B' base, '-' separator)"
            )
        merged[symbol] = check_probability(value, f"legend[{symbol!r}]")
    return merged
