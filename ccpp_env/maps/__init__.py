"""Maps: grid graphs of nodes with dirt probabilities P_v and one charging base.

* :class:`GridMap`, the immutable map, and :func:`parse_map`, which reads an ASCII grid or a
  data file (format in :mod:`ccpp_env.maps.grid_map`, symbols in :data:`LEGEND`).
* :func:`get_map` returns the paper maps :data:`MAP_NAMES` (Fig. 2 (a)-(d)), packaged as data
  files, or variants built from named layout options (:func:`layout_options`,
  :mod:`ccpp_env.maps.layouts`).
* :class:`MapSpec` is a map as data (a paper map by name, or a map's text), the one
  description that tasks, sweeps and the store share; :func:`map_spec` reads the map's
  keyword arguments of ``run_trial`` and the env (:data:`MAP_ARGUMENTS`) into one, and
  :func:`resolve_map` turns them into a GridMap.

``python -m ccpp_env.maps`` regenerates the data files from the layout generators.
"""

from __future__ import annotations

from ccpp_env.maps.grid_map import GridMap, parse_map
from ccpp_env.maps.layouts import (
    D_REQ,
    LAYOUTS,
    MAP_NAMES,
    blocks_layout,
    data_file_text,
    format_data_file,
    generate_layout,
    get_map,
    layout_options,
    uniform_layout,
    wall_and_blocks_layout,
    wall_layout,
)
from ccpp_env.maps.legend import DEFAULT_BASE_P, LEGEND, merge_legend
from ccpp_env.maps.spec import (
    MAP_ARGUMENTS,
    MapSpec,
    map_spec,
    resolve_map,
    resolve_requirement,
)

__all__ = [
    "D_REQ",
    "DEFAULT_BASE_P",
    "LAYOUTS",
    "LEGEND",
    "MAP_ARGUMENTS",
    "MAP_NAMES",
    "GridMap",
    "MapSpec",
    "blocks_layout",
    "data_file_text",
    "format_data_file",
    "generate_layout",
    "get_map",
    "layout_options",
    "map_spec",
    "merge_legend",
    "parse_map",
    "resolve_map",
    "resolve_requirement",
    "uniform_layout",
    "wall_and_blocks_layout",
    "wall_layout",
]
