"""The numba cache and the compiles: what keys the cache, what compiles once, what says so."""

from __future__ import annotations

import ast
import copy
import logging
import os
import pickle
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest
from numba.core import event

import ccpp_env
from ccpp_env.controllers.registry import CONTROLLERS
from ccpp_env.controllers.registry import INLINED as REGISTRY_INLINED
from ccpp_env.controllers.tick import advance
from ccpp_env.core import jit
from ccpp_env.envs.copies import run_copies

MODULE = '''"""A module."""

X = 1  # a comment


def f(a):
    """Return a + X."""
    return a + X
'''


def test_the_cache_key_ignores_docstrings_and_comments_but_not_code():
    key = jit._code_without_docstrings
    documented = MODULE.replace('"""Return a + X."""', '"""Add X to a,\n    and return it."""')
    assert key(documented.replace("# a comment", "# another")) == key(MODULE)
    assert key(MODULE.replace("a + X", "a - X")) != key(MODULE)


def test_the_cache_key_covers_the_compiled_code_only():
    root = jit._ROOT
    sources = {path.relative_to(root).as_posix() for path in jit.kernel_sources()}
    assert "controllers/tick.py" in sources and "envs/copies.py" in sources
    assert not [s for s in sources if s.startswith(("cli/", "sweep/"))]
    # of the package's top modules only the argument checks a controller's options use
    assert {s for s in sources if "/" not in s} == {"checks.py"}
    if "NUMBA_CACHE_DIR" not in os.environ:  # a user's own folder wins
        assert jit.numba.config.CACHE_DIR.endswith(f"numba-{jit.kernel_digest()}")


def _play(env: ccpp_env.envs.CCPPEnv, steps: int) -> None:
    observations, _ = env.reset(seed=1)
    rng = np.random.default_rng(1)
    for _ in range(steps):
        masks = {a: observations[a]["action_mask"] for a in env.agents}
        actions = {a: int(rng.choice(np.flatnonzero(m))) for a, m in masks.items()}
        observations, *_ = env.step(actions)


UNITS = {unit.constants for unit in CONTROLLERS}


def test_each_controller_compiles_once_for_trials_the_env_and_its_copies():
    ccpp_env.run_trial("d", "rs", "both", ticks=50, seed=0)
    ccpp_env.run_trial("d", "amtds", "usual", ticks=50, seed=1)
    for mode in ("move", "strategy"):
        env = ccpp_env.parallel_env(map_name="d", n_agents=3, action_mode=mode, max_cycles=30)
        _play(env, 5)
        _play(pickle.loads(pickle.dumps(env)), 5)
        _play(copy.deepcopy(env), 5)
    # one specialisation per controller: a read-only array made writable by a copy, or a
    # second array type, would add one
    for function in (advance, run_copies):
        found = [c for signature in function.signatures for c in jit.classes_in(signature, UNITS)]
        assert len(found) == len(set(found)) == len(function.signatures), function


def _compile_event(
    name: str, module: str, status: event.EventStatus, args: tuple = ()
) -> event.Event:
    function = SimpleNamespace(__name__=name, __module__=module)
    data = {"dispatcher": SimpleNamespace(py_func=function), "args": args}
    return event.Event("numba:compile", status, data=data)


def test_a_compile_of_the_tick_loop_says_so_once_whoever_starts_it(caplog):
    notice = jit.CompileNotice()
    with caplog.at_level(logging.WARNING, logger="ccpp_env"):
        for name, module in [
            ("advance", "ccpp_env.controllers.tick"),
            ("plan_fleet", "ccpp_env.x"),
            ("advance", "someone_else"),
            ("run_copies", "ccpp_env.envs.copies"),
        ]:
            notice.on_start(_compile_event(name, module, event.EventStatus.START))
            notice.on_start(_compile_event("distance", module, event.EventStatus.START))  # nested
            notice.on_end(_compile_event("distance", module, event.EventStatus.END))
            notice.on_end(_compile_event(name, module, event.EventStatus.END))
    lines = [record.getMessage() for record in caplog.records]
    assert notice.announced == ["advance", "run_copies"] and len(lines) == 2
    assert "compiling the simulation's tick loop (advance)" in lines[0]
    slowest = max(seconds for _, seconds in jit.COMPILE_SECONDS.values())  # no controller known
    assert f"about {slowest} s" in lines[0] and jit.numba.config.CACHE_DIR in lines[0]


@pytest.mark.filterwarnings("ignore:strategy='tours' needs about")
def test_the_notice_names_the_controller_and_its_seconds(caplog):
    from numba import typeof

    from ccpp_env.config import ModelConfig
    from ccpp_env.controllers.registry import unit_named
    from ccpp_env.simulation import Simulation

    sim = Simulation(ccpp_env.get_map("d"), ModelConfig(strategy="tours", n_agents=3), 0, 1)
    args = (typeof(sim.static), typeof(sim.episode))
    notice = jit.CompileNotice()
    with caplog.at_level(logging.WARNING, logger="ccpp_env"):
        for name, module in [("advance", "ccpp_env.controllers.tick"),
                             ("run_copies", "ccpp_env.envs.copies")]:  # fmt: skip
            notice.on_start(_compile_event(name, module, event.EventStatus.START, args))
            notice.on_end(_compile_event(name, module, event.EventStatus.END, args))
    seconds = unit_named("tours").compile_seconds
    advance_line, env_line = (record.getMessage() for record in caplog.records)
    assert "(advance) for tours, once" in advance_line and f"about {seconds} s" in advance_line
    assert f"about {seconds + jit.ANNOUNCED['run_copies'][1]} s" in env_line


@pytest.mark.parametrize("name", sorted(jit.ANNOUNCED))
def test_every_announced_function_exists_and_is_an_entry(name):
    module = {"advance": "ccpp_env.controllers.tick", "run_copies": "ccpp_env.envs.copies"}[name]
    function = getattr(__import__(module, fromlist=[name]), name)
    assert (
        function.py_func.__name__ == name
        and function.targetoptions.get("no_cpython_wrapper") is None
    )


def module_name(path: str) -> str:
    """The module of a file under ``ccpp_env/``."""
    return "ccpp_env." + path.removesuffix(".py").replace("/", ".").removesuffix(".__init__")


def _compiled_functions() -> dict[tuple[str, str], tuple[ast.FunctionDef, bool]]:
    """Every compiled function of the package, by (file, name): its syntax, whether it counts.

    By file too: two modules may each have a function of the same name (``expected_dirt``).
    """
    found = {}
    for path in jit.kernel_sources():
        for node in ast.parse(path.read_text()).body:
            if not isinstance(node, ast.FunctionDef):
                continue
            names = [d.id for d in node.decorator_list if isinstance(d, ast.Name)]
            decorator = next((n for n in names if n.endswith(("kernel", "entry"))), None)
            if decorator is not None:
                counted = decorator.startswith("allocating_")
                found[path.relative_to(jit._ROOT).as_posix(), node.name] = (node, counted)
    return found


def _returns_arrays(function: ast.FunctionDef) -> bool:
    assert function.returns is not None, f"{function.name} has no return annotation"
    return "ndarray" in ast.unparse(function.returns)


def test_arrays_pass_back_only_between_functions_that_count_references():
    # An uncounted function never frees an array a call returns to it, and a counted one
    # frees an array an uncounted call returned without counting it: so a function that
    # returns an array, and every compiled caller of it, counts (``jit.UNCOUNTED``).
    functions = _compiled_functions()
    names = [name for _, name in functions]
    assert {"advance", "plan_fleet", "target_repulsive", "observe"} <= set(names)
    assert names.count("expected_dirt") == 2  # strategies.py and release.py: both checked
    returning = {name for (_, name), (node, _) in functions.items() if _returns_arrays(node)}
    assert returning == {"_bfs_table", "_open_sums", "closed_walk"}
    for (path, name), (node, counted) in functions.items():
        called = {c.func.id for c in ast.walk(node) if isinstance(c, ast.Call)
                  and isinstance(c.func, ast.Name)}  # fmt: skip
        for callee in sorted(called & returning):
            assert counted, f"{path}: {name} takes an array from {callee}: allocating_kernel"
        if name in returning:
            assert counted, f"{path}: {name} returns an array: make it an allocating_kernel"


def test_the_decorators_count_references_as_they_say():
    for (path, name), (_, counted) in _compiled_functions().items():
        compiled = getattr(__import__(module_name(path), fromlist=[name]), name)
        assert compiled.targetoptions.get("_nrt", True) is counted, f"{path}: {name}"
    assert REGISTRY_INLINED.get("_nrt") is False  # the controllers' plans count nothing


def test_a_process_with_a_warm_cache_compiles_nothing_to_make_and_step_envs(compiled_core):
    # numba compiles a typed list's own methods, called from Python, in every process; the
    # env makes and changes its lists through cached functions instead
    code = (
        "from numba.core import event\n"
        "import ccpp_env\n"
        "from ccpp_env.vector import CCPPVecEnv\n"
        "compiled = []\n"
        "class Listener(event.Listener):\n"
        "    def on_start(self, ev): pass\n"
        "    def on_end(self, ev): compiled.append(ev.data['dispatcher'].py_func.__qualname__)\n"
        "event.register('numba:compile', Listener())\n"
        "for mode in ('move', 'strategy'):\n"
        "    env = ccpp_env.parallel_env(map_name='d', n_agents=3, action_mode=mode)\n"
        "    env.reset(seed=0)\n"
        "    env.step({a: 0 for a in env.agents})\n"
        "vec = CCPPVecEnv(2, map_name='d', n_agents=3, action_mode='move', max_cycles=2)\n"
        "vec.reset()\n"
        "for _ in range(3):\n"
        "    vec.step(vec.action_masks().argmax(axis=1))\n"
        "assert not compiled, compiled\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, env={**os.environ})
