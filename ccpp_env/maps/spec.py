"""Which map a run plays, as data: :class:`MapSpec`, and the keyword arguments that spell it.

``run_trial``, ``parallel_env`` and the bounds take a map as four keyword arguments
(``MAP_ARGUMENTS``): ``map_name`` (a paper map, or a ``GridMap`` or ``MapSpec``),
``map_str`` (an ASCII map), ``map_options`` (layout options of the paper map) and ``legend``
(extra dirt symbols of ``map_str``). :func:`map_spec` reads them into one ``MapSpec``, the
description that a task, a sweep's trial and the store's key share; :func:`resolve_map`
turns them into the ``GridMap`` to play.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, NoReturn

from ccpp_env.checks import check_choice
from ccpp_env.maps.grid_map import GridMap, parse_map
from ccpp_env.maps.layouts import MAP_NAMES, get_map

#: The keyword arguments that say which map to play, in ``run_trial`` and ``parallel_env``.
MAP_ARGUMENTS = ("map_name", "map_str", "map_options", "legend")
#: The map of a run that names none.
DEFAULT_MAP = "b"


@dataclass(frozen=True)
class MapSpec:
    """A map as data: a paper map by name (with layout options), or the text of a map.

    Validated on construction (a bad map raises the error that reading it raises). Two specs
    of the same map are equal, and equal specs play the same map.

    Attributes:
        name: a paper map, ``a``..``d`` (default ``b``); with ``text``, that map's label
            (default: the name in its header, else ``custom``).
        text: an ASCII map or a map data file (``ccpp_env.maps.grid_map``).
        options: layout options of the paper map (``get_map``), as sorted (name, value) pairs.
        legend: extra dirt symbols of ``text``, as sorted (symbol, P_v) pairs.
    """

    name: str | None = None
    text: str | None = None
    options: tuple[tuple[str, Any], ...] = field(default=())
    legend: tuple[tuple[str, float], ...] = field(default=())

    def __post_init__(self) -> None:
        object.__setattr__(self, "options", _pairs("map_options", self.options))
        object.__setattr__(self, "legend", _pairs("legend", self.legend))
        if self.text is None:
            if self.name is None:
                object.__setattr__(self, "name", DEFAULT_MAP)
            check_choice("map_name", self.name, MAP_NAMES)
            if self.legend:
                raise ValueError("legend applies to map_str, not to a paper map")
            if self.options:
                self.grid_map()  # a bad layout option raises its error
            return
        if not isinstance(self.text, str):
            raise TypeError(
                f"map_str={self.text!r} is not valid; give the ASCII map as a str "
                "(decode bytes first)"
            )
        if self.options:
            raise ValueError("map_options apply to the paper maps, not to map_str")
        if self.name is not None and (not isinstance(self.name, str) or not self.name):
            raise ValueError(f"map_name={self.name!r} is not valid; name the map_str's map")
        grid = self.grid_map()
        if self.name is None:
            object.__setattr__(self, "name", grid.name)

    @property
    def label(self) -> str:
        """The map's name: the paper map's letter, or the label of the text."""
        assert self.name is not None  # set on construction
        return self.name

    def grid_map(self) -> GridMap:
        """The map this spec describes (built once per distinct spec)."""
        try:
            return _grid_map(self)
        except TypeError:  # an unhashable option value: build it uncached
            return _build(self)

    def arguments(self) -> dict[str, Any]:
        """The keyword arguments of ``run_trial`` and ``parallel_env`` that play this map."""
        if self.text is None:
            out: dict[str, Any] = {"map_name": self.name}
            if self.options:
                out["map_options"] = dict(self.options)
            return out
        out = {"map_str": self.text}
        if self.legend:
            out["legend"] = dict(self.legend)
        return out

    def as_dict(self) -> dict[str, Any]:
        """The map as JSON-ready fields: ``map_name`` (the label), and the others when set.

        What a sweep's trial key hashes (a paper map without options is its name only, as in
        the stores written before the other fields existed); :meth:`from_dict` reads it back.
        """
        out: dict[str, Any] = {"map_name": self.name}
        if self.text is not None:
            out["map_str"] = self.text
        if self.options:
            out["map_options"] = dict(self.options)
        if self.legend:
            out["legend"] = dict(self.legend)
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> MapSpec:
        """The spec of :meth:`as_dict`'s fields (other keys of ``data`` are ignored)."""
        return cls(
            data.get("map_name"), data.get("map_str"), tuple(data.get("map_options", {}).items()),
            tuple(data.get("legend", {}).items()),
        )  # fmt: skip

    @classmethod
    def of(cls, value: MapSpec | str) -> MapSpec:
        """``value`` as a spec: a spec itself, or the name of a paper map.

        What a ``Task`` and a ``RunSpec`` read their ``map`` with.

        Raises:
            ValueError: for a str that names no paper map (a map's text needs a MapSpec).
            TypeError: for anything else.
        """
        if isinstance(value, MapSpec):
            return value
        if not isinstance(value, str):
            raise TypeError(f"map={value!r} is not valid; give a MapSpec or a paper map's name")
        if value not in MAP_NAMES:
            raise ValueError(
                f"map={value!r} is not valid; choose one of {', '.join(MAP_NAMES)} "
                "(another map: a MapSpec)"
            )
        return cls(value)


def _pairs(name: str, value: Any) -> tuple[tuple[str, Any], ...]:
    """``value`` (a mapping or (key, value) pairs) as sorted pairs with str keys."""
    try:
        items = list(value.items()) if isinstance(value, Mapping) else [tuple(p) for p in value]
        if not all(len(item) == 2 and isinstance(item[0], str) for item in items):
            raise TypeError
    except TypeError:
        _refuse(name, value)
    return tuple(sorted(items))


def _refuse(name: str, value: Any) -> NoReturn:
    example = "{'share': 0.5}" if name == "map_options" else "{'k': 0.002}"
    raise TypeError(
        f"{name}={value!r} is not valid; give a dict of names to values, e.g. {example}"
    )


def _build(spec: MapSpec) -> GridMap:
    if spec.text is None:
        assert spec.name is not None
        return get_map(spec.name, **dict(spec.options))
    return parse_map(spec.text, legend=dict(spec.legend) or None)


_grid_map = functools.lru_cache(maxsize=64)(_build)


def map_spec(
    map_name: MapSpec | str | None = None,
    map_str: str | None = None,
    map_options: Mapping[str, Any] | None = None,
    legend: Mapping[str, float] | None = None,
) -> MapSpec:
    """The spec that the map's keyword arguments (``MAP_ARGUMENTS``) describe.

    The ASCII ``map_str`` (read with ``legend``) if given, else ``map_name``: a paper map name
    (``a``..``d``, built with ``map_options``) or a MapSpec; neither: map ``b``.

    Raises:
        ValueError: for both a ``map_name`` and a ``map_str``, options of another kind of
            map, or a bad map.
        TypeError: for a ``map_str`` that is not a str, or ``map_options`` or ``legend`` that
            are not mappings of names.
    """
    for name, value in (("map_options", map_options), ("legend", legend)):
        if value is not None and not isinstance(value, Mapping):
            _refuse(name, value)
    _one_map(map_name, map_str)
    if isinstance(map_name, MapSpec):
        if map_options or legend is not None:
            raise ValueError("map_options and legend describe a map; a MapSpec holds its own")
        return map_name
    if map_str is None and legend is not None:
        raise ValueError("legend applies to map_str, not to a paper map")
    return MapSpec(map_name, map_str, _pairs("map_options", map_options or {}),
                   _pairs("legend", legend or {}))  # fmt: skip


def _one_map(map_name: Any, map_str: str | None) -> None:
    """Refuse a ``map_name`` beside a ``map_str`` (ValueError)."""
    if map_str is not None and map_name is not None:
        raise ValueError(f"map_name={map_name!r} and map_str were both given; give one of them")


def resolve_map(
    map_name: MapSpec | GridMap | str | None = None,
    map_str: str | None = None,
    map_options: Mapping[str, Any] | None = None,
    legend: Mapping[str, float] | None = None,
) -> GridMap:
    """The map to play: a ``GridMap`` as given, else the map of :func:`map_spec`.

    Raises:
        ValueError, TypeError: as :func:`map_spec`; a GridMap takes no other map argument.
    """
    if isinstance(map_name, GridMap):
        _one_map(map_name, map_str)
        if legend is not None:
            raise ValueError("legend applies to map_str, not to a GridMap")
        if map_options:
            raise ValueError("map_options apply to the paper maps, not to a GridMap")
        return map_name
    return map_spec(map_name, map_str, map_options, legend).grid_map()


def resolve_requirement(d_req: float | None, grid_map: GridMap) -> float | None:
    """The D_req of a run on ``grid_map``: ``d_req`` if given, else the map's (None: none).

    The one place that decides it: ``run_trial``, the env, the bounds and the task table all
    ask here.
    """
    return d_req if d_req is not None else grid_map.d_req
