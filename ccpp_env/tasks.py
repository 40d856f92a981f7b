"""Named, versioned tasks: one configuration of the problem under a name like ``tiny-v0``.

A :class:`Task` fixes the map, the fleet, the model's and the env's options; the controller
(strategy and regime, or a learned policy) is what is scored on it. A task is an env
(``parallel_env(task="tiny-v0", **overrides)``, ``env``, ``raw_env``, and
``pettingzoo.make("parallel", "ccpp/tiny-v0")`` where PettingZoo has registries), a trial
(``run_task``: ``run_trial`` with the task's arguments), a grid of ``ccpp sweep --task`` and
a column of ``ccpp evaluate --task``; ``ccpp tasks`` lists them.

A task's version changes whenever anything in it that changes results changes; a new version
is a new task, and the old one stays. ``docs/tasks.md`` has the tasks, the paper's agents'
scores on each and how to add one: one :func:`register_task`.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import re
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from types import MappingProxyType
from typing import Any

import numpy as np

from ccpp_env.checks import check_int
from ccpp_env.config import MODEL_OPTIONS, ModelConfig
from ccpp_env.envs.config import ENV_FIELDS, EnvConfig
from ccpp_env.maps import MAP_ARGUMENTS, GridMap, MapSpec
from ccpp_env.runs import MEASURE_KEYWORDS, RunSpec
from ccpp_env.trial import TrialResult

#: A task's id: its name, ``-v`` and its version (Gymnasium's spelling).
TASK_ID = re.compile(r"^(?P<name>[A-Za-z][A-Za-z0-9_.]*(?:-[A-Za-z0-9_.]+)*?)-v(?P<version>\d+)$")
#: Model options a task does not take among ``model_options``: the controller (strategy,
#: regime and what its Return does) is what is scored on a task, ``n_agents`` and ``d_req``
#: are fields of their own, and the env's ``start`` sets the batteries.
NOT_MODEL_OPTIONS = ("strategy", "regime", "return_mode", "n_agents", "d_req", "initial_battery")
#: Where a task is registered in PettingZoo: ``ccpp/<id>``.
NAMESPACE = "ccpp"


def _frozen(name: str, value: Mapping[str, Any] | None) -> Mapping[str, Any]:
    value = {} if value is None else value
    if not isinstance(value, Mapping):
        raise TypeError(f"{name}={value!r} is not valid; give a dict")
    return MappingProxyType(dict(sorted(value.items())))


@dataclass(frozen=True)
class Task:
    """One named, versioned configuration: map, fleet, model options and env options.

    ``map`` is a :class:`~ccpp_env.maps.MapSpec` (a paper map with layout options, or an
    ASCII map or map data file with its legend) or a paper map's name. ``model_options`` are
    ``ModelConfig`` fields
    (they reach ``run_trial`` and the env), ``env_options`` are ``EnvConfig`` fields (the env
    only). Every value is validated on construction: a bad one raises the error of the
    config that owns it, naming the field.
    """

    name: str
    """The name without its version, e.g. ``tiny``."""
    version: int
    """The version: ``tiny-v0`` is version 0 of ``tiny``."""
    description: str
    """One line: what the task is for."""
    map: MapSpec
    """The map: a ``MapSpec``, or the name of a paper map (``a``..``d``)."""
    n_agents: int = 20
    """Robots."""
    d_req: float | None = None
    """D_req; None takes the map's own (a task needs one of them)."""
    model_options: Mapping[str, Any] = field(default_factory=dict)
    """Other ``ModelConfig`` fields (``b_max``, ``n_range``, ...)."""
    env_options: Mapping[str, Any] = field(default_factory=dict)
    """``EnvConfig`` fields (``max_cycles``, ``reward``, ...)."""

    def __post_init__(self) -> None:
        for name in ("model_options", "env_options"):
            object.__setattr__(self, name, _frozen(name, getattr(self, name)))
        if not isinstance(self.name, str) or TASK_ID.match(f"{self.name}-v0") is None:
            raise ValueError(
                f"name={self.name!r} is not valid; give letters, digits, '_', '.' and '-' "
                "starting with a letter, without the version (e.g. 'tiny')"
            )
        if TASK_ID.match(self.name):
            raise ValueError(f"name={self.name!r} is not valid; give the version as version=")
        check_int("version", self.version, 0)
        if not isinstance(self.description, str) or not self.description.strip():
            raise ValueError(f"description={self.description!r} is not valid; give one line")
        object.__setattr__(self, "map", MapSpec.of(self.map))
        wrong = sorted(set(self.model_options) & set(NOT_MODEL_OPTIONS))
        if wrong:
            raise ValueError(
                f"model_options {', '.join(wrong)} are not valid in a task: strategy, regime and "
                "return_mode are what is scored on it, n_agents and d_req are fields of the "
                "task, and the env's start (env_options) sets the batteries"
            )
        unknown = sorted(set(self.model_options) - set(MODEL_OPTIONS))
        if unknown:
            raise TypeError(f"unknown model option(s) {', '.join(unknown)}")
        unknown = sorted(set(self.env_options) - set(ENV_FIELDS))
        if unknown:
            raise TypeError(
                f"unknown env option(s) {', '.join(unknown)}; valid: {', '.join(ENV_FIELDS)}"
            )
        ModelConfig.from_options(**self.model_arguments())
        EnvConfig(**self.env_options)
        packaged = self.map.text is None and not self.map.options  # no need to load it
        if self.d_req is None and not packaged and self.grid_map().d_req is None:
            raise ValueError(f"map {self.grid_map().name!r} has no D_req; give the task a d_req")

    def __hash__(self) -> int:
        return hash(self.id)

    @property
    def id(self) -> str:
        """``<name>-v<version>``: what ``get_task`` and ``parallel_env(task=...)`` take."""
        return f"{self.name}-v{self.version}"

    @property
    def map_label(self) -> str:
        """The map's name: the paper map's letter, or the label of the map's text."""
        return self.map.label

    def grid_map(self) -> GridMap:
        """The task's map."""
        return self.map.grid_map()

    def map_arguments(self) -> dict[str, Any]:
        """The map's keyword arguments of ``run_trial`` and ``parallel_env``."""
        return self.map.arguments()

    def model_arguments(self) -> dict[str, Any]:
        """``n_agents``, ``d_req`` (if the task sets it) and the model options."""
        d_req = {} if self.d_req is None else {"d_req": self.d_req}
        return {"n_agents": self.n_agents, **d_req, **self.model_options}

    def run_spec(
        self, strategy: str = "amtds-esc", regime: str = "usual", ticks: int = 500_000,
        seed: int = 0, **overrides: Any,
    ) -> RunSpec:  # fmt: skip
        """The run of ``strategy`` and ``regime`` on the task (no env options).

        ``overrides`` are ``n_agents`` and model options; they win over the task's.

        Raises:
            ValueError: for a map argument among ``overrides`` (the task sets the map).
        """
        self._check_overrides(overrides)
        options = {**self.model_arguments(), **overrides}
        n_agents = options.pop("n_agents")
        return RunSpec(self.map, strategy, regime, seed, n_agents, ticks,
                       tuple(options.items()))  # fmt: skip

    def env_kwargs(self, **overrides: Any) -> dict[str, Any]:
        """Keyword arguments of ``parallel_env``; ``overrides`` win.

        An ``env_config`` among the overrides stands for every env field, so it replaces the
        task's env options.

        Raises:
            ValueError: for a map argument among ``overrides`` (the task sets the map).
        """
        self._check_overrides(overrides)
        env = {} if "env_config" in overrides else dict(self.env_options)
        return {**self.map_arguments(), **self.model_arguments(), **env, **overrides}

    def _check_overrides(self, overrides: Mapping[str, Any]) -> None:
        for name in MAP_ARGUMENTS:
            if name in overrides:
                raise ValueError(
                    f"task={self.id!r} and {name}={overrides[name]!r} were both given; the task "
                    f"sets the map ({self.map_label}): give the task or {name}, not both"
                )

    def as_dict(self) -> dict[str, Any]:
        """Every field as plain values (what identifies the task in scores)."""
        return {
            "name": self.name, "version": self.version, "description": self.description,
            **self.map_arguments(), "n_agents": self.n_agents, "d_req": self.d_req,
            "model_options": dict(self.model_options), "env_options": dict(self.env_options),
        }  # fmt: skip

    def fingerprint(self) -> str:
        """SHA-256 (16 hex digits) of what the task runs, and of the map it resolves to.

        Every field but the name, version and description enters. A paper task names its map,
        so the map's nodes, P_v, base and D_req are hashed too: a changed data file changes
        the fingerprint (and must change the version).
        """
        grid = self.grid_map()
        what = {k: v for k, v in self.as_dict().items() if k not in ("name", "version",
                                                                     "description")}  # fmt: skip
        digest = hashlib.sha256(json.dumps(what, sort_keys=True).encode())
        digest.update(np.ascontiguousarray(grid.p_grid, dtype="<f8").tobytes())
        digest.update(np.ascontiguousarray(grid.floor, dtype=bool).tobytes())
        digest.update(json.dumps([[int(v) for v in grid.base], grid.d_req]).encode())
        return digest.hexdigest()[:16]


_TASKS: dict[str, Task] = {}


def register_task(task: Task, *, replace: bool = False) -> Task:
    """Add ``task`` to the registry (and to PettingZoo's as ``ccpp/<id>``); returns it.

    Raises:
        ValueError: if its id is registered already (a changed task is a new version),
            unless ``replace``.
    """
    if not isinstance(task, Task):
        raise TypeError(f"task={task!r} is not valid; give a ccpp_env.tasks.Task")
    if task.id in _TASKS and not replace:
        raise ValueError(
            f"task={task.id!r} is registered already; a changed task is a new version "
            f"({task.name}-v{max(versions(task.name)) + 1})"
        )
    _TASKS[task.id] = task
    if _IN_PETTINGZOO:
        _register_in_pettingzoo(task)
    return task


#: Whether the tasks are in PettingZoo's registries: ``import ccpp_env`` puts them there when
#: PettingZoo is imported (``register_in_pettingzoo``); a task registered later goes at once.
_IN_PETTINGZOO = False


def register_in_pettingzoo() -> None:
    """Put every task, and every task registered from now on, in PettingZoo's registries."""
    global _IN_PETTINGZOO
    _IN_PETTINGZOO = True
    for task in _TASKS.values():
        _register_in_pettingzoo(task)


def _register_in_pettingzoo(task: Task) -> None:
    """``ccpp/<id>`` in PettingZoo's parallel and AEC registries (PettingZoo >= 1.27)."""
    import pettingzoo

    register = getattr(pettingzoo, "register", None)
    if register is None:  # PettingZoo 1.24-1.26: parallel_env(task=...) / env(task=...)
        return
    with warnings.catch_warnings():  # replace=True re-registers on purpose
        warnings.simplefilter("ignore")
        for kind, entry in (("parallel", "parallel_env"), ("aec", "env")):
            register(kind, f"{NAMESPACE}/{task.id}", entry_point=f"ccpp_env.ccpp_v0:{entry}",
                     kwargs={"task": task.id})  # fmt: skip


def task_names() -> tuple[str, ...]:
    """The ids of the registered tasks, in the order they were registered."""
    return tuple(_TASKS)


def versions(name: str) -> list[int]:
    """The registered versions of the task named ``name`` (without version), ascending."""
    return sorted(task.version for task in _TASKS.values() if task.name == name)


def get_task(task: str | Task) -> Task:
    """The registered task ``task`` (an id such as ``tiny-v0``; a Task is returned as is).

    Raises:
        ValueError: naming ``task``, for an unknown id (with the known tasks), an unknown
            version (with the versions there are) or a name without a version.
    """
    if isinstance(task, Task):
        return task
    if not isinstance(task, str):
        raise ValueError(f"task={task!r} is not valid; give a task id such as 'tiny-v0'")
    if task in _TASKS:
        return _TASKS[task]
    match = TASK_ID.match(task)
    name = match.group("name") if match else task
    known = versions(name)
    if known:
        listed = ", ".join(f"{name}-v{v}" for v in known)
        what = "has no version" if match is None else "is not a registered version"
        raise ValueError(f"task={task!r} is not valid; it {what}: {name} has {listed}")
    close = difflib.get_close_matches(task, list(_TASKS), n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise ValueError(
        f"task={task!r} is not valid{hint}; known tasks: {', '.join(_TASKS)} (ccpp tasks lists "
        "them)"
    )


def run_task(
    name: str | Task, strategy: str = "amtds-esc", regime: str = "usual",
    ticks: int = 500_000, seed: int = 0, **overrides: Any,
) -> TrialResult:  # fmt: skip
    """``run_trial`` on the task: its map, fleet and model options, ``overrides`` winning.

    ``overrides`` are ``run_trial``'s keywords: what is measured (``warmup=``,
    ``MEASURE_KEYWORDS``), ``n_agents`` or a model option; the task's env options do not
    apply to a trial.
    """
    measure = {k: overrides.pop(k) for k in MEASURE_KEYWORDS if k in overrides}
    return get_task(name).run_spec(strategy, regime, ticks, seed, **overrides).run(**measure)


#: The small task's map, ``maps/data/tiny.txt`` (``get_map`` loads the paper's maps only, so
#: the task reads it as a map's text, ``TINY``): a 9 x 15 room with walls inside, two hot
#: corners (x, P = 0.02) and warm patches (y, P = 0.004); D_req by the calibration rule of
#: docs/model.md (AMTDS/ESC usual gives D of about 0.8 D_req: 7.42 over seeds 3-7, after a
#: burn-in).
TINY_MAP = (resources.files("ccpp_env.maps") / "data" / "tiny.txt").read_text(encoding="utf-8")
TINY = MapSpec(text=TINY_MAP)

_PAPER = {"a": "uniform dirt on 43% of the nodes", "b": "dirt near the walls",
          "c": "wall dirt and four blocks", "d": "four independent blocks"}  # fmt: skip
for _map, _what in _PAPER.items():
    register_task(Task(f"paper-{_map}", 0, f"the paper's map ({_map}): {_what}; Tables 1-2",
                       MapSpec(_map)))  # fmt: skip
del _map, _what
# The paper's options scaled to the room: a charge holds 100 moves (b_max 300), so the Return
# check comes every 20 moving ticks; the estimate samples 20 of the 79 nodes (n_range);
# episodes of 1,000 ticks. The default move recipe halves its episode's penalty within a
# minute (docs/tasks.md).
_TINY_OPTIONS = {"b_max": 300.0, "n_range": 20, "t_check": 20}
register_task(Task("tiny", 0, "a 9 x 15 walled room of 79 nodes, two hot corners: for tests, "
                   "tutorials and a learner in a minute", TINY, n_agents=4,
                   model_options=_TINY_OPTIONS, env_options={"max_cycles": 1000}))  # fmt: skip

# The scenarios beyond the paper (docs/scenarios.md), on map (d), where they differ most.
#: Every other robot is light: half the battery and half the cost per move (the same range).
HALF_BATTERIES = {"b_max": (2700.0, 1350.0) * 10, "b_cons": (3.0, 1.5) * 10,
                  "k_charge": (1.0, 2.0) * 10}  # fmt: skip
_SCENARIOS: dict[str, tuple[str, dict[str, Any], dict[str, Any]]] = {
    "mixed": ("every other robot has half the battery and half the cost per move", {},
              HALF_BATTERIES),
    "corners": ("four bases at the corners, robots at them round robin", {"bases": "corners"},
                {}),
    "blocks": ("four bases at the block centres, robots at them round robin",
               {"bases": "blocks"}, {}),
    "failures": ("robots fail at random (1e-5 a tick) and are repaired after 5,000 ticks", {},
                 {"failure_rate": 1e-5, "repair_time": 5000}),
    "unknown-p": ("the robots do not know P_v: they estimate it from the dirt they vacuum", {},
                  {"known_p": False}),
}  # fmt: skip
for _name, (_what, _layout, _options) in _SCENARIOS.items():
    _map_d = MapSpec("d", options=tuple(_layout.items()))
    register_task(Task(f"paper-d-{_name}", 0, f"map (d): {_what}", _map_d,
                       model_options=_options))  # fmt: skip
del _name, _what, _layout, _options, _map_d
# The small room with a fleet that shrinks and grows within every episode: robot 0 fails for
# good at tick 100, robot 1 is down from 150 to 350, robot 4 joins at 300.
register_task(Task("tiny-fleet", 0, "the tiny room; a robot fails, one is repaired, one joins: "
                   "an agents list that shrinks and grows", TINY, n_agents=5,
                   model_options={**_TINY_OPTIONS, "failure_schedule": ((0, 100), (1, 150, 200)),
                                  "join_schedule": ((4, 300),)},
                   env_options={"max_cycles": 1000}))  # fmt: skip
register_task(Task("tiny-unknown-p", 0, "the tiny room; the robots estimate P_v from the dirt "
                   "they vacuum", TINY, n_agents=4,
                   model_options={**_TINY_OPTIONS, "known_p": False},
                   env_options={"max_cycles": 1000}))  # fmt: skip

__all__ = [
    "Task",
    "get_task",
    "register_in_pettingzoo",
    "register_task",
    "run_task",
    "task_names",
    "versions",
]
