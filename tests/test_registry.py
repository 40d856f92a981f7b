"""The controllers' registry: every name resolves, one dispatch plays each, the loop after it."""

from __future__ import annotations

import dataclasses
import inspect

import numpy as np
import pytest

import ccpp_env
from ccpp_env.config import STRATEGIES, ModelConfig
from ccpp_env.controllers import registry
from ccpp_env.core.dirt import VACUUMED
from ccpp_env.planning.codes import Gain
from ccpp_env.simulation import Simulation, build_graph, build_static

#: tours on three robots: too few to crew its slots, which these tests do not need
pytestmark = pytest.mark.filterwarnings("ignore:strategy='tours' needs about:UserWarning")


def test_every_strategy_name_and_action_mode_has_one_controller():
    assert list(STRATEGIES) == [name for unit in registry.CONTROLLERS for name in unit.names]
    assert set(registry.ACTION_MODES) == {"move", "strategy"}
    constants = [unit.constants for unit in registry.CONTROLLERS]
    assert len(set(constants)) == len(constants)
    for unit in registry.CONTROLLERS:
        for name in unit.names:
            assert registry.unit_named(name) is unit


def test_every_plan_takes_the_dispatchs_parameters():
    # numba compiles the plan's own function as the dispatch's implementation
    stub = inspect.signature(registry.plan_controller).parameters
    for unit in registry.CONTROLLERS:
        assert inspect.signature(unit.plan.py_func).parameters == stub, unit.summary


def test_an_unknown_strategy_or_mode_is_refused_naming_it():
    with pytest.raises(ValueError, match="strategy='zigzag' is not valid; choose one of"):
        ModelConfig(strategy="zigzag")
    with pytest.raises(ValueError, match="action_mode='fly' is not valid"):
        registry.unit_for_mode("fly")


@pytest.mark.parametrize("strategy", [u.names[0] for u in registry.CONTROLLERS if u.names])
def test_the_tick_loop_books_the_gains_of_every_controller(strategy, walled_map):
    # after the controller's plan the loop adds each robot's dirt and energy to its gains
    config = ModelConfig(strategy=strategy, n_agents=3, b_max=120.0)
    sim = Simulation(walled_map, config, seed=1, capacity=20)
    sim.run(1_000)  # ten whole windows of 100 ticks
    gains, episode = sim.episode.control.gains, sim.episode
    assert gains[:, Gain.DIRT].sum() == episode.dirt.counters[VACUUMED] > 0
    assert gains[:, Gain.ENERGY].sum() == pytest.approx(episode.metrics.C[:10].sum() * 100)


@pytest.mark.parametrize("unit", registry.CONTROLLERS, ids=registry.MODULES)
def test_each_controller_builds_its_own_constants_and_state(unit, walled_map):
    graph = Simulation(walled_map, ModelConfig(n_agents=3), 0, 1).static.graph
    if unit.action_mode is not None:
        static = build_static(graph, ModelConfig(n_agents=3), 2.0, action_mode=unit.action_mode)
    else:
        static = build_static(graph, ModelConfig(strategy=unit.names[0], n_agents=3), 2.0)
    assert type(static.controller) is unit.constants
    assert registry.unit_of(static) is unit
    state = unit.init(static, ModelConfig(n_agents=3))
    assert all(isinstance(value, np.ndarray) for value in state)


def test_ccpp_compile_warms_every_controller():
    from ccpp_env.cli.compile import steps

    described = " / ".join(what for what, _ in steps())
    for unit in registry.CONTROLLERS:
        assert all(name in described for name in unit.names)
        assert unit.action_mode is None or f"{unit.action_mode} mode" in described


def test_the_env_plays_the_controller_of_its_action_mode():
    for mode in registry.ACTION_MODES:
        env = ccpp_env.parallel_env(map_name="d", n_agents=2, action_mode=mode)
        unit = registry.unit_of(env.static.sim)
        assert unit is registry.unit_for_mode(mode)
        assert unit.mode_code == env.static.sim.params.controller


def test_an_action_mode_declares_its_actions_and_masks_and_the_env_takes_them():
    masks_stub = inspect.signature(registry.fill_masks).parameters
    for mode in registry.ACTION_MODES:
        unit = registry.unit_for_mode(mode)
        assert inspect.signature(unit.masks.py_func).parameters == masks_stub, unit.summary
        env = ccpp_env.parallel_env(map_name="d", n_agents=3, action_mode=mode)
        assert env.action_space("robot_0").n == env.n_actions == len(unit.actions)
        assert env.env_config.moves is unit.every_tick
        observations, infos = env.reset(seed=2)
        for _ in range(5):  # the compiled dispatch's masks are the unit's, called from Python
            expected = np.zeros((3, env.n_actions), dtype=np.int8)
            unit.masks(env.static.sim, env.episode, expected)
            shown = np.stack([infos[agent]["action_mask"] for agent in env.possible_agents])
            np.testing.assert_array_equal(shown, expected)
            masks = dict(zip(env.possible_agents, expected, strict=True))
            actions = {a: int(np.flatnonzero(masks[a])[-1]) for a in env.agents}
            observations, _, _, _, infos = env.step(actions)
    moves = registry.unit_for_mode("move")
    for changed in ({"masks": None}, {"actions": None}, {"action_mode": None}):
        with pytest.raises(ValueError, match="an action mode declares both"):
            dataclasses.replace(moves, **changed)


@pytest.mark.parametrize(
    ("strategy", "regime", "action_mode", "refused"),
    [
        ("tours", "usual", None, "strategy='tours'"),  # the controller plans from D_req
        ("r", "both", None, "regime='both'"),  # the regime saves energy against it
        ("r", "usual", None, None),
        ("r", "both", "move", None),  # the env's controller plays: the regime does not apply
        ("r", "both", "strategy", None),
    ],
)
def test_a_run_without_a_requirement_is_refused_once_for_every_caller(
    strategy, regime, action_mode, refused
):
    # build_static is the one check: run_trial, the env and a warm fleet all build through it
    grid = dataclasses.replace(ccpp_env.get_map("d"), d_req=None)
    config = ModelConfig(strategy=strategy, regime=regime, n_agents=3)
    graph = build_graph(grid.floor, grid.p_grid, grid.base, grid.bases, robots=3)
    if refused is None:
        build_static(graph, config, None, action_mode=action_mode)
        return
    with pytest.raises(ValueError, match=f"{refused} needs a requirement: pass d_req="):
        build_static(graph, config, None, action_mode=action_mode)
    with pytest.raises(ValueError, match=f"{refused} needs a requirement: pass d_req="):
        Simulation(grid, config, seed=0, capacity=1)


def test_a_controllers_options_are_its_own_and_model_options_by_name():
    tours = registry.unit_named("tours")
    config = ModelConfig.from_options(strategy="tours", tours_margin=np.float64(0.2))
    assert config.controller_options == (("tours_margin", 0.2),)  # a plain float, sorted
    assert config.options_of(tours.options) == tours.options(tours_margin=0.2)
    assert ModelConfig.from_options(tours_margin=0.1, tours_reserve=30.0) == ModelConfig()
    assert ModelConfig().options_of(tours.options) == tours.options()  # the defaults
    assert ModelConfig.from_options(**config.as_options()) == config  # every option by name
    assert config.as_options()["tours_reserve"] == 30.0
    for name, unit in registry.OPTION_OWNERS.items():  # named after their controller
        assert any(name.startswith(f"{own}_") for own in unit.names), name
        assert name not in {f.name for f in dataclasses.fields(ModelConfig)}
    with pytest.raises(TypeError, match="unknown model option.s. tours_speed"):
        ModelConfig(controller_options=(("tours_speed", 2.0),))
    with pytest.raises(TypeError, match="unknown model option.s. tours_speed"):
        ModelConfig.from_options(tours_speed=2.0)
    with pytest.raises(ValueError, match="tours_reserve=-1"):
        ModelConfig.from_options(tours_reserve=-1)
