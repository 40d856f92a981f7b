"""What one trial of a sweep is, and how a grid of them is spelled out."""

from __future__ import annotations

import hashlib
import itertools
import json
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from ccpp_env.checks import check_choice, check_int
from ccpp_env.config import (
    PAPER_REGIMES,
    PAPER_STRATEGIES,
    REGIMES,
    RETURN_MODES,
    STRATEGIES,
    ModelConfig,
)
from ccpp_env.controllers.registry import unit_named
from ccpp_env.maps import MAP_NAMES, MapSpec
from ccpp_env.tasks import get_task


@dataclass(frozen=True)
class TrialSpec:
    """One ``run_trial`` call of a sweep.

    Attributes:
        map: the map (a ``MapSpec``; the name of a paper map is read as one).
        strategy: target decision strategy.
        regime: behaviour regime.
        seed: seed.
        n_agents: number of agents.
        ticks: ticks.
        options: other ModelConfig fields, as sorted (name, value) pairs.

    The key is the trial's whole configuration: the map's label and, when set, its text,
    layout options and legend (``MapSpec.as_dict``), the fleet, every option. A paper map
    without options is its name only, so the keys of paper-map trials are those of the
    sweeps stored before the other map fields existed.
    """

    map: MapSpec
    strategy: str
    regime: str
    seed: int
    n_agents: int = 20
    ticks: int = 500_000
    options: tuple[tuple[str, Any], ...] = field(default=())

    def __post_init__(self) -> None:
        if isinstance(self.map, str):
            check_choice("map", self.map, MAP_NAMES)  # a text needs a MapSpec
        object.__setattr__(self, "map", MapSpec.of(self.map))
        ModelConfig.from_options(  # validates every value, names the bad one
            strategy=self.strategy, regime=self.regime, n_agents=self.n_agents,
            **dict(self.options),
        )  # fmt: skip
        check_int("ticks", self.ticks)

    @property
    def map_name(self) -> str:
        """The map's label: the paper map's letter, or the name of the map's text."""
        return self.map.label

    @property
    def return_mode(self) -> str:
        """The Return reading in force (``charge`` unless an option says ``dock``)."""
        return str(dict(self.options).get("return_mode", "charge"))

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready description (the map's fields flat, options as a mapping)."""
        data = {name: getattr(self, name) for name in ("strategy", "regime", "seed",
                                                        "n_agents", "ticks")}  # fmt: skip
        return {**self.map.as_dict(), **data, "options": dict(self.options)}

    @property
    def key(self) -> str:
        """A stable identity: the SHA-256 of the canonical JSON of the trial."""
        text = json.dumps(self.as_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:32]

    def run_kwargs(self) -> dict[str, Any]:
        """The keyword arguments of ``run_trial``."""
        return dict(
            **self.map.arguments(), strategy=self.strategy, regime=self.regime,
            ticks=self.ticks, seed=self.seed, n_agents=self.n_agents, **dict(self.options),
        )  # fmt: skip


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
) -> list[TrialSpec]:
    """Every combination, as trial specs (``"all"`` or comma-separated names accepted).

    ``return_modes`` multiplies only the regimes with a Return (``return``); ``both``
    always docks. ``all`` strategies are the paper's six; a strategy whose controller runs
    some regimes only (``Unit.regimes``) is paired with those only. ``seeds`` is a
    count (0..n-1) or the seeds themselves. ``options`` maps ModelConfig fields to the values
    to sweep.
    """
    return [
        TrialSpec(MapSpec(map_name), strategy, regime, seed, agents, ticks, extra)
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
) -> list[TrialSpec]:
    """``expand_grid`` over named tasks (``ccpp_env.tasks``) instead of maps.

    Each task gives its map, its fleet (unless ``n_agents`` says otherwise) and its model
    options, over which the swept ``options`` win; its env options do not apply to trials.
    A task's trial is keyed by what it runs, not by the task's name: a paper task's trials
    are those of its map (``expand_grid``) with the same options.
    """
    chosen = [get_task(name) for name in (tasks.split(",") if isinstance(tasks, str) else tasks)]
    specs = []
    for task in chosen:
        kwargs = task.model_arguments()
        agents = [kwargs.pop("n_agents")] if n_agents is None else list(n_agents)
        kwargs.pop("n_agents", None)
        for strategy, regime, count, extra, seed in _cells(
            strategies, regimes, seeds, agents, return_modes, options
        ):
            merged = tuple(sorted({**kwargs, **dict(extra)}.items()))
            specs.append(TrialSpec(task.map, strategy, regime, seed, count, ticks, merged))
    return specs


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
