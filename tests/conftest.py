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


@pytest.fixture(scope="session", autouse=True)
def compiled_core() -> None:
    """Compile (or load) the core once before any test, so that worker processes started by
    tests (sweeps, scripts) load the cached machine code instead of compiling it at once."""
    ccpp_env.run_trial("d", "amtds-esc", "both", ticks=200, seed=0)
