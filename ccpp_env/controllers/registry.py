"""The controllers, and the one dispatch that calls them (``plan_controller``).

Adding a controller adds its module's name to ``MODULES`` (``docs/architecture.md``,
"Adding a controller"). The tick loop calls ``plan_controller``, which numba resolves when
it compiles the loop: to the ``plan`` of the unit whose constants' class
``Static.controller`` holds. So each controller compiles the tick loop with its own plan
only, and a run compiles no controller it does not play.
"""

from __future__ import annotations

import dataclasses
import importlib
from typing import TYPE_CHECKING, Any

from numba.extending import overload

from ccpp_env.controllers.unit import Unit
from ccpp_env.core import jit

if TYPE_CHECKING:
    import numpy as np

    from ccpp_env.planning.episode import Episode, Static

#: The modules of ``ccpp_env.controllers`` that declare a ``UNIT``, in the order the docs
#: and the command line list them.
MODULES = (
    "scripted",
    "moves",
    "tours",
    "boustrophedon",
)
#: Every controller.
CONTROLLERS: tuple[Unit, ...] = tuple(
    importlib.import_module(f"ccpp_env.controllers.{name}").UNIT for name in MODULES
)

#: Each strategy name and its ``PlanParams.controller`` code.
STRATEGIES: dict[str, int] = {
    name: code for unit in CONTROLLERS for name, code in zip(unit.names, unit.codes, strict=True)
}
_BY_NAME = {name: unit for unit in CONTROLLERS for name in unit.names}
_BY_MODE = {unit.action_mode: unit for unit in CONTROLLERS if unit.action_mode is not None}
#: The action modes of the env, each played by one controller.
ACTION_MODES: tuple[str, ...] = tuple(_BY_MODE)
#: The unit of each constants' class (``unit_of``, the dispatch).
_BY_CONSTANTS: dict[type, Unit] = {unit.constants: unit for unit in CONTROLLERS}
if len(_BY_CONSTANTS) < len(CONTROLLERS):
    raise TypeError("two controllers declare one constants class: the dispatch needs one each")


#: The controllers' options classes (``Unit.options``), in the registry's order.
OPTION_CLASSES: tuple[type, ...] = tuple(u.options for u in CONTROLLERS if u.options is not None)
#: Each controller option (a field of a ``Unit.options``) and the unit that declares it.
OPTION_OWNERS: dict[str, Unit] = {
    field.name: unit
    for unit in CONTROLLERS if unit.options is not None
    for field in dataclasses.fields(unit.options)
}  # fmt: skip
if len(OPTION_OWNERS) < sum(len(dataclasses.fields(options)) for options in OPTION_CLASSES):
    raise TypeError("two controllers declare an option of one name: name options after them")


jit.COMPILE_SECONDS.update(
    {unit.constants: (unit.label, unit.compile_seconds) for unit in CONTROLLERS}
)


def unit_named(strategy: str) -> Unit:
    """The controller of a strategy name.

    Raises:
        ValueError: for a name no controller answers to.
    """
    if strategy not in _BY_NAME:
        raise ValueError(f"strategy={strategy!r} is not valid; choose one of {list(_BY_NAME)}")
    return _BY_NAME[strategy]


def unit_for_mode(action_mode: str) -> Unit:
    """The controller that plays the env's ``action_mode``."""
    if action_mode not in _BY_MODE:
        raise ValueError(
            f"action_mode={action_mode!r} is not valid; choose one of {list(ACTION_MODES)}"
        )
    return _BY_MODE[action_mode]


def unit_of(static: Static) -> Unit:
    """The controller whose constants ``static.controller`` holds."""
    return _BY_CONSTANTS[type(static.controller)]


def check_regime(strategy: str, regime: str) -> None:
    """Refuse a regime the strategy's controller does not run (ValueError)."""
    unit = unit_named(strategy)
    if unit.regimes is not None and regime not in unit.regimes:
        raise ValueError(
            f"regime={regime!r} is not valid with strategy={strategy!r}: {unit.regime_reason}; "
            f"use regime={unit.regimes[0]!r}"
        )


#: The dispatch's options: inlined by LLVM, and compiled as every kernel is.
INLINED: Any = {"forceinline": True, **jit.OPTIONS, **jit.UNCOUNTED}


def plan_controller(t: int, static: Static, episode: Episode, rng: np.random.Generator) -> int:
    """Plan tick t with the controller of ``static.controller`` (in Python: the same call)."""
    return unit_of(static).plan(t, static, episode, rng)


@overload(plan_controller, jit_options=INLINED)
def _plan_controller(t: int, static: Static, episode: Episode, rng: np.random.Generator) -> Any:
    """In compiled code: the body of the unit's ``plan``, chosen from the constants' type.

    The plan's own Python function is the implementation, so its code is compiled at one
    level only, inlined into the tick loop by LLVM (a wrapper that called it cost a level of
    optimising the whole planner again; numba's own inlining, ``inline="always"``, lost the
    loop's stores into ``control.gains`` after it: ``tests/test_registry.py``). numba asks
    the implementation's parameters to be the stub's, annotations included: every ``plan``
    is ``(t: int, static: Static, episode: Episode, rng: np.random.Generator)``.
    """
    return _BY_CONSTANTS[_constants_class(static)].plan.py_func  # type: ignore[attr-defined]


def _constants_class(static: Any) -> type:
    """The class of ``Static.controller`` in numba's type of a ``Static``."""
    constants: type = static.types[static.fields.index("controller")].instance_class
    return constants


def fill_masks(static: Static, episode: Episode, masks: np.ndarray) -> None:
    """Write the legal actions of the env's mode into ``masks``: its unit's ``masks``."""
    masks_of = unit_of(static).masks
    assert masks_of is not None  # the env plays action modes only
    masks_of(static, episode, masks)


@overload(fill_masks, jit_options=INLINED)
def _fill_masks(static: Static, episode: Episode, masks: np.ndarray) -> Any:
    """In compiled code: the body of the unit's ``masks``, chosen from the constants' type.

    One mode's masks per compiled env, as ``plan_controller`` chooses the plan.
    """
    masks_of = _BY_CONSTANTS[_constants_class(static)].masks
    if masks_of is None:
        return None  # numba: no implementation for a controller no action mode plays
    return masks_of.py_func  # type: ignore[attr-defined]
