"""The SB3 VecEnv over copies of the env: SB3's checks, seeding, truncation, masks, PPO."""

from __future__ import annotations

import numpy as np
import pytest

sb3 = pytest.importorskip("stable_baselines3")
from stable_baselines3.common.env_checker import check_env  # noqa: E402
from stable_baselines3.common.vec_env import VecCheckNan  # noqa: E402

import ccpp_env  # noqa: E402
from ccpp_env.vector import SingleAgentEnv, make_vec_env  # noqa: E402

SMALL = dict(map_name="d", n_agents=4, max_cycles=60)


def random_masked(venv, rng):
    masks = venv.action_masks()
    return np.array([rng.choice(np.flatnonzero(m)) for m in masks])


@pytest.mark.parametrize("mode", ["move", "strategy"])
def test_sb3_checks_pass(mode):
    check_env(SingleAgentEnv(map_name="d", action_mode=mode, max_cycles=30), warn=True)
    venv = VecCheckNan(make_vec_env(3, action_mode=mode, **SMALL), raise_exception=True)
    venv.seed(0)
    venv.reset()
    rng = np.random.default_rng(0)
    for _ in range(150):  # more than two episodes of every copy
        venv.step(random_masked(venv.venv, rng))


def rollout(seed, steps=80):
    venv = make_vec_env(3, **SMALL)
    venv.seed(seed)
    trace = [venv.reset()]
    rng = np.random.default_rng(1)
    for _ in range(steps):
        obs, rewards, dones, _ = venv.step(random_masked(venv, rng))
        trace += [obs, rewards, dones]
    return trace


def test_copies_differ_and_a_seed_repeats_the_run():
    first, again, other = rollout(5), rollout(5), rollout(6)
    assert all(np.array_equal(a, b) for a, b in zip(first, again, strict=True))
    assert not all(np.array_equal(a, b) for a, b in zip(first, other, strict=True))
    obs = first[-3].reshape(3, 4, -1)  # at tick 0 every copy looks alike: compare later
    assert not np.array_equal(obs[0], obs[1])  # copy 0 and copy 1 have other seeds


@pytest.mark.parametrize("mode", ["move", "strategy"])
def test_the_batched_step_equals_stepping_each_copy_on_its_own(mode):
    # One compiled call steps all copies; it must leave each copy exactly where its own
    # env.step would, across episode ends (max_cycles=60, 130 steps).
    venv = make_vec_env(3, action_mode=mode, **SMALL)
    venv.seed(11)
    obs = venv.reset()
    alone = [ccpp_env.parallel_env(action_mode=mode, **SMALL) for _ in range(3)]
    seeds = [np.random.SeedSequence(11 + k) for k in range(3)]

    def reset_alone(k):
        seed = int(seeds[k].spawn(1)[0].generate_state(1)[0])
        return alone[k].reset(seed=seed)[0]

    expected = [reset_alone(k) for k in range(3)]
    rng = np.random.default_rng(2)
    for _ in range(130):
        for k, env in enumerate(alone):
            for i, agent in enumerate(env.possible_agents):
                assert np.array_equal(obs[4 * k + i], expected[k][agent]["observation"])
                assert np.array_equal(venv.action_masks()[4 * k + i],
                                      expected[k][agent]["action_mask"].astype(bool))  # fmt: skip
        actions = random_masked(venv, rng)
        obs, rewards, dones, infos = venv.step(actions)
        for k, env in enumerate(alone):
            chosen = {a: int(actions[4 * k + i]) for i, a in enumerate(env.possible_agents)}
            expected[k], reward, _, truncation, info = env.step(chosen)
            for i, agent in enumerate(env.possible_agents):
                slot = 4 * k + i
                assert rewards[slot] == np.float32(reward[agent])
                assert dones[slot] == truncation[agent]
                mask = info[agent].pop("action_mask")
                assert np.array_equal(infos[slot]["action_mask"], mask)
                assert {key: infos[slot][key] for key in info[agent]} == info[agent]
            if truncation["robot_0"]:
                terminal = expected[k]["robot_0"]["observation"]
                assert np.array_equal(infos[4 * k]["terminal_observation"], terminal)
                expected[k] = reset_alone(k)


def test_time_limit_truncation_is_reported_the_sb3_way():
    venv = make_vec_env(2, map_name="d", n_agents=3, max_cycles=5)
    venv.seed(0)
    venv.reset()
    for _ in range(5):
        obs, _, dones, infos = venv.step(np.zeros(6, dtype=int))
    assert dones.all()
    for info, now in zip(infos, obs, strict=True):
        assert info["TimeLimit.truncated"] is True
        assert info["terminal_observation"].shape == now.shape
    assert venv.get_attr("tick") == [0] * 6  # every copy was reset
    assert venv.env_method("state", indices=[0])[0].shape == venv.envs[0].state_space.shape


def test_a_copy_reset_through_env_method_goes_on_in_the_batch():
    venv = make_vec_env(2, **SMALL)
    venv.seed(0)
    venv.reset()
    for _ in range(10):
        venv.step(np.zeros(8, dtype=int))
    venv.env_method("reset", seed=3, indices=[4])  # copy 1
    alone = ccpp_env.parallel_env(**SMALL)
    expected, _ = alone.reset(seed=3)
    obs, *_ = venv.step(np.zeros(8, dtype=int))
    expected, *_ = alone.step(dict.fromkeys(alone.agents, 0))
    assert venv.get_attr("tick") == [11] * 4 + [1] * 4
    np.testing.assert_array_equal(obs[4], expected["robot_0"]["observation"])


def test_masks_follow_each_slot():
    venv = make_vec_env(2, action_mode="strategy", **SMALL)
    venv.seed(0)
    venv.reset()
    masks = venv.action_masks()
    assert masks.shape == (8, 7) and masks.dtype == bool
    assert (masks[:, 1:5]).all()  # every robot decides at the start: any strategy


@pytest.mark.parametrize("mode", ["move", "strategy"])
def test_ppo_and_maskable_ppo_train_through_the_vec_env(mode):
    contrib = pytest.importorskip("sb3_contrib")
    venv = make_vec_env(2, action_mode=mode, **SMALL)
    algorithm = contrib.MaskablePPO if mode == "strategy" else sb3.PPO
    model = algorithm("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, seed=0,
                      device="cpu")  # fmt: skip
    model.learn(total_timesteps=512)
    assert model.num_timesteps >= 512


def test_a_reward_beyond_float32_is_held_at_its_limit_not_inf():
    # energy_weight=1e308 gives finite float64 rewards near -1e308: float32 made them -inf
    from ccpp_env.vector import FLOAT32_MAX

    venv = VecCheckNan(make_vec_env(2, energy_weight=1e308, **SMALL), raise_exception=True)
    venv.seed(0)
    venv.reset()
    rng, seen = np.random.default_rng(0), []
    for _ in range(20):
        _, rewards, _, _ = venv.step(random_masked(venv.venv, rng))
        seen.append(rewards)
    rewards = np.concatenate(seen)
    assert np.isfinite(rewards).all() and rewards.dtype == np.float32
    assert rewards.min() == np.float32(-FLOAT32_MAX)  # a robot that moved paid the price
