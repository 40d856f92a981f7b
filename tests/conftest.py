"""Shared fixtures: tiny non-square maps built through the public parser."""

from __future__ import annotations

import pytest

import ccpp_env

#: 4 rows x 7 columns, walls inside, dirt classes with large P so short runs see dirt.
WALLED_MAP = """
#######
#xx.yy#
#.#B#x#
#y....#
#######
"""
WALLED_LEGEND = {"x": 0.2, "y": 0.05}


@pytest.fixture(scope="session")
def walled_map() -> ccpp_env.GridMap:
    return ccpp_env.parse_map(WALLED_MAP, legend=WALLED_LEGEND, d_req=2.0, name="walled")


@pytest.fixture(scope="session")
def compiled_core() -> None:
    """Compile (or load) the core before a test that starts processes (sweeps, scripts), so
    that they load the cached machine code instead of each compiling it at once. Only the
    modules that start processes ask for it: no other test pays a compile it does not use
    (``make pytest`` and ``make test-fast`` compile once before pytest starts its workers)."""
    from ccpp_env.cli.compile import warm

    warm()
