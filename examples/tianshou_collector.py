"""The env in Tianshou 2.1: its PettingZoo wrapper, a vectorised Collector and a shared DQN.

    python examples/tianshou_collector.py [--quick]

wraps the AEC env ``ccpp_env.env(map_name="d", action_mode="strategy")`` in Tianshou's
``PettingZooEnv`` (one Tianshou step is one robot's turn; the 20 robots' turns make one
strategy-mode step of the env), collects with masked random policies
(``MARLRandomDiscreteMaskedOffPolicyAlgorithm``) from two ``DummyVectorEnv`` copies past a
100-tick window and an episode's end, and asserts that every action was legal under the mask
and that every info was stacked into one fixed-shape array per key. It then trains one DQN
shared by all robots (``MultiAgentOffPolicyAlgorithm`` with the same DQN for each robot) for
a few updates and prints its loss, and prints the Collector's steps/s against a raw AEC loop
with random legal actions. Needs the ``clients`` venv (``requirements/clients.txt``); runs in
about 20 s on 2 CPU cores (the first run after an install compiles the env's numba kernels,
about a minute more).

Tianshou reads the mask from the observation's ``action_mask`` only (as ``obs.mask``;
``infos[agent]["action_mask"]`` is stored but not used), so the env keeps its default Dict
observation: with ``flat_observation=True`` Tianshou would allow every action. Its
``obs_next`` of a robot's turn is the next robot's observation (its AEC wrapper steps one
agent at a time), so the DQN part shows the API working, not a sound learner.
"""

import argparse
import time

import numpy as np
import torch
from tianshou.algorithm import (
    DQN,
    MARLRandomDiscreteMaskedOffPolicyAlgorithm,
    MultiAgentOffPolicyAlgorithm,
)
from tianshou.algorithm.modelfree.dqn import DiscreteQLearningPolicy
from tianshou.algorithm.optim import AdamOptimizerFactory
from tianshou.data import Collector, VectorReplayBuffer
from tianshou.env import DummyVectorEnv
from tianshou.env.pettingzoo_env import PettingZooEnv
from tianshou.utils.net.common import Net
from tianshou.utils.torch_utils import policy_within_training_step

import ccpp_env

ENV_KWARGS = dict(map_name="d", action_mode="strategy", max_cycles=40)
N_ENVS = 2
N_ROBOTS = 20  # the env's default fleet
EPISODE_TURNS = ENV_KWARGS["max_cycles"] * N_ROBOTS  # Tianshou steps in one episode


def make_env() -> PettingZooEnv:
    return PettingZooEnv(ccpp_env.env(**ENV_KWARGS))


def random_collection(n_turns: int) -> tuple[VectorReplayBuffer, float]:
    """Masked random robots: the buffer of their turns and the Collector's steps/s."""
    env = make_env()
    random_robot = MARLRandomDiscreteMaskedOffPolicyAlgorithm(action_space=env.action_space)
    robots = MultiAgentOffPolicyAlgorithm(algorithms=[random_robot] * N_ROBOTS, env=env)
    envs = DummyVectorEnv([make_env] * N_ENVS)
    envs.seed(0)
    buffer = VectorReplayBuffer(n_turns + 1000, N_ENVS)
    collector = Collector(robots, envs, buffer)
    start = time.perf_counter()
    stats = collector.collect(n_step=n_turns, reset_before_collect=True)
    rate = stats.n_collected_steps / (time.perf_counter() - start)
    assert stats.n_collected_episodes >= 1, "no episode ended (max_cycles) during the collection"
    return buffer, rate


def check_turns(buffer: VectorReplayBuffer) -> None:
    data = buffer[buffer.sample_indices(0)]  # every stored turn
    mask, action = np.asarray(data.obs.mask), np.asarray(data.act)
    assert mask[np.arange(len(action)), action].all(), "an illegal action was taken"
    choices = int((mask.sum(axis=1) > 1).sum())  # turns of deciding robots (others only NOOP)
    assert choices > 0, "no robot had a choice"
    info = data.info
    for key in info.get_keys():  # each info key stacks into one numeric array, a row per turn
        value = np.asarray(info[key])
        assert value.dtype != object and len(value) == len(action), (key, value.dtype)
    assert np.asarray(info.action_mask).shape == (len(action), 7)
    assert info.tick.max() > 150 and info.window_closed.any(), "no 100-tick window closed"
    closed = info.tick >= 100  # the first window closes at tick 100
    assert np.isfinite(info.D[closed]).all() and (info.D[closed] > 0).all()
    print(
        f"{len(action)} turns ({choices} with a choice), all legal; ticks up to {info.tick.max()}"
    )
    print(f"info keys, one fixed-shape array each: {sorted(info.get_keys())}")


def raw_turns_per_second(n_turns: int) -> float:
    """Random legal actions on the bare AEC env, one agent's turn per step."""
    env, rng = ccpp_env.env(**ENV_KWARGS), np.random.default_rng(0)
    env.reset(seed=0)
    start, turns = time.perf_counter(), 0
    while turns < n_turns:
        observation, _, terminated, truncated, _ = env.last()
        if terminated or truncated:
            env.reset()
            continue
        env.step(rng.choice(np.flatnonzero(observation["action_mask"])))
        turns += 1
    return n_turns / (time.perf_counter() - start)


def dqn_losses(n_turns: int, n_updates: int) -> list[float]:
    """One DQN for every robot: collect, then update from the buffer; the mean loss per update."""
    env = make_env()
    n_obs = env.observation_space["observation"].shape[0]
    q_net = Net(state_shape=n_obs, action_shape=env.action_space.n, hidden_sizes=[64, 64])
    policy = DiscreteQLearningPolicy(model=q_net, action_space=env.action_space, eps_training=0.2)
    dqn = DQN(policy=policy, optim=AdamOptimizerFactory(lr=1e-3), target_update_freq=20)
    robots = MultiAgentOffPolicyAlgorithm(algorithms=[dqn] * N_ROBOTS, env=env)
    envs = DummyVectorEnv([make_env] * N_ENVS)
    envs.seed(1)
    buffer = VectorReplayBuffer(10 * n_turns, N_ENVS)
    collector = Collector(robots, envs, buffer, exploration_noise=True)
    collector.reset()
    losses = []
    with policy_within_training_step(robots.policy):
        collector.collect(n_step=n_turns)
        for _ in range(n_updates):
            stats = robots.update(buffer=buffer, sample_size=512)
            losses.append(float(np.mean(list(stats.get_loss_stats_dict().values()))))
    return losses


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer DQN updates")
    args = parser.parse_args()
    torch.manual_seed(0)
    torch.set_num_threads(1)  # tiny nets: a second intra-op thread costs 100x on 2 busy cores
    np.random.seed(0)

    n_turns = N_ENVS * (EPISODE_TURNS + 200)  # each copy ends an episode and starts another
    buffer, collector_rate = random_collection(n_turns)
    check_turns(buffer)
    raw_rate = raw_turns_per_second(n_turns)
    slowdown = raw_rate / collector_rate
    print(
        f"{n_turns} turns ({N_ROBOTS} make one env step): Collector {collector_rate:.0f} turns/s,"
    )
    print(f"raw AEC env {raw_rate:.0f} turns/s (the Collector is {slowdown:.1f}x slower)")

    losses = dqn_losses(n_turns=N_ENVS * EPISODE_TURNS // 2, n_updates=5 if args.quick else 20)
    assert all(np.isfinite(losses)) and losses[0] != losses[-1], losses
    print(f"shared DQN, {len(losses)} updates: loss {losses[0]:.4f} -> {losses[-1]:.4f}")


if __name__ == "__main__":
    main()
