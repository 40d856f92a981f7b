"""The env's infos: the same keys, each of one type and shape, at every step of both modes."""

from __future__ import annotations

import numpy as np
import pytest

import ccpp_env

WALLED = "#######\n#rr.gg#\n#.#B#r#\n#g....#\n#######"
KEYS = {"tick", "ticks", "window_closed", "window_count", "D", "C", "dirt", "energy", "cost",
        "cost_indicator", "forced_return", "deciding", "checkpoint", "charged", "in_repair",
        "action_mask"}  # fmt: skip


def signature(info: dict) -> dict:
    """Each value's type, and its dtype and shape for arrays."""
    return {
        key: (type(value), value.dtype, value.shape) if isinstance(value, np.ndarray)
        else type(value)
        for key, value in info.items()
    }  # fmt: skip


def legal(rng: np.random.Generator, infos: dict) -> dict:
    return {agent: int(rng.choice(np.flatnonzero(info["action_mask"])))
            for agent, info in infos.items()}  # fmt: skip


@pytest.mark.parametrize("mode", ["move", "strategy"])
@pytest.mark.parametrize("flat", [False, True])
def test_every_info_value_keeps_its_type_and_shape_across_windows_and_resets(mode, flat):
    env = ccpp_env.parallel_env(map_str=WALLED, n_agents=3, action_mode=mode, max_cycles=700,
                                b_max=90.0, d_req=5.0, flat_observation=flat)  # fmt: skip
    rng = np.random.default_rng(0)
    expected, windows_seen, steps = None, 0, 0
    for episode in range(2):  # across a reset
        observations, infos = env.reset(seed=episode)
        while True:
            assert set(infos) == set(env.possible_agents)
            for agent, info in infos.items():
                assert set(info) == KEYS
                if expected is None:
                    expected = signature(info)
                assert signature(info) == expected, (steps, agent)
                if not flat:
                    assert np.array_equal(info["action_mask"], observations[agent]["action_mask"])
                if info["window_count"] == 0:
                    assert info["D"] == 0.0 and info["C"] == 0.0
            windows_seen = max(windows_seen, infos["robot_0"]["window_count"])
            if not env.agents:
                break
            observations, _, _, _, infos = env.step(legal(rng, infos))
            steps += 1
    assert expected["D"] is float and expected["action_mask"][1:] == (
        np.dtype(np.int8),
        (env.n_actions,),
    )
    assert windows_seen >= 5  # the episodes cross many 100-tick windows


def test_info_windows_lists_every_window_of_a_step_when_asked():
    env = ccpp_env.parallel_env(map_str=WALLED, n_agents=3, action_mode="strategy", d_req=5.0,
                                max_ticks=1000, b_max=90.0, info_windows=True)  # fmt: skip
    _, infos = env.reset(seed=1)
    assert infos["robot_0"]["windows"] == []
    listed = 0
    while env.agents:
        _, _, _, _, infos = env.step({a: 0 for a in env.agents})
        windows = infos["robot_0"]["windows"]
        listed += len(windows)
        if windows:
            assert (infos["robot_0"]["D"], infos["robot_0"]["C"]) == windows[-1]
        assert infos["robot_0"]["window_count"] == listed
    assert listed == 10


@pytest.mark.parametrize("mode", ["move", "strategy"])
def test_step_after_the_end_returns_empty_dicts_and_before_reset_raises(mode):
    env = ccpp_env.parallel_env(map_str=WALLED, n_agents=2, action_mode=mode, max_cycles=3,
                                b_max=90.0, d_req=5.0)  # fmt: skip
    with pytest.raises(RuntimeError, match=r"step\(\) before reset\(\)"):
        env.step({"robot_0": 0})
    env.reset(seed=0)
    for _ in range(3):
        env.step({a: 0 for a in env.agents})
    assert env.agents == []
    tick = env.tick
    assert env.step({}) == ({}, {}, {}, {}, {})
    assert env.step({"robot_0": 0}) == ({}, {}, {}, {}, {})
    assert env.tick == tick  # nothing was played
    env.reset(seed=0)
    assert env.agents == env.possible_agents


@pytest.mark.parametrize(
    ("action", "error", "match"),
    [
        (1.7, TypeError, "an action is an integer"),
        ("2", TypeError, "an action is an integer"),
        (True, TypeError, "an action is an integer"),
        (np.float64(2.0), TypeError, "an action is an integer"),
        (7, ValueError, r"in \[0, 6\]"),
        (-1, ValueError, r"in \[0, 6\]"),
    ],
)
def test_an_action_that_is_not_a_legal_integer_is_refused(action, error, match):
    env = ccpp_env.parallel_env(map_str=WALLED, n_agents=2, max_cycles=5, b_max=90.0)
    env.reset(seed=0)
    with pytest.raises(error, match=match):
        env.step({"robot_0": action, "robot_1": 0})
    with pytest.raises(ValueError, match="unknown agent 'robot_7'"):
        env.step({"robot_7": 0})
    env.step({"robot_0": np.int64(1), "robot_1": np.array(0)})  # numpy integers are integers
    env.step({})  # a missing agent stays (action 0)
    assert env.tick == 2
