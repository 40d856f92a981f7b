"""How a grid of trials is spelled out, as ``RunSpec`` objects (``ccpp_env.runs``)."""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Iterator, Mapping, Sequence
from typing import Any

from ccpp_env.config import PAPER_REGIMES, PAPER_STRATEGIES, REGIMES, RETURN_MODES, STRATEGIES
from ccpp_env.controllers.registry import unit_named
from ccpp_env.maps import MAP_NAMES, MapSpec
from ccpp_env.runs import RunSpec
from ccpp_env.tasks import get_task


def _names(
    value: str | Sequence[str], allowed: Iterable[str], what: str, every: Iterable[str] = ()
) -> list[str]:
    """The names ``value`` lists; ``all`` stands for ``every`` (default: all allowed)."""
    allowed = list(allowed)
    names = value.split(",") if isinstance(value, str) else list(value)
    if names == ["all"]:
        return list(every) or allowed
    bad = [name for name in names if name not in allowed]
    if bad:
        raise ValueError(f"{what}={','.join(bad)!r} is not valid; choose from {', '.join(allowed)}")
    return names


def expand_grid(
    maps: str | Sequence[str] = "all",
    strategies: str | Sequence[str] = "all",
    regimes: str | Sequence[str] = "all",
    seeds: int | Sequence[int] = 5,
    n_agents: Sequence[int] = (20,),
    ticks: int = 500_000,
    return_modes: str | Sequence[str] = ("charge",),
    options: Mapping[str, Sequence[Any]] | None = None,
) -> list[RunSpec]:
    """Every combination, as trial specs (``"all"`` or comma-separated names accepted).

    ``return_modes`` multiplies only the regimes with a Return (``return``); ``both``
    always docks. ``all`` strategies are the paper's six; a strategy whose controller runs
    some regimes only (``Unit.regimes``) is paired with those only. ``seeds`` is a
    count (0..n-1) or the seeds themselves. ``options`` maps ModelConfig fields to the values
    to sweep.
    """
    return [
        RunSpec(MapSpec(map_name), strategy, regime, seed, agents, ticks, extra)
        for map_name in _names(maps, MAP_NAMES, "maps")
        for strategy, regime, agents, extra, seed in _cells(
            strategies, regimes, seeds, n_agents, return_modes, options
        )
    ]


def expand_tasks(
    tasks: str | Sequence[str],
    strategies: str | Sequence[str] = "all",
    regimes: str | Sequence[str] = "all",
    seeds: int | Sequence[int] = 5,
    n_agents: Sequence[int] | None = None,
    ticks: int = 500_000,
    return_modes: str | Sequence[str] = ("charge",),
    options: Mapping[str, Sequence[Any]] | None = None,
) -> list[RunSpec]:
    """``expand_grid`` over named tasks (``ccpp_env.tasks``) instead of maps.

    Each task gives its map, its fleet (unless ``n_agents`` says otherwise) and its model
    options, over which the swept ``options`` win; its env options do not apply to trials.
    A task's trial is keyed by what it runs, not by the task's name: a paper task's trials
    are those of its map (``expand_grid``) with the same options.
    """
    chosen = [get_task(name) for name in (tasks.split(",") if isinstance(tasks, str) else tasks)]
    return [
        task.run_spec(strategy, regime, ticks, seed, n_agents=count, **dict(extra))
        for task in chosen
        for strategy, regime, count, extra, seed in _cells(
            strategies,
            regimes,
            seeds,
            [task.n_agents] if n_agents is None else n_agents,
            return_modes,
            options,
        )  # fmt: skip
    ]


def _cells(
    strategies: str | Sequence[str],
    regimes: str | Sequence[str],
    seeds: int | Sequence[int],
    n_agents: Sequence[int],
    return_modes: str | Sequence[str],
    options: Mapping[str, Sequence[Any]] | None,
) -> Iterator[tuple[str, str, int, tuple[tuple[str, Any], ...], int]]:
    """(strategy, regime, agents, options, seed) of every cell of a grid, for one map."""
    seed_list = list(range(seeds)) if isinstance(seeds, int) else list(seeds)
    modes = _names(return_modes, RETURN_MODES, "return_modes")
    grid_options = dict(options or {})
    option_names = sorted(grid_options)
    for strategy, regime, agents, values, seed in itertools.product(
        _names(strategies, STRATEGIES, "strategies", PAPER_STRATEGIES),
        _names(regimes, REGIMES, "regimes", PAPER_REGIMES),  # all: the paper's
        n_agents,
        itertools.product(*(grid_options[name] for name in option_names)),
        seed_list,
    ):
        runs = unit_named(strategy).regimes  # None: every regime
        if runs is not None and regime not in runs:
            continue
        for mode in modes if regime == "return" else [None]:
            extra = dict(zip(option_names, values, strict=True))
            if mode is not None and mode != "charge":
                extra["return_mode"] = mode
            yield strategy, regime, agents, tuple(sorted(extra.items())), seed
