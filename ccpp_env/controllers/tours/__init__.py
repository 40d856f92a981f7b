"""Strategy ``tours``: the centralised planner of ``docs/controllers.md``.

Periodic walks at the visit-rate bound's rates (``routes.py``: the walks, their periods and
slots, fixed before the run), swept by crews that reliefs take over at meeting nodes
(``crews.py``: the tick). Its options are ``ToursOptions``: ``tours_margin`` and
``tours_reserve``, model options by name.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ccpp_env.checks import check_number, normalize_numbers
from ccpp_env.controllers.tours.crews import adopt_fleet, plan_crews
from ccpp_env.controllers.tours.routes import Crews, Routes, init_crews, plan_tours
from ccpp_env.controllers.unit import Unit
from ccpp_env.planning.codes import Controller

if TYPE_CHECKING:
    from ccpp_env.config import ModelConfig
    from ccpp_env.core.graph import Graph
    from ccpp_env.planning.episode import Episode, Static


@dataclass(frozen=True)
class ToursOptions:
    """The options of ``tours`` (``Unit.options``), validated on construction."""

    tours_margin: float = 0.1
    """``tours``: the walks' periods aim at a mean dirt of (1 - tours_margin) D_req."""
    tours_reserve: float = 30.0
    """``tours``: moves of battery a crew keeps beyond its trip home when a relief is sent (at
    most a tenth of a full battery's moves)."""

    def __post_init__(self) -> None:
        normalize_numbers(self)
        check_number("tours_margin", self.tours_margin, minimum=0, maximum=1)
        if self.tours_margin >= 1:
            raise ValueError(
                f"tours_margin={self.tours_margin!r} is not valid; it must be below 1 (the "
                "walks would aim at no dirt)"
            )
        check_number("tours_reserve", self.tours_reserve, minimum=0)


def check(graph: Graph, config: ModelConfig, d_req: float | None) -> None:
    """Refuse what the walks and reliefs cannot run (ValueError)."""
    if config.has_events:
        raise ValueError(
            "strategy='tours' is not valid with failures or joins: its slots and "
            "reliefs assume the fleet stays whole"
        )
    if len(graph.bases) > 1:
        raise ValueError(
            f"strategy='tours' is not valid on a map of {len(graph.bases)} bases: its "
            "walks and reliefs start from one base"
        )
    if config.heterogeneous:
        raise ValueError(
            "strategy='tours' is not valid with robots of different batteries (b_max, "
            "b_cons, k_charge given per robot): its slots assume one battery type"
        )
    if not config.known_p:
        raise ValueError(
            "strategy='tours' is not valid with known_p=False: it plans its walks from "
            "the map's P_v before the run"
        )


def build(graph: Graph, config: ModelConfig, d_req: float | None) -> Routes:
    """The routes at the bound's rates for D_req; a warning if the fleet is too small."""
    assert d_req is not None  # ``check`` refused a run without one
    battery = config.robot_batteries()[0]
    options = config.options_of(ToursOptions)
    plan = plan_tours(graph, d_req, options.tours_margin, options.tours_reserve, battery)
    if plan.robots_needed > config.n_agents:
        warnings.warn(
            f"strategy='tours' needs about {plan.robots_needed} robots to keep its "
            f"{len(plan.routes.slot_walk)} slots crewed and n_agents={config.n_agents}: "
            "slots will go uncrewed and D will exceed the plan",
            stacklevel=3,
        )
    return plan.routes


def init(static: Static, config: ModelConfig) -> Crews:
    """Tick 0: no slot crewed, every robot at the base."""
    return init_crews(static.controller.slot_walk.shape[0], config.n_agents)


def adopt(static: Static, episode: Episode) -> None:
    """A warm fleet: no slot crewed yet, robots at the base charge, the others go home."""
    adopt_fleet(episode.controller, episode.world, episode.fleet, static.graph.base)


UNIT = Unit(
    names=("tours",),
    codes=(Controller.OWN,),
    summary="the centralised planner: periodic walks at the bound's rates, crews relieved "
    "at the base",
    plan=plan_crews,
    constants=Routes,
    build=build,
    init=init,
    check=check,
    regimes=("usual",),
    regime_reason="the planner decides itself which robots rest",
    needs_requirement=True,
    adopt=adopt,
    compile_seconds=15,
    options=ToursOptions,
)
