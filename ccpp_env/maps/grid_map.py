"""The immutable :class:`GridMap` and the map data-file format (:func:`parse_map`).

Data-file format (UTF-8 text)::

    # comment lines (starting with '#') and blank lines are allowed in the header only
    name: b
    description: Fig. 2(b), dirt near the walls
    d_req: 600.0
    base_p: 1e-06
    legend: x=0.02 y=0.5
    ---
    <grid: one line per row, one symbol per cell, see ccpp_env.maps.legend>

Everything before the first line that is exactly ``---`` is the header of ``key: value``
lines (keys ``name``, ``description``, ``d_req``, ``base_p``, ``legend``); without a ``---``
line the whole text is the grid. Blank lines around the grid and trailing whitespace of its
lines are ignored. Rows run top to bottom, moves are between 4-neighbours.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from functools import cached_property
from numbers import Real
from typing import Any

import numpy as np
import numpy.typing as npt

from ccpp_env.checks import finite
from ccpp_env.maps.legend import BASE, DEFAULT_BASE_P, WALL, check_probability, merge_legend

SEPARATOR = "---"
HEADER_KEYS = ("name", "description", "d_req", "base_p", "legend")


def _readonly(a: npt.ArrayLike, dtype: Any) -> Any:
    out = np.array(a, dtype=dtype, copy=True)
    out.flags.writeable = False
    return out


def _check_d_req(d_req: object) -> float | None:
    if d_req is None:
        return None
    if isinstance(d_req, Real) and not isinstance(d_req, bool) and finite(d_req):
        if float(d_req) > 0:
            return float(d_req)
    raise ValueError(f"d_req must be a positive finite number or None, got {d_req!r}")


def _check_rows(rows: tuple[str, ...]) -> tuple[int, int]:
    """Check that rows form a non-empty rectangle with a base; return the first base's cell."""
    if not rows or not rows[0]:
        raise ValueError("empty map: the grid has no rows (or an empty first row)")
    width = len(rows[0])
    for i, row in enumerate(rows):
        if len(row) != width:
            raise ValueError(
                f"ragged rows: row {i + 1} (1-based) has width {len(row)}, "
                f"expected width {width} (the width of row 1)"
            )
    bases = _base_cells(rows)
    if not bases:
        raise ValueError(f"no base: the grid has no {BASE!r} cell; at least one is required")
    return bases[0]


def _base_cells(rows: tuple[str, ...]) -> tuple[tuple[int, int], ...]:
    """The (row, col) of every base cell, in row-major order."""
    return tuple((i, j) for i, row in enumerate(rows) for j, c in enumerate(row) if c == BASE)


def _first_unreachable(floor: npt.NDArray[np.bool_], base: tuple[int, int]) -> tuple[int, int]:
    """Return the first (row-major) node not 4-connected to ``base``, or (-1, -1)."""
    h, w = floor.shape
    flat = floor.ravel()
    seen = np.zeros(h * w, dtype=bool)
    start = base[0] * w + base[1]
    seen[start] = True
    queue = deque([start])
    while queue:
        k = queue.popleft()
        r, c = divmod(k, w)
        for nk, ok in ((k - w, r > 0), (k + w, r < h - 1), (k - 1, c > 0), (k + 1, c < w - 1)):
            if ok and flat[nk] and not seen[nk]:
                seen[nk] = True
                queue.append(nk)
    missing = np.flatnonzero(flat & ~seen)
    return divmod(int(missing[0]), w) if missing.size else (-1, -1)


@dataclass(frozen=True, eq=False, repr=False)
class GridMap:
    """An immutable grid map: nodes, their dirt probabilities P_v and the charging base.

    Attributes:
        name: Short map name (``"a"`` .. ``"d"`` for the paper maps).
        rows: The ASCII layout, one string per row (see :mod:`ccpp_env.maps.legend`).
        p_grid: (H, W) float64 P_v of every node, 0.0 on walls (read-only).
        floor: (H, W) bool, True where a node (floor or base) exists (read-only).
        base: (row, col) of the charging base (the first, row-major, of several).
        d_req: Requirement D_req for 20 agents (paper Table 2), or None.
        description: Free text.
    """

    name: str
    rows: tuple[str, ...]
    p_grid: npt.NDArray[np.float64]
    floor: npt.NDArray[np.bool_]
    base: tuple[int, int]
    d_req: float | None
    description: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name or not isinstance(self.description, str):
            raise ValueError(
                f"name and description must be str (name non-empty), got {self.name!r}"
            )
        rows = tuple(self.rows)
        if not all(isinstance(r, str) for r in rows):
            raise ValueError(f"rows must be a tuple of str, got {self.rows!r}")
        base_rc = _check_rows(rows)
        base = tuple(int(v) for v in self.base) if isinstance(self.base, Iterable) else ()
        if base != base_rc:
            raise ValueError(
                f"base must be (row, col) of the {BASE!r} cell {base_rc}, got {self.base!r}"
            )
        shape = (len(rows), len(rows[0]))
        p_grid = _readonly(self.p_grid, np.float64)
        floor = _readonly(self.floor, np.bool_)
        for field, arr in (("p_grid", p_grid), ("floor", floor)):
            if arr.shape != shape:
                raise ValueError(f"{field} must have shape {shape} (of rows), got {arr.shape}")
        expected = np.array([[c != WALL for c in row] for row in rows], dtype=bool).reshape(shape)
        if not np.array_equal(floor, expected):
            i, j = np.argwhere(floor != expected)[0]
            raise ValueError(
                f"floor must be True exactly on non-{WALL!r} cells of rows; it differs at "
                f"row {i + 1}, column {j + 1} (1-based)"
            )
        if not np.all((p_grid >= 0) & (p_grid <= 1)) or np.any(p_grid[~floor] != 0.0):
            raise ValueError("p_grid must hold finite probabilities in [0, 1], 0.0 on walls")
        n_nodes = int(floor.sum())
        if n_nodes < 2:
            raise ValueError(f"the map has {n_nodes} node(s); at least 2 are required")
        i, j = _first_unreachable(floor, base_rc)
        if i >= 0:
            raise ValueError(
                f"node at row {i + 1}, column {j + 1} (1-based) is not reachable from the "
                f"base at row {base_rc[0] + 1}, column {base_rc[1] + 1} by 4-neighbour moves"
            )
        object.__setattr__(self, "rows", rows)
        object.__setattr__(self, "base", base_rc)
        object.__setattr__(self, "p_grid", p_grid)
        object.__setattr__(self, "floor", floor)
        object.__setattr__(self, "d_req", _check_d_req(self.d_req))

    def _key(self) -> tuple[Any, ...]:
        return (self.name, self.rows, self.base, self.d_req, self.description)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, GridMap):
            return NotImplemented
        return self._key() == other._key() and np.array_equal(self.p_grid, other.p_grid)

    def __hash__(self) -> int:
        return hash(self._key())

    def __repr__(self) -> str:
        return (
            f"GridMap(name={self.name!r}, {self.height}x{self.width}, n_nodes={self.n_nodes}, "
            f"base={self.base}, d_req={self.d_req})"
        )

    @property
    def height(self) -> int:
        """Number of rows H."""
        return len(self.rows)

    @property
    def width(self) -> int:
        """Number of columns W."""
        return len(self.rows[0])

    @cached_property
    def n_nodes(self) -> int:
        """Number of nodes m (floor and base cells)."""
        return int(self.floor.sum())

    @cached_property
    def node_rc(self) -> npt.NDArray[np.int64]:
        """(m, 2) int64 (row, col) of each node, in row-major node order."""
        return _readonly(np.argwhere(self.floor), np.int64)

    @cached_property
    def p(self) -> npt.NDArray[np.float64]:
        """(m,) float64 P_v in node order."""
        return _readonly(self.p_grid[self.floor], np.float64)

    @cached_property
    def node_index(self) -> npt.NDArray[np.int64]:
        """(H, W) int64 node index of each cell, -1 on walls."""
        idx = np.full(self.floor.shape, -1, dtype=np.int64)
        idx[self.floor] = np.arange(self.n_nodes, dtype=np.int64)
        return _readonly(idx, np.int64)

    @property
    def bases(self) -> tuple[tuple[int, int], ...]:
        """(row, col) of every charging base, row-major; ``base`` is the first."""
        return _base_cells(self.rows)

    @property
    def base_node(self) -> int:
        """Index of the base in node order."""
        return int(self.node_index[self.base])

    @property
    def base_p(self) -> float:
        """P_v of the base node."""
        return float(self.p_grid[self.base])

    @property
    def has_walls(self) -> bool:
        """True if any cell of the rectangle is a wall."""
        return self.n_nodes < self.height * self.width

    @cached_property
    def coords(self) -> npt.NDArray[np.int64]:
        """(m, 2) int64 paper coordinates (x, y): x = col - base_col, y = base_row - row."""
        rc = self.node_rc
        xy = np.stack([rc[:, 1] - self.base[1], self.base[0] - rc[:, 0]], axis=1)
        return _readonly(xy, np.int64)

    def to_ascii(self) -> str:
        """Return the grid alone, rows joined by newlines (no header, no trailing newline)."""
        return "\n".join(self.rows)


def _parse_header(lines: list[str]) -> dict[str, str]:
    header: dict[str, str] = {}
    for n, line in enumerate(lines, start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        key, sep, value = stripped.partition(":")
        key = key.strip()
        if not sep or key not in HEADER_KEYS:
            raise ValueError(
                f"header line {n} {line!r} must be 'key: value' with key in {HEADER_KEYS}"
            )
        if key in header:
            raise ValueError(f"header line {n}: duplicate key {key!r}")
        header[key] = value.strip()
    return header


def _parse_float(key: str, value: str) -> float:
    try:
        return float(value)
    except ValueError:
        raise ValueError(f"header {key} must be a number, got {value!r}") from None


def _parse_legend(value: str) -> dict[str, float]:
    out: dict[str, float] = {}
    for token in value.split():
        if len(token) < 3 or token[1] != "=":
            raise ValueError(f"header legend item {token!r} must look like 'x=0.02'")
        out[token[0]] = _parse_float(f"legend[{token[0]!r}]", token[2:])
    return out


def parse_map(
    text: str,
    *,
    name: str | None = None,
    legend: Mapping[str, float] | None = None,
    d_req: float | None = None,
    base_p: float | None = None,
) -> GridMap:
    """Parse a bare ASCII grid or a map data file (see the module docstring) into a map.

    Args:
        text: The grid, optionally preceded by a header and a ``---`` line.
        name: Map name; default the header's ``name``, else ``"custom"``.
        legend: Extra or overriding dirt symbols (symbol -> P_v), applied over the header's
            ``legend`` and :data:`~ccpp_env.maps.legend.LEGEND`.
        d_req: Requirement D_req; default the header's ``d_req``, else None.
        base_p: P_v of the base; default the header's ``base_p``, else 1e-6.

    Returns:
        The validated :class:`GridMap`.

    Raises:
        ValueError: On any malformed input; positions are given as 1-based row and column.
        TypeError: For a ``text`` that is not a str, or a ``legend`` that is not a mapping.
    """
    if not isinstance(text, str):
        raise TypeError(f"text={text!r} is not valid; give the ASCII map as a str")
    if legend is not None and not isinstance(legend, Mapping):
        raise TypeError(
            f"legend={legend!r} is not valid; give a mapping of symbol -> P_v, e.g. {{'x': 0.02}}"
        )
    # Rows end at a line feed (or CR LF) only: a form feed, a vertical tab or U+2028 inside a
    # row is an unknown symbol, not a row break as str.splitlines() would make it.
    lines = text.replace("\r\n", "\n").split("\n")
    header: dict[str, str] = {}
    if SEPARATOR in (line.rstrip() for line in lines):
        cut = [line.rstrip() for line in lines].index(SEPARATOR)
        header, lines = _parse_header(lines[:cut]), lines[cut + 1 :]
    grid = [line.rstrip() for line in lines]
    while grid and not grid[0]:
        grid.pop(0)
    while grid and not grid[-1]:
        grid.pop()
    rows = tuple(grid)
    base_rc = _check_rows(rows)
    symbols = merge_legend({**_parse_legend(header.get("legend", "")), **(legend or {})})
    for i, row in enumerate(rows):
        for j, c in enumerate(row):
            if c not in symbols:
                raise ValueError(
                    f"unknown symbol {c!r} at row {i + 1}, column {j + 1} (1-based); "
                    f"allowed symbols: {' '.join(repr(s) for s in symbols)}"
                )
    if base_p is None:
        base_p = _parse_float("base_p", header["base_p"]) if "base_p" in header else None
    bp = DEFAULT_BASE_P if base_p is None else check_probability(base_p, "base_p")
    if d_req is None and header.get("d_req", "none").lower() != "none":
        d_req = _parse_float("d_req", header["d_req"])
    p_grid = np.array(
        [[bp if c == BASE else (symbols[c] or 0.0) for c in row] for row in rows], dtype=float
    )
    return GridMap(
        name=name if name is not None else header.get("name", "custom"),
        rows=rows,
        p_grid=p_grid,
        floor=np.array([[c != WALL for c in row] for row in rows], dtype=bool),
        base=base_rc,
        d_req=_check_d_req(d_req),
        description=header.get("description", ""),
    )
