"""Grids of test parameters: a covering subset by default, the rest of the grid marked slow.

``pytest`` (and ``make test-fast``) run the subset; ``make test`` (CI) runs every case.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import Any

import pytest


def _pairs(case: tuple[Any, ...]) -> set[tuple[int, Any, int, Any]]:
    return {(i, case[i], j, case[j]) for i, j in itertools.combinations(range(len(case)), 2)}


def covering_subset(*axes: Sequence[Any]) -> list[tuple[Any, ...]]:
    """A subset of the grid of ``axes`` that holds every pair of values of any two axes
    (pairwise, built greedily in the grid's order) when there are three axes or more, and
    every value of each axis (each value once, the shorter axes cycled) when there are two.
    """
    grid = list(itertools.product(*axes))
    if len(axes) <= 2:
        longest = max(len(axis) for axis in axes)
        return [tuple(axis[k % len(axis)] for axis in axes) for k in range(longest)]
    uncovered = set().union(*(_pairs(case) for case in grid))
    chosen = []
    while uncovered:
        best = max(grid, key=lambda case: len(_pairs(case) & uncovered))
        chosen.append(best)
        uncovered -= _pairs(best)
    return sorted(chosen, key=grid.index)


def grid(*axes: Sequence[Any]) -> list[Any]:
    """Every case of the grid of ``axes`` for ``parametrize``; those outside
    ``covering_subset`` are marked slow."""
    subset = set(covering_subset(*axes))
    return [case if case in subset else pytest.param(*case, marks=pytest.mark.slow)
            for case in itertools.product(*axes)]  # fmt: skip
