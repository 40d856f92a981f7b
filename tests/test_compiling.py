"""The numba cache and the compiles: what keys the cache, what compiles once, what says so."""

from __future__ import annotations

import copy
import logging
import os
import pickle
from types import SimpleNamespace

import numpy as np
import pytest
from numba.core import event

import ccpp_env
from ccpp_env.core import jit
from ccpp_env.envs.copies import run_copies
from ccpp_env.planning.tick import advance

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
    assert "planning/tick.py" in sources and "envs/copies.py" in sources
    assert not [s for s in sources if s.startswith(("cli/", "sweep/")) or "/" not in s]
    if "NUMBA_CACHE_DIR" not in os.environ:  # a user's own folder wins
        assert jit.numba.config.CACHE_DIR.endswith(f"numba-{jit.kernel_digest()}")


def _play(env: ccpp_env.envs.CCPPEnv, steps: int) -> None:
    observations, _ = env.reset(seed=1)
    rng = np.random.default_rng(1)
    for _ in range(steps):
        masks = {a: observations[a]["action_mask"] for a in env.agents}
        actions = {a: int(rng.choice(np.flatnonzero(m))) for a, m in masks.items()}
        observations, *_ = env.step(actions)


def test_a_trial_the_env_in_both_modes_and_its_copies_share_one_compile():
    ccpp_env.run_trial("d", "rs", "both", ticks=50, seed=0)
    for mode in ("move", "strategy"):
        env = ccpp_env.parallel_env(map_name="d", n_agents=3, action_mode=mode, max_cycles=30)
        _play(env, 5)
        _play(pickle.loads(pickle.dumps(env)), 5)
        _play(copy.deepcopy(env), 5)
    # one specialisation each: a read-only array made writable by a copy would add one
    assert len(advance.signatures) == 1
    assert len(run_copies.signatures) == 1


def _compile_event(name: str, module: str, status: event.EventStatus) -> event.Event:
    function = SimpleNamespace(__name__=name, __module__=module)
    return event.Event(
        "numba:compile", status, data={"dispatcher": SimpleNamespace(py_func=function)}
    )


def test_a_compile_of_the_tick_loop_says_so_once_whoever_starts_it(caplog):
    notice = jit.CompileNotice()
    with caplog.at_level(logging.WARNING, logger="ccpp_env"):
        for name, module in [
            ("advance", "ccpp_env.planning.tick"),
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
    assert "about 120 s" in lines[0] and jit.numba.config.CACHE_DIR in lines[0]


@pytest.mark.parametrize("name", sorted(jit.ANNOUNCED))
def test_every_announced_function_exists_and_is_an_entry(name):
    module = {"advance": "ccpp_env.planning.tick", "run_copies": "ccpp_env.envs.copies"}[name]
    function = getattr(__import__(module, fromlist=[name]), name)
    assert (
        function.py_func.__name__ == name
        and function.targetoptions.get("no_cpython_wrapper") is None
    )
