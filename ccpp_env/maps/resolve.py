"""Which map a caller means: a paper map by name, a ``GridMap``, or an ASCII map."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ccpp_env.maps.grid_map import GridMap, parse_map
from ccpp_env.maps.layouts import get_map


def resolve_map(
    map_name: str | GridMap | None = "b",
    map_str: str | None = None,
    map_options: Mapping[str, Any] | None = None,
    legend: Mapping[str, float] | None = None,
) -> GridMap:
    """The map to play.

    The ASCII ``map_str`` (read with ``legend``) if given, else ``map_name``: a paper map name
    (``a``..``d``, built with ``map_options``) or a GridMap.
    """
    if map_str is not None:
        if map_options:
            raise ValueError("map_options apply to the paper maps, not to map_str")
        return parse_map(map_str, legend=legend)
    if legend is not None:
        raise ValueError("legend applies to map_str, not to a paper map")
    if isinstance(map_name, GridMap):
        if map_options:
            raise ValueError("map_options apply to the paper maps, not to a GridMap")
        return map_name
    if map_name is None:
        raise ValueError("map_name=None: give a map name (a, b, c, d), a GridMap or map_str")
    return get_map(map_name, **dict(map_options or {}))
