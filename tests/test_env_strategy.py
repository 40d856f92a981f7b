"""Strategy mode: who decides when, what the masks allow, how ticks and measures add up."""

from __future__ import annotations

import numpy as np
import pytest

import ccpp_env
from ccpp_env.planning.codes import Choice, Mode, Stat, Trip

WALLED = "#######\n#rr.gg#\n#.#B#r#\n#g....#\n#######"


def make(**kwargs):
    options = dict(map_str=WALLED, n_agents=3, max_ticks=3000, action_mode="strategy",
                   b_max=90.0, t_check=10, d_req=5.0)  # fmt: skip
    return ccpp_env.parallel_env(**{**options, **kwargs})


def test_every_robot_decides_at_the_start_and_only_deciders_may_choose():
    env = make()
    observations, infos = env.reset(seed=0)
    assert env.tick == 0 and infos["robot_0"]["ticks"] == 0
    for agent in env.agents:  # all at the full-battery base: strategies or WAIT, no RETURN
        assert observations[agent]["action_mask"].tolist() == [0, 1, 1, 1, 1, 0, 1]
    rng = np.random.default_rng(1)
    for _ in range(300):
        actions = {}
        for agent in env.agents:
            mask = observations[agent]["action_mask"]
            if not infos[agent]["deciding"]:
                assert mask.tolist() == [1, 0, 0, 0, 0, 0, 0]  # only the no-op
            actions[agent] = int(rng.choice(np.flatnonzero(mask)))
        observations, _, _, _, infos = env.step(actions)
        if not env.agents:
            break
        assert any(info["deciding"] for info in infos.values())  # a step ends at a decision


def test_ticks_in_infos_add_up_and_windows_are_reported_once():
    env = make(max_ticks=1234, info_windows=True)
    observations, _ = env.reset(seed=2)
    total, windows = 0, 0
    while env.agents:
        actions = {a: int(Choice.PGS) for a in env.agents}
        observations, _, _, _, infos = env.step(actions)
        total += infos["robot_0"]["ticks"]
        windows += len(infos["robot_0"]["windows"])
    assert total == env.tick == 1234 and windows == 12


def test_illegal_choices_are_no_ops_and_wait_rests_at_the_base():
    env = make()
    env.reset(seed=0)
    # RETURN at the full base is illegal: played as the no-op, the robot stays and asks again.
    _, _, _, _, infos = env.step({"robot_0": int(Choice.RETURN), "robot_1": 1, "robot_2": 1})
    planners = env.episode.fleet.planners
    assert env.world.agents[0].position == env.graph.base and infos["robot_0"]["deciding"]
    env.step({"robot_0": int(Choice.WAIT)})
    assert env.episode.fleet.stats[0, Stat.WAITS] == 1  # one Wait taken
    assert planners[0].mode == Mode.RESTING  # for T_wait = 20 ticks


def test_return_at_a_checkpoint_goes_home_and_charges():
    env = make(k_return=1.0)  # a checkpoint after every 10 ticks of moving
    observations, infos = env.reset(seed=3)
    returned = False
    while env.agents and not returned:
        actions = {}
        for i, agent in enumerate(env.possible_agents):
            checkpoint = infos[agent]["checkpoint"]
            assert not checkpoint or infos[agent]["deciding"]
            actions[agent] = int(Choice.RETURN if checkpoint else Choice.RS)
            returned |= bool(checkpoint and i == 0)
        observations, _, _, _, infos = env.step(actions)
    assert returned
    planner, stats = env.episode.fleet.planners[0], env.episode.fleet.stats[0]
    assert planner.trip_kind == Trip.HOME_RETURN and planner.target == env.graph.base
    assert stats[Stat.RETURNS] == 1
    channels = observations["robot_0"]["observation"]
    # On its way home, charging, or (the step runs to the next decision) charged already.
    assert channels[3] + channels[5] == 1.0 or stats[Stat.CHARGES] >= 1


@pytest.mark.parametrize("sequential", [False, True])
def test_strategy_mode_is_deterministic_under_a_seed(sequential):
    def run(seed):
        env = make(sequential_decisions=sequential, max_ticks=800)
        observations, _ = env.reset(seed=seed)
        rng = np.random.default_rng(0)
        trace = []
        while env.agents:
            actions = {
                a: int(rng.choice(np.flatnonzero(observations[a]["action_mask"])))
                for a in env.agents
            }
            observations, rewards, _, _, infos = env.step(actions)
            trace.append((env.tick, tuple(rewards.values()), infos["robot_0"]["dirt"]))
        return trace

    assert run(4) == run(4)
    assert run(4) != run(5)


def test_strategy_observations_stay_in_their_spaces_and_pickling_continues_identically():
    import pickle

    env = make(max_ticks=600)
    observations, _ = env.reset(seed=6)
    rng = np.random.default_rng(2)
    for _ in range(40):
        for agent in env.agents:
            assert env.observation_space(agent).contains(observations[agent])
        actions = {
            a: int(rng.choice(np.flatnonzero(observations[a]["action_mask"]))) for a in env.agents
        }
        observations, *_ = env.step(actions)
    assert env.state_space.contains(env.state())
    clone = pickle.loads(pickle.dumps(env))
    actions = {a: int(np.flatnonzero(observations[a]["action_mask"])[0]) for a in env.agents}
    first, second = env.step(actions), clone.step(actions)
    assert first[1] == second[1] and first[4]["robot_0"]["tick"] == second[4]["robot_0"]["tick"]
    for agent in env.agents:
        np.testing.assert_array_equal(
            first[0][agent]["observation"], second[0][agent]["observation"]
        )
