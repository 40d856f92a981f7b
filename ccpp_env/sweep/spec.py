"""What one trial of a sweep is, and how a grid of them is spelled out."""

from __future__ import annotations

import hashlib
import itertools
import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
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
from ccpp_env.maps import MAP_NAMES


@dataclass(frozen=True)
class TrialSpec:
    """One ``run_trial`` call of a sweep.

    Attributes:
        map_name: paper map.
        strategy: target decision strategy.
        regime: behaviour regime.
        seed: seed.
        n_agents: number of agents.
        ticks: ticks.
        options: other ModelConfig fields, as sorted (name, value) pairs.
    """

    map_name: str
    strategy: str
    regime: str
    seed: int
    n_agents: int = 20
    ticks: int = 500_000
    options: tuple[tuple[str, Any], ...] = field(default=())

    def __post_init__(self) -> None:
        ModelConfig.from_options(  # validates every value, names the bad one
            strategy=self.strategy, regime=self.regime, n_agents=self.n_agents,
            **dict(self.options),
        )  # fmt: skip
        check_choice("map_name", self.map_name, MAP_NAMES)
        check_int("ticks", self.ticks)

    @property
    def return_mode(self) -> str:
        """The Return reading in force (``charge`` unless an option says ``dock``)."""
        return str(dict(self.options).get("return_mode", "charge"))

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready description (options as a mapping)."""
        data = asdict(self)
        data["options"] = dict(self.options)
        return data

    @property
    def key(self) -> str:
        """A stable identity: the SHA-256 of the canonical JSON of the trial."""
        text = json.dumps(self.as_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:32]

    def run_kwargs(self) -> dict[str, Any]:
        """The keyword arguments of ``run_trial``."""
        return dict(
            map_name=self.map_name, strategy=self.strategy, regime=self.regime,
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
    always docks. ``all`` strategies are the paper's six; ``tours`` (the centralised planner,
    which decides its own rests) is paired with the ``usual`` regime only. ``seeds`` is a
    count (0..n-1) or the seeds themselves. ``options`` maps ModelConfig fields to the values
    to sweep.
    """
    seed_list = list(range(seeds)) if isinstance(seeds, int) else list(seeds)
    modes = _names(return_modes, RETURN_MODES, "return_modes")
    grid_options = dict(options or {})
    option_names = sorted(grid_options)
    specs = []
    for map_name, strategy, regime, agents, values, seed in itertools.product(
        _names(maps, MAP_NAMES, "maps"),
        _names(strategies, STRATEGIES, "strategies", PAPER_STRATEGIES),
        _names(regimes, REGIMES, "regimes", PAPER_REGIMES),  # all: the paper's
        n_agents,
        itertools.product(*(grid_options[name] for name in option_names)),
        seed_list,
    ):
        if strategy == "tours" and regime != "usual":
            continue
        for mode in modes if regime == "return" else [None]:
            extra = dict(zip(option_names, values, strict=True))
            if mode is not None and mode != "charge":
                extra["return_mode"] = mode
            specs.append(
                TrialSpec(
                    map_name, strategy, regime, seed, agents, ticks, tuple(sorted(extra.items()))
                )
            )
    return specs
