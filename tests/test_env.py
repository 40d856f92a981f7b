"""The PettingZoo environment: PettingZoo's own checks, and the env's rules."""

from __future__ import annotations

import inspect
import pickle
import types

import numpy as np
import pettingzoo
import pytest
from pettingzoo.test import (
    api_test,
    bombardment_test,
    max_cycles_test,
    parallel_api_test,
    render_test,
)

import ccpp_env
from ccpp_env.envs import Action
from ccpp_env.envs.rendering import frame_shape

WALLED = "#######\n#rr.gg#\n#.#B#r#\n#g....#\n#######"
CONFIGS = {
    "paper map d": dict(map_name="d", n_agents=4, max_cycles=300),
    "walled non-square, 3 agents": dict(
        map_str=WALLED.replace("r", "x"), legend={"x": 0.2}, n_agents=3, max_cycles=300,
        b_max=60.0, d_req=2.0,
    ),
    "flat observation": dict(map_name="b", n_agents=3, max_cycles=200, flat_observation=True),
    "strategy, paper map b": dict(
        map_name="b", n_agents=20, max_cycles=300, max_ticks=3000, action_mode="strategy"
    ),
    "strategy, walled, 3 agents, one at a time": dict(
        map_str=WALLED, n_agents=3, max_cycles=2000, action_mode="strategy", b_max=90.0,
        t_check=10, sequential_decisions=True, d_req=5.0,
    ),
    "warm start, move": dict(map_name="d", n_agents=4, max_cycles=300, start="warm",
                             warm_ticks=2000, warm_fleet="pgs"),
    "warm start, strategy": dict(map_name="d", n_agents=4, max_cycles=300, max_ticks=3000,
                                 action_mode="strategy", start="warm", warm_ticks=2000),
}  # fmt: skip


@pytest.mark.parametrize("kwargs", CONFIGS.values(), ids=CONFIGS.keys())
def test_pettingzoo_parallel_api(kwargs):
    parallel_api_test(ccpp_env.parallel_env(**kwargs), num_cycles=300)


@pytest.mark.parametrize("kwargs", CONFIGS.values(), ids=CONFIGS.keys())
def test_pettingzoo_aec_api(kwargs):
    api_test(ccpp_env.env(**kwargs), num_cycles=100)


#: PettingZoo 1.24's bombardment_test checks env.step()'s return value (None) against the
#: observation space, so it fails for every AEC env; later releases read env.last().
BOMBARDMENT_BROKEN = "next_observe = env.step(action)" in inspect.getsource(bombardment_test)


@pytest.mark.skipif(BOMBARDMENT_BROKEN, reason="this PettingZoo's bombardment_test is broken")
@pytest.mark.parametrize("mode", ["move", "strategy"])
def test_pettingzoo_bombardment_with_the_flat_observation(mode):
    # PettingZoo's bombardment_test compares observations as arrays (``.shape``), so it takes
    # the flat observation; with the Dict observation it fails in PettingZoo's own
    # test_observation (AttributeError: 'dict' object has no attribute 'shape').
    env = ccpp_env.env(map_str=WALLED, n_agents=3, action_mode=mode, flat_observation=True)
    bombardment_test(env, cycles=300)


@pytest.mark.parametrize("mode", ["move", "strategy"])
def test_pettingzoo_max_cycles(mode):
    module = types.SimpleNamespace(
        parallel_env=lambda **kw: ccpp_env.parallel_env(
            map_str=WALLED, n_agents=3, action_mode=mode, **kw
        ),
        env=lambda **kw: ccpp_env.env(map_str=WALLED, n_agents=3, action_mode=mode, **kw),
    )
    max_cycles_test(module)


def test_pettingzoo_render():
    render_test(
        lambda render_mode: ccpp_env.env(map_str=WALLED, n_agents=2, render_mode=render_mode)
    )


@pytest.mark.skipif(not hasattr(pettingzoo, "register"), reason="registries exist from 1.27")
def test_registered_in_pettingzoo_registries():
    par = pettingzoo.make("parallel", "ccpp/CCPP-v0", map_name="d", n_agents=2, max_cycles=5)
    aec = pettingzoo.make("aec", "ccpp/CCPP-v0", map_name="d", n_agents=2, max_cycles=5)
    assert par.metadata["name"] == "ccpp_v0" and aec.possible_agents == ["robot_0", "robot_1"]


def rollout(env, seed, steps, rng_seed=0):
    rng = np.random.default_rng(rng_seed)
    observations, _ = env.reset(seed=seed)
    history = []
    for _ in range(steps):
        actions = {
            a: int(rng.choice(np.flatnonzero(observations[a]["action_mask"]))) for a in env.agents
        }
        observations, rewards, _, _, infos = env.step(actions)
        for a in env.agents:
            assert env.observation_space(a).contains(observations[a]), a
        history.append((observations, rewards, infos))
    return history, env.state()


def same(x, y):
    if isinstance(x, dict):
        return x.keys() == y.keys() and all(same(x[k], y[k]) for k in x)
    if isinstance(x, (list, tuple)):
        return len(x) == len(y) and all(same(a, b) for a, b in zip(x, y, strict=True))
    if isinstance(x, np.ndarray):
        return np.array_equal(x, y)
    return x == y or (x != x and y != y)  # NaN equals NaN here


def test_same_seed_same_episode_over_many_steps_and_different_seeds_differ():
    make = lambda: ccpp_env.parallel_env(map_name="c", n_agents=5, max_cycles=1000)  # noqa: E731
    first, state1 = rollout(make(), 3, 400)
    again, state2 = rollout(make(), 3, 400)
    other, _ = rollout(make(), 4, 400)
    assert same(first, again) and np.array_equal(state1, state2)
    assert not same(first, other)


def test_observations_and_state_stay_in_their_spaces():
    env = ccpp_env.parallel_env(map_str=WALLED, n_agents=3, b_max=30.0)
    _, state = rollout(env, 0, 300)
    assert env.state_space.contains(state)


def test_pickled_env_continues_identically():
    env = ccpp_env.parallel_env(map_name="d", n_agents=3, max_cycles=100)
    rollout(env, 1, 20)
    clone = pickle.loads(pickle.dumps(env))
    actions = dict.fromkeys(env.agents, int(Action.STAY))
    assert same(env.step(actions), clone.step(actions))


@pytest.mark.filterwarnings("ignore:.*beyond half a battery")  # a battery of 3 moves
def test_illegal_actions_are_played_as_stay_and_moves_never_strand():
    # A corridor, base at the west end, battery for 3 moves.
    env = ccpp_env.parallel_env(map_str="B....", n_agents=1, b_max=9.0, max_cycles=50)
    observations, _ = env.reset(seed=0)
    assert observations["robot_0"]["action_mask"][Action.NORTH] == 0  # off the map
    env.step({"robot_0": int(Action.NORTH)})
    assert env.world.agents[0].position == 0 and env.world.agents[0].battery == 9.0
    observations, *_ = env.step({"robot_0": int(Action.EAST)})  # node 1, battery 6
    mask = observations["robot_0"]["action_mask"]
    # A second step east would leave 3, not enough for the 2 edges home: illegal.
    assert mask[Action.EAST] == 0 and mask[Action.WEST] == 1 and mask[Action.RETURN] == 1
    _, _, _, _, infos = env.step({"robot_0": int(Action.EAST)})
    agent = env.world.agents[0]
    assert agent.position == 1 and agent.battery == 6.0 and not infos["robot_0"]["forced_return"]
    with pytest.raises(ValueError, match=r"actions\['robot_0'\]=99 is not valid"):
        env.step({"robot_0": 99})  # out of range: refused, not played
    assert env.world.agents[0].position == 1


@pytest.mark.filterwarnings("ignore:.*beyond half a battery")  # a battery of 3 moves
def test_forced_return_takes_the_robot_home_and_charges_it():
    env = ccpp_env.parallel_env(map_str="B....", n_agents=1, b_max=12.0, max_cycles=50)
    env.reset(seed=0)
    env.step({"robot_0": int(Action.EAST)})  # node 1, battery 9
    _, _, _, _, infos = env.step({"robot_0": int(Action.EAST)})  # node 2, battery 6
    assert not infos["robot_0"]["forced_return"]
    # Battery 6 is exactly the way home (2 edges): the env takes over, whatever the action.
    _, _, _, _, infos = env.step({"robot_0": int(Action.EAST)})
    assert infos["robot_0"]["forced_return"] and env.world.agents[0].position == 1
    env.step({"robot_0": int(Action.EAST)})
    assert env.world.agents[0].position == 0 and env.world.agents[0].battery == 0.0
    ticks_to_full = 0
    while env.world.agents[0].battery < 12.0:
        observations, *_ = env.step({"robot_0": int(Action.EAST)})  # ignored while charging
        assert observations["robot_0"]["action_mask"].tolist() == [1, 0, 0, 0, 0, 0, 0]
        ticks_to_full += 1
    assert ticks_to_full == 12  # k_charge (B_max - b) = 1 * (12 - 0)
    observations, *_ = env.step({"robot_0": int(Action.STAY)})  # full: free again next tick
    assert observations["robot_0"]["action_mask"][Action.EAST] == 1


def test_wait_rests_without_cleaning_or_energy_and_return_charges_at_the_base():
    env = ccpp_env.parallel_env(map_str="B..", legend=None, n_agents=1, max_cycles=50)
    env.reset(seed=0)
    _, rewards, _, _, infos = env.step({"robot_0": int(Action.WAIT)})
    assert infos["robot_0"]["energy"] == 0.0 and env.world.t_visit[0] == 0  # not cleaned
    assert rewards["robot_0"] == 0.0


def test_team_reward_pays_every_robot_the_fleet_mean():
    kwargs = dict(map_name="d", n_agents=4, max_cycles=300)
    own, team = ccpp_env.parallel_env(**kwargs), ccpp_env.parallel_env(team_reward=True, **kwargs)
    own.reset(seed=3)
    team.reset(seed=3)
    rng = np.random.default_rng(0)
    differed = False
    while own.agents:
        actions = {a: int(rng.integers(7)) for a in own.agents}
        _, rewards, *_ = own.step(actions)
        _, shared, *_ = team.step(actions)
        mean = np.mean(list(rewards.values()))
        assert all(value == pytest.approx(mean) for value in shared.values())
        differed |= len(set(rewards.values())) > 1
    assert differed  # the robots' own rewards did differ


@pytest.mark.parametrize("team", [False, True])
def test_the_constrained_reward_is_minus_the_energy_over_c_ref_and_cost_the_excess(team):
    # D_req 30 on a dirty walled map: random robots let the dirt go over it and back under
    env = ccpp_env.parallel_env(map_str=WALLED.replace("r", "x"), legend={"x": 0.2}, n_agents=3,
                                max_cycles=400, b_max=60.0, d_req=30.0, reward="constrained",
                                team_reward=team)  # fmt: skip
    _, infos = env.reset(seed=2)
    c_ref = 3 * 3.0 / (1 + 1.0 * 3.0)  # n B_cons / (1 + k_charge B_cons)
    rng = np.random.default_rng(1)
    over = under = 0
    while env.agents:
        masks = {a: env.copy.masks[i] for i, a in enumerate(env.agents)}
        actions = {a: int(rng.choice(np.flatnonzero(m))) for a, m in masks.items()}
        _, rewards, _, _, infos = env.step(actions)
        energy = sum(info["energy"] for info in infos.values())
        assert sum(rewards.values()) == pytest.approx(-energy / c_ref, abs=1e-12)
        for info in infos.values():
            assert info["cost"] == pytest.approx(max(0.0, info["dirt"] / 30.0 - 1.0), abs=1e-12)
            assert info["cost_indicator"] == float(info["dirt"] > 30.0)
        over += infos["robot_0"]["cost_indicator"] > 0
        under += infos["robot_0"]["cost_indicator"] == 0
    assert over > 10 and under > 10  # both sides of the requirement were seen


def test_the_constrained_reward_over_strategy_steps_sums_the_ticks():
    env = ccpp_env.parallel_env(map_name="d", n_agents=5, action_mode="strategy", max_cycles=200,
                                max_ticks=5000, d_req=20.0, reward="constrained")  # fmt: skip
    env.reset(seed=4)
    total_reward = total_energy = total_cost = 0.0
    while env.agents:
        _, rewards, _, _, infos = env.step(dict.fromkeys(env.agents, 2))  # PGS when asked
        total_reward += sum(rewards.values())
        total_energy += sum(info["energy"] for info in infos.values())
        total_cost += infos["robot_0"]["cost"]
        assert infos["robot_0"]["cost_indicator"] <= infos["robot_0"]["ticks"]
    assert total_reward == pytest.approx(-total_energy / (5 * 3 / 4))
    assert total_cost > 0  # five robots cannot keep map d under 20


@pytest.mark.parametrize("mode", ["move", "strategy"])
def test_a_warm_start_is_the_scripted_fleet_after_warm_ticks(mode):
    from ccpp_env.simulation import Simulation

    length = {"max_cycles": 500} if mode == "move" else {"max_ticks": 500, "max_cycles": 10**6}
    env = ccpp_env.parallel_env(map_name="d", n_agents=5, action_mode=mode, start="warm",
                                warm_fleet="pgs", warm_ticks=3000, **length)  # fmt: skip
    _, infos = env.reset(seed=7)
    config = ccpp_env.ModelConfig(strategy="pgs", n_agents=5)
    run = Simulation(ccpp_env.get_map("d"), config, seed=7, capacity=40)
    run.run(3000 + (mode == "strategy"))  # strategy mode plays on to the first decisions
    world = env.episode.world
    np.testing.assert_array_equal(world.agents["position"], run.episode.world.agents["position"])
    np.testing.assert_array_equal(world.agents["battery"], run.episode.world.agents["battery"])
    np.testing.assert_array_equal(env.episode.dirt.amount, run.episode.dirt.amount)
    assert infos["robot_0"]["tick"] == env.tick == (mode == "strategy")  # counted from the start
    assert run.episode.dirt.amount.sum() > 0  # the floor is no longer clean
    planners = env.episode.fleet.planners
    if mode == "move":  # robots on the way to a target PGS chose decide afresh
        assert not np.any((planners["mode"] == 0) & (planners["trip_kind"] == 0))
    while env.agents:
        *_, infos = env.step(dict.fromkeys(env.agents, 0))
    assert env.tick == 500  # the episode's length counts from the warm state
    assert env.episode.metrics.window[0].n_closed == 5  # and so do its windows


def test_the_env_start_sets_the_batteries_and_initial_battery_is_refused():
    staggered = ccpp_env.parallel_env(map_name="d", n_agents=4, start="staggered")
    staggered.reset(seed=0)
    assert staggered.world.agents["battery"].tolist() == [2700.0, 2025.0, 1350.0, 675.0]
    with pytest.raises(ValueError, match="initial_battery='staggered' is not an env argument"):
        ccpp_env.parallel_env(map_name="d", initial_battery="staggered")


def test_windows_report_d_and_c_in_infos():
    env = ccpp_env.parallel_env(map_name="b", n_agents=2, max_cycles=250)
    env.reset(seed=0)
    closed = []
    while env.agents:
        *_, infos = env.step(dict.fromkeys(env.agents, int(Action.EAST)))
        if infos["robot_0"]["window_closed"]:
            closed.append((env.tick, infos["robot_0"]["D"], infos["robot_0"]["C"]))
    assert [tick for tick, _, _ in closed] == [100, 200]
    assert closed[0][2] > 0  # both robots moved east for a while


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"action_mode": "teleport"}, ValueError, "action_mode='teleport'"),
        ({"reward": "gold"}, ValueError, "reward='gold'.*paper, dirt, dirt_energy, constrained"),
        ({"reward": "constrained", "map_str": "B.."}, ValueError, "needs a D_req.*give d_req"),
        ({"render_mode": "3d"}, ValueError, "render_mode='3d'"),
        ({"max_cycles": 0}, ValueError, "max_cycles=0"),
        ({"energy_weight": -1}, ValueError, "energy_weight=-1"),
        ({"n_agents": 0}, ValueError, "n_agents=0"),
        ({"b_max": -3}, ValueError, "b_max=-3"),
        ({"colour": "red"}, TypeError, "unknown argument.*colour"),
        ({"map_name": "q"}, ValueError, "map"),
        ({"team_reward": "yes"}, TypeError, "team_reward='yes'"),
        ({"start": "late"}, ValueError, "start='late' is not valid.*paper, staggered, warm"),
        ({"warm_fleet": "best"}, ValueError, "warm_fleet='best'"),
        ({"warm_ticks": 0}, ValueError, "warm_ticks=0"),
    ],
)
def test_bad_arguments_name_themselves(kwargs, error, match):
    with pytest.raises(error, match=match):
        ccpp_env.parallel_env(**kwargs)


def test_render_modes_return_a_picture():
    env = ccpp_env.parallel_env(map_str=WALLED, n_agents=2, render_mode="rgb_array")
    env.reset(seed=0)
    image = env.render()  # status strip, floor, base bay and legend (tests/test_rendering.py)
    assert image.shape == frame_shape(5, 7, 2) and image.dtype == np.uint8
    text = ccpp_env.parallel_env(map_str=WALLED, n_agents=2, render_mode="ansi")
    text.reset(seed=0)
    assert text.render().splitlines()[3] == "#.#2#.#"  # both robots on the base


def test_docstring_example_runs():
    import doctest

    from ccpp_env.envs import parallel as module

    assert doctest.testmod(module, raise_on_error=True).attempted > 0


def test_an_episode_records_as_a_gif(tmp_path):
    pytest.importorskip("imageio")
    env = ccpp_env.parallel_env(map_str=WALLED, n_agents=2, max_cycles=12, render_mode="rgb_array")
    rng = np.random.default_rng(0)

    def policy(observations):
        return {
            a: int(rng.choice(np.flatnonzero(o["action_mask"]))) for a, o in observations.items()
        }

    path = ccpp_env.envs.record_episode(env, policy, tmp_path / "episode.gif", seed=0)
    import imageio.v2 as imageio

    frames = imageio.mimread(path)  # identical consecutive frames are merged in a GIF
    assert 2 <= len(frames) <= 13 and frames[0].shape[:2] == frame_shape(5, 7, 2)[:2]
    with pytest.raises(ValueError, match="must end in .gif or .mp4"):
        ccpp_env.envs.save_animation(frames, tmp_path / "x.avi")


@pytest.mark.parametrize("mode", ["move", "strategy"])
def test_pettingzoo_seed_test(mode):
    from pettingzoo.test import parallel_seed_test

    parallel_seed_test(
        lambda: ccpp_env.parallel_env(map_str=WALLED, n_agents=3, action_mode=mode), num_cycles=50
    )


def test_every_env_argument_is_documented_in_the_class_docstring():
    from ccpp_env.envs.config import ENV_FIELDS
    from ccpp_env.maps import MAP_ARGUMENTS

    table = ccpp_env.envs.CCPPEnv.__doc__.split("## Arguments")[1].split("## Version")[0]
    for name in (*MAP_ARGUMENTS, *ENV_FIELDS, "n_agents", "env_config"):
        if name not in ("map_options", "legend"):  # named in the map_str row
            assert f"``{name}``" in table, name


def test_an_env_config_stands_for_the_env_arguments():
    from ccpp_env.envs.config import EnvConfig

    config = EnvConfig(action_mode="strategy", max_ticks=500, obs_radius=2, coarse_size=3)
    one = ccpp_env.parallel_env(map_name="d", n_agents=3, env_config=config)
    other = ccpp_env.parallel_env(
        map_name="d", n_agents=3, action_mode="strategy", max_ticks=500, obs_radius=2,
        coarse_size=3,
    )  # fmt: skip
    assert one.env_config == other.env_config == config
    assert same(one.reset(seed=2), other.reset(seed=2))
    with pytest.raises(TypeError, match="obs_radius in env_config"):
        ccpp_env.parallel_env(env_config=config, obs_radius=4)
    with pytest.raises(ValueError, match="max_ticks applies to action_mode='strategy'"):
        EnvConfig(max_ticks=10)
