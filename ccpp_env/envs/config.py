"""``EnvConfig``: the env's own arguments, one frozen dataclass validated on construction.

``parallel_env(**kwargs)`` reads three kinds of keyword: the map's (``MAP_ARGUMENTS``), the
env's (the fields of ``EnvConfig``) and the model's (``n_agents`` and every ``ModelConfig``
field); ``split_env_arguments`` sorts them and names any other keyword in a ``TypeError``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from ccpp_env.checks import (
    MAX_INTEGER,
    check_bool,
    check_choice,
    check_int,
    check_number,
    normalize_numbers,
)
from ccpp_env.config import MODEL_OPTIONS, PAPER_STRATEGIES
from ccpp_env.controllers.registry import ACTION_MODES, unit_for_mode
from ccpp_env.maps.spec import MAP_ARGUMENTS

RENDER_MODES = ("human", "rgb_array", "ansi")
REWARDS = ("paper", "dirt", "dirt_energy", "constrained")
STARTS = ("paper", "staggered", "warm")
#: The longest episode in ticks: the compiled core counts ticks in 64-bit integers.
MAX_TICKS = MAX_INTEGER


@dataclass(frozen=True)
class EnvConfig:
    """What the PettingZoo env adds to the model: control, episode length, observations, rewards.

    Every value is validated on construction; a bad one raises ``ValueError`` naming the
    field (a non-boolean flag, ``TypeError``).
    """

    action_mode: str = "move"
    """``move`` (one action per robot and tick) or ``strategy`` (the paper's decisions)."""
    max_cycles: int = 10_000
    """Env steps per episode."""
    max_ticks: int | None = None
    """Strategy mode: simulation ticks per episode (None: no limit but ``max_cycles``)."""
    render_mode: str | None = None
    """``human`` (prints the ANSI frame), ``rgb_array``, ``ansi`` or None."""
    flat_observation: bool = False
    """Observations without the action mask (the ``Box`` alone)."""
    reward: str = "paper"
    """``paper``, ``dirt``, ``dirt_energy`` or ``constrained`` (see the env's Rewards)."""
    energy_weight: float = 0.01
    """Price of one unit of energy in the ``paper`` and ``dirt_energy`` rewards."""
    requirement_penalty: float = 1.0
    """Penalty per unit of max(0, D_t / D_req - 1) in the ``paper`` reward."""
    team_reward: bool = False
    """Every robot receives the fleet's mean reward."""
    obs_radius: int = 5
    """Radius r of the local observation window ((2r + 1)^2 cells)."""
    coarse_size: int = 8
    """Side c of the coarse EL map of the whole floor (c^2 blocks)."""
    sequential_decisions: bool = False
    """Strategy mode: one deciding robot per step, in the scripted agents' order."""
    start: str = "paper"
    """Where episodes start: ``paper`` (tick 0, every robot full at the base, a clean floor),
    ``staggered`` (tick 0 with b^i(0) = B_max (n - i) / n) or ``warm`` (the state the
    scripted fleet ``warm_fleet`` reaches after ``warm_ticks`` from the paper's start)."""
    warm_fleet: str = "amtds-esc"
    """``start="warm"``: the strategy of the scripted fleet (usual regime) that warms up."""
    warm_ticks: int = 50_000
    """``start="warm"``: ticks of the warm-up (the package's burn-in of 500,000 ticks)."""
    info_windows: bool = False
    """Add ``infos[agent]["windows"]``, every (D, C) closed during the step: a list whose length
    changes, so off by default (clients that stack infos need fixed shapes)."""

    def __post_init__(self) -> None:
        normalize_numbers(self)
        check_choice("action_mode", self.action_mode, ACTION_MODES)
        check_choice("reward", self.reward, REWARDS)
        check_choice("render_mode", self.render_mode, RENDER_MODES, none_ok=True)
        check_choice("start", self.start, STARTS)
        check_choice("warm_fleet", self.warm_fleet, PAPER_STRATEGIES)
        for name in ("max_cycles", "warm_ticks"):  # move mode: max_cycles ticks
            check_int(name, getattr(self, name), maximum=MAX_TICKS)
        # (2 r + 1)^2 cells per robot and step: r = 100 is 40,401 floats a robot
        check_int("obs_radius", self.obs_radius, maximum=100)
        check_int("coarse_size", self.coarse_size, maximum=256)
        check_int("max_ticks", self.max_ticks, none_ok=True, maximum=MAX_TICKS)
        if self.max_ticks is not None and self.moves:
            raise ValueError("max_ticks applies to action_mode='strategy'; use max_cycles")
        if self.start == "warm":  # the episode's clock starts at warm_ticks
            episode = self.max_cycles if self.moves else self.max_ticks or 1
            if self.warm_ticks + episode > MAX_TICKS:
                what = "max_cycles" if self.moves else "max_ticks"
                raise ValueError(
                    f"warm_ticks={self.warm_ticks:,} is not valid with {what}="
                    f"{getattr(self, what)!r}: the episode's clock would pass {MAX_TICKS:,} "
                    f"ticks; warm_ticks + {what} must be at most that"
                )
        for name in ("energy_weight", "requirement_penalty"):
            check_number(name, getattr(self, name), minimum=0)
        for name in ("flat_observation", "sequential_decisions", "team_reward", "info_windows"):
            check_bool(name, getattr(self, name), error=TypeError)

    @property
    def moves(self) -> bool:
        """Whether robots act every tick (``action_mode="move"``: its ``Unit.every_tick``)."""
        return unit_for_mode(self.action_mode).every_tick


ENV_FIELDS = tuple(f.name for f in dataclasses.fields(EnvConfig))


def split_env_arguments(
    kwargs: dict[str, Any],
) -> tuple[EnvConfig, dict[str, Any], dict[str, Any]]:
    """(the env's config, the map's arguments, the model's options) of ``parallel_env``.

    ``env_config=EnvConfig(...)`` may stand for the env's fields (then none of them may be
    given one by one).

    Raises:
        TypeError: for an unknown keyword, or env fields beside ``env_config``.
    """
    if "initial_battery" in kwargs:
        raise ValueError(
            f"initial_battery={kwargs['initial_battery']!r} is not an env argument: the env's "
            "start sets the batteries (start='paper': all full, start='staggered')"
        )
    known = {*MAP_ARGUMENTS, *ENV_FIELDS, *MODEL_OPTIONS, "env_config"}
    unknown = sorted(set(kwargs) - known)
    if unknown:
        raise TypeError(
            f"unknown argument(s) {', '.join(unknown)}; the env takes "
            f"{', '.join((*MAP_ARGUMENTS, *ENV_FIELDS))}, env_config and any ModelConfig field"
        )
    own = {k: v for k, v in kwargs.items() if k in ENV_FIELDS}
    config = kwargs.get("env_config")
    if config is not None:
        if not isinstance(config, EnvConfig):
            raise TypeError(f"env_config={config!r} is not valid; give an EnvConfig")
        if own:
            raise TypeError(f"give {', '.join(sorted(own))} in env_config, not beside it")
    else:
        config = EnvConfig(**own)
    maps = {k: v for k, v in kwargs.items() if k in MAP_ARGUMENTS}
    model = {"n_agents": 20, **{k: v for k, v in kwargs.items() if k in MODEL_OPTIONS}}
    return config, maps, model
