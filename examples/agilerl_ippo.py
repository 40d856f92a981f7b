"""AgileRL 2.58 IPPO on the env through AgileRL's PettingZoo vector env, a few updates.

    /work/venvs/agilerl/bin/python examples/agilerl_ippo.py

needs the agilerl venv (``requirements/agilerl.txt``: AgileRL pins pettingzoo<1.27 and
tensordict==0.13.0, and imports ``peft`` without declaring it). ``AsyncPettingZooVecEnv`` runs
copies of ``ccpp_env.parallel_env`` in worker processes; IPPO reads the legal actions from
``infos[agent]["action_mask"]`` (AgileRL refuses a mask inside the observation, hence
``flat_observation=True``). All robots share one actor and critic (group ``robot``). The loop
is AgileRL's ``train_multi_agent_on_policy`` without its evolution, with episode ends kept in
the stored dones (the trainer's are zeroed in every copy when one copy's episode ends). It
checks that every action was legal and that the loss changed, and prints the loop's throughput
beside the vector env's and the raw env's.

AgileRL 2.58 limits this example works around or leaves: ``IPPO.extract_action_masks`` raises
on numpy masks (``MaskedIPPO`` below stacks them itself); ``IPPO.learn`` scores the stored
actions under the unmasked policy (the rollout keeps no masks), so its PPO ratio is biased
wherever the mask removed actions; the vector env resets a finished copy in its worker and
returns the next episode's first observation, so a truncation is learned as a termination.
"""

import time

import numpy as np
import torch
from agilerl.algorithms import IPPO
from agilerl.vector.pz_async_vec_env import AsyncPettingZooVecEnv
from typing_extensions import override

import ccpp_env

ENV_KWARGS = {"map_name": "d", "n_agents": 4, "max_cycles": 100, "flat_observation": True}


class MaskedIPPO(IPPO):
    """IPPO whose mask check takes numpy masks: 2.58's ``None in masks`` raises on them."""

    @override
    def extract_action_masks(self, infos):
        masks = {group: [] for group in self.observation_space}
        for agent_id in self.agent_ids:  # infos also holds the vector env's "_robot_0" flags
            masks[self.get_group_id(agent_id)].append(infos[agent_id]["action_mask"])
        return {group: torch.as_tensor(np.array(m)) for group, m in masks.items()}


def make_env():
    return ccpp_env.parallel_env(**ENV_KWARGS)


def legal(infos, actions):
    """Whether every robot's action in every env copy is marked legal by its mask."""
    return all(
        infos[a]["action_mask"][np.arange(len(act)), act.astype(int)].all()
        for a, act in actions.items()
    )


def raw_steps_per_second(steps=2000):
    env, rng = make_env(), np.random.default_rng(0)
    _, infos = env.reset(seed=0)
    start = time.perf_counter()
    for _ in range(steps):
        if not env.agents:
            _, infos = env.reset()
        actions = {a: rng.choice(np.flatnonzero(infos[a]["action_mask"])) for a in env.agents}
        _, _, _, _, infos = env.step(actions)
    return steps / (time.perf_counter() - start)


def main(num_envs=2, steps_per_update=100, updates=4):
    torch.manual_seed(0)
    np.random.seed(0)  # IPPO.learn shuffles its minibatches with numpy's global generator
    torch.set_num_threads(1)  # tiny tensors: a second thread only waits (100x slower when busy)
    vec_env = AsyncPettingZooVecEnv([make_env] * num_envs)
    ids = vec_env.agents
    agent = MaskedIPPO(
        observation_spaces=[vec_env.single_observation_space(a) for a in ids],
        action_spaces=[vec_env.single_action_space(a) for a in ids],
        agent_ids=ids, net_config={"encoder_config": {"hidden_size": [64, 64]}},
        batch_size=128, lr=3e-4, update_epochs=4, device="cpu",
    )  # fmt: skip
    actor_before = torch.nn.utils.parameters_to_vector(agent.actors["robot"].parameters()).clone()
    obs, infos = vec_env.reset(seed=0)
    done = {a: np.zeros(num_envs) for a in ids}
    losses, returns, collect_seconds = [], [], 0.0
    for _ in range(updates):
        fields = ("states", "actions", "log_probs", "rewards", "dones", "values")
        rollout = {field: {a: [] for a in ids} for field in fields}
        start = time.perf_counter()
        for _ in range(steps_per_update):
            action, log_prob, _, value = agent.get_action(obs=obs, infos=infos)
            assert legal(infos, action), "IPPO chose an action its mask forbids"
            next_obs, reward, term, trunc, infos = vec_env.step(action)
            for field, data in zip(
                fields, (obs, action, log_prob, reward, done, value), strict=True
            ):
                for a in ids:
                    rollout[field][a].append(data[a])
            obs, done = next_obs, {a: np.logical_or(term[a], trunc[a]) * 1.0 for a in ids}
        collect_seconds += time.perf_counter() - start
        returns.append(np.sum([rollout["rewards"][a] for a in ids]) / num_envs)
        loss = agent.learn((*rollout.values(), obs, done))
        losses.append(loss["robot"])
    vec_env.close()

    assert len(losses) == updates and np.isfinite(losses).all(), losses
    assert np.ptp(losses) > 0, f"the loss never changed: {losses}"
    actor_after = torch.nn.utils.parameters_to_vector(agent.actors["robot"].parameters())
    assert not torch.equal(actor_before, actor_after), "learn() left the actor unchanged"
    steps = updates * steps_per_update * num_envs
    print("fleet return per env copy and update:", np.round(returns, 2))
    print("IPPO loss per update:", np.round(losses, 5))
    print(f"IPPO loop: {steps} env steps in {collect_seconds:.1f} s of collection"
          f" = {steps / collect_seconds:.0f} steps/s ({num_envs} worker processes)")  # fmt: skip

    vec_env, rng = AsyncPettingZooVecEnv([make_env] * num_envs), np.random.default_rng(0)
    _, infos = vec_env.reset(seed=1)
    start = time.perf_counter()
    for _ in range(500):
        masks = {a: infos[a]["action_mask"] for a in ids}
        actions = {
            a: np.array([rng.choice(np.flatnonzero(r)) for r in m]) for a, m in masks.items()
        }
        _, _, _, _, infos = vec_env.step(actions)
    rate = 500 * num_envs / (time.perf_counter() - start)
    print(f"AsyncPettingZooVecEnv, random legal actions: {rate:.0f} steps/s")
    vec_env.close()
    print(f"raw env, random legal actions: {raw_steps_per_second():.0f} steps/s")


if __name__ == "__main__":
    main()
