"""What a controller declares: a ``Unit``, one per module of ``ccpp_env.controllers``.

A controller is one module (or package) that ends in ``UNIT = Unit(...)``: the names it
answers to, what it checks, what it builds from the map and the config (its constants,
``Static.controller``), its state at a reset (``Episode.controller``), its planning step,
how it takes over a fleet another controller ran and, if an env's action mode plays it,
that mode's actions and masks. ``ccpp_env.controllers.registry``
lists the units; everything else (the config, the command line, the sweeps, the
evaluation, the env) learns the names from it. ``docs/architecture.md`` walks through
adding one.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from enum import IntEnum
from typing import TYPE_CHECKING, Any, NamedTuple

if TYPE_CHECKING:
    import numpy as np

    from ccpp_env.config import ModelConfig
    from ccpp_env.core.graph import Graph
    from ccpp_env.planning.episode import Episode, Static


class NoState(NamedTuple):
    """The state of a controller that keeps none beyond the shared ``Fleet``."""


def _no_check(graph: Graph, config: ModelConfig, d_req: float | None) -> None:
    """Every map and config is valid."""


def _keep(static: Static, episode: Episode) -> None:
    """The robots go on as they are."""


def _no_state(static: Static, config: ModelConfig) -> NoState:
    return NoState()


@dataclass(frozen=True)
class Unit:
    """One controller, as the registry lists it.

    Attributes:
        names: the strategy names it answers to (``ModelConfig.strategy``, ``ccpp run``,
            sweeps, the evaluation), each with its ``Controller`` code in ``codes``; none for a
            controller only the env's action mode plays.
        summary: one line for the docs and the command line's help.
        plan: a kernel ``plan(t, static, episode, rng) -> robots awaiting a choice`` that
            writes tick t's actions into ``episode.control`` (``kinds``, ``nodes``) for every
            robot it plans; called once per tick by the one tick loop (``advance``), and again
            while it returns robots awaiting a choice.
        constants: the class of its constants, a NamedTuple class of its own: the tick loop
            calls the ``plan`` of the unit whose class it finds in ``Static.controller``.
        build: ``build(graph, config, d_req) -> constants``: ``Static.controller``.
        codes: ``PlanParams.controller`` for each of ``names``.
        init: ``init(static, config) -> state``: ``Episode.controller`` at tick 0.
        check: ``check(graph, config, d_req)`` raises ValueError for what the controller
            cannot run (the config's own checks have passed).
        regimes: the regimes it runs (None: every one); ``regime_reason`` says why not others.
        needs_requirement: it plans from D_req, so a run without one is refused.
        action_mode: the env's action mode whose choices it plays (``mode_code`` is then its
            ``PlanParams.controller``); its named strategies act through it as env policies.
            None: the evaluation plays it in the simulation, from the env's start state.
        actions: with ``action_mode``, the IntEnum of the mode's actions: the env's action
            space is ``Discrete(len(actions))``, and an action out of range counts as 0.
        masks: with ``action_mode``, a kernel ``masks(static, episode, masks)`` that writes
            each robot's legal actions (1, else 0) into ``masks`` (n, len(actions)) int8;
            the env's observations and infos carry them after every step.
        every_tick: with ``action_mode``, whether every robot acts at every tick (an env
            step is one tick); else an env step plays on to the next robots awaiting a
            choice, and the others may only take action 0.
        adopt: ``adopt(static, episode)`` takes over a fleet another controller ran (a warm
            start): its state is ``init``'s, the robots are where that fleet left them.
        compile_seconds: about how long the tick loop with its plan takes to compile from an
            empty cache on 2 cores (``benchmarks/compile_time.py``), for the compile's notice.
        options: its own options: a frozen dataclass whose fields are named after the
            controller (``tours_margin``), each with a default and a docstring, validated on
            construction. They are model options like ModelConfig's fields (``run_trial``,
            the env, tasks, sweeps and ``ccpp run --tours-margin`` take them by name);
            ``ModelConfig.controller_options`` holds the values given, and
            ``config.options_of(options)`` gives them back as the dataclass.
    """

    names: tuple[str, ...]
    summary: str
    plan: Callable[..., int]
    constants: type
    build: Callable[[Graph, ModelConfig, float | None], Any]
    codes: tuple[int, ...] = ()
    init: Callable[[Static, ModelConfig], Any] = _no_state
    check: Callable[[Graph, ModelConfig, float | None], None] = _no_check
    regimes: tuple[str, ...] | None = None
    regime_reason: str = ""
    needs_requirement: bool = False
    action_mode: str | None = None
    mode_code: int = -1
    actions: type[IntEnum] | None = None
    masks: Callable[[Static, Episode, np.ndarray], None] | None = None
    every_tick: bool = False
    adopt: Callable[[Static, Episode], None] = field(default=_keep)
    compile_seconds: int = 30
    options: type | None = None

    @property
    def label(self) -> str:
        """Its names and its action mode, for messages (e.g. "the env's move mode")."""
        mode = f"the env's {self.action_mode} mode" if self.action_mode else ""
        return " and ".join(part for part in ("/".join(self.names), mode) if part)

    def __post_init__(self) -> None:
        if len(self.codes) != len(self.names):
            raise ValueError(
                f"codes={self.codes!r} is not valid for names={self.names!r}: one code per name"
            )
        played = self.action_mode is not None
        if played != (self.actions is not None) or played != (self.masks is not None):
            raise ValueError(
                f"action_mode={self.action_mode!r} with actions={self.actions!r} and "
                f"masks={self.masks!r} is not valid: an action mode declares both, and only "
                "an action mode declares them"
            )
