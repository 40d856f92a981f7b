"""``RunSpec``: one run of the simulation as data, shared by sweeps, tasks and the evaluation.

A run is a map (``MapSpec``), a controller (strategy and regime), a fleet, the other model
options, a seed and a length. ``RunSpec.run`` is ``run_trial`` on it; its ``key`` identifies
it in a results file (``ccpp_env.sweep``); a task makes one for each controller scored on it
(``Task.run_spec``), and the evaluation scores a scripted agent on the run of its spec.
What is measured of a run (the burn-in, the recorded checks, a progress bar) is not part of
it: ``run`` takes those.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from typing import Any

from ccpp_env.checks import check_int
from ccpp_env.config import ModelConfig
from ccpp_env.maps import MapSpec
from ccpp_env.trial import TrialResult, run_trial

#: ``run_trial``'s keywords that say what is measured of a run, not what runs.
MEASURE_KEYWORDS = ("warmup", "record_checks", "progress")


@dataclass(frozen=True)
class RunSpec:
    """One ``run_trial`` call as data: what runs, validated on construction.

    Attributes:
        map: the map (a ``MapSpec``; the name of a paper map is read as one).
        strategy: the controller: a target decision strategy or another controller's name.
        regime: behaviour regime.
        seed: seed.
        n_agents: number of agents.
        ticks: ticks.
        options: other ModelConfig fields, as sorted (name, value) pairs.

    The key is the run's whole configuration: the map's label and, when set, its text,
    layout options and legend (``MapSpec.as_dict``), the fleet, every option. A paper map
    without options is its name only, so the keys of paper-map runs are those of the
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
        object.__setattr__(self, "map", MapSpec.of(self.map))
        object.__setattr__(self, "options", tuple(sorted(dict(self.options).items())))
        ModelConfig.from_options(  # validates every value, names the bad one
            strategy=self.strategy, regime=self.regime, n_agents=self.n_agents,
            **dict(self.options),
        )  # fmt: skip
        check_int("seed", self.seed, 0)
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
        """A stable identity: the SHA-256 of the canonical JSON of the run."""
        text = json.dumps(self.as_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:32]

    def run_kwargs(self) -> dict[str, Any]:
        """The keyword arguments of ``run_trial`` (the map's spelled out)."""
        return dict(
            **self.map.arguments(), strategy=self.strategy, regime=self.regime,
            ticks=self.ticks, seed=self.seed, n_agents=self.n_agents, **dict(self.options),
        )  # fmt: skip

    def run(self, **measure: Any) -> TrialResult:
        """``run_trial`` of this run; ``measure`` are ``MEASURE_KEYWORDS`` (e.g. ``warmup``).

        Raises:
            TypeError: for another keyword (what runs is the spec's).
        """
        unknown = sorted(set(measure) - set(MEASURE_KEYWORDS))
        if unknown:
            raise TypeError(
                f"{', '.join(unknown)} is not valid here; a RunSpec holds what runs, and run() "
                f"takes what is measured: {', '.join(MEASURE_KEYWORDS)}"
            )
        return run_trial(**self.run_kwargs(), **measure)
