"""Which map a caller means: a paper map by name, a ``GridMap``, or an ASCII map."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ccpp_env.maps.grid_map import GridMap, parse_map
from ccpp_env.maps.layouts import get_map


def resolve_map(
    map_name: str | GridMap | None = None,
    map_str: str | None = None,
    map_options: Mapping[str, Any] | None = None,
    legend: Mapping[str, float] | None = None,
) -> GridMap:
    """The map to play.

    The ASCII ``map_str`` (read with ``legend``) if given, else ``map_name``: a paper map name
    (``a``..``d``, built with ``map_options``) or a GridMap; neither: map ``b``.

    Raises:
        ValueError: for both a ``map_name`` and a ``map_str``, or options of another kind of map.
        TypeError: for a ``map_str`` that is not a str, or ``map_options`` not a mapping of
            option names.
    """
    if map_options is not None and (
        not isinstance(map_options, Mapping) or not all(isinstance(k, str) for k in map_options)
    ):
        raise TypeError(
            f"map_options={map_options!r} is not valid; give a dict of layout options by "
            "name, e.g. {'share': 0.5}"
        )
    if map_str is not None:
        if not isinstance(map_str, str):
            raise TypeError(
                f"map_str={map_str!r} is not valid; give the ASCII map as a str "
                "(decode bytes first)"
            )
        if map_name is not None:
            raise ValueError(f"map_name={map_name!r} and map_str were both given; give one of them")
        if map_options:
            raise ValueError("map_options apply to the paper maps, not to map_str")
        return parse_map(map_str, legend=legend)
    if legend is not None:
        raise ValueError("legend applies to map_str, not to a paper map")
    if isinstance(map_name, GridMap):
        if map_options:
            raise ValueError("map_options apply to the paper maps, not to a GridMap")
        return map_name
    return get_map("b" if map_name is None else map_name, **dict(map_options or {}))


def resolve_requirement(d_req: float | None, grid_map: GridMap) -> float | None:
    """The D_req of a run on ``grid_map``: ``d_req`` if given, else the map's (None: none).

    The one place that decides it: ``run_trial``, the env, the bounds and the task table all
    ask here.
    """
    return d_req if d_req is not None else grid_map.d_req
