"""Shared-parameter MAPPO on the env through TorchRL 0.15's PettingZoo wrapper.

    python examples/torchrl_mappo.py [--iterations N] [--quick]

wraps ``ccpp_env.parallel_env(map_name="d", action_mode="strategy")`` in TorchRL's
``PettingZooWrapper`` (one group ``robot`` of 20 agents), checks its specs, and trains a masked
categorical policy (one MLP shared by the robots) with a centralised critic for a few
iterations of a ``Collector``. It asserts that the specs check passes, that every action taken
was legal under the env's mask, that the rollout crossed a 100-tick window (info ``D`` becomes
a positive number), and that the loss changed; then it prints the env steps/s of the
collector, of the bare wrapper and of a raw-env loop, each with the same number of steps (the
last two with random legal actions). Needs the ``clients`` venv (``requirements/clients.txt``);
runs in about 15 s on 2 CPU cores (the first run after an install compiles the env's numba
kernels, about a minute more).

The env is built with ``flat_observation=True``, so the wrapper reads the action mask from
``infos[agent]["action_mask"]``: with the mask in the observation too, TorchRL 0.15 drops it
from the observation only and fails on the info's copy (``TypeError: 'NoneType' object does
not support item assignment`` in ``PettingZooWrapper._reset``). TorchRL 0.15 has no
``SyncDataCollector``: its single-process collector is ``Collector``.
"""

import argparse
import math
import time

import numpy as np
import torch
from tensordict.nn import TensorDictModule
from torchrl.collectors import Collector
from torchrl.envs.libs.pettingzoo import PettingZooWrapper
from torchrl.envs.utils import check_env_specs
from torchrl.modules import MaskedCategorical, MultiAgentMLP, ProbabilisticActor
from torchrl.objectives import ClipPPOLoss, ValueEstimators

import ccpp_env

GROUP = "robot"  # TorchRL groups robot_0 .. robot_19 as "robot"
ENV_KWARGS = dict(map_name="d", action_mode="strategy", max_cycles=150, flat_observation=True)
FRAMES_PER_BATCH = 100  # env steps per iteration (each with all 20 robots)


def make_env(seed: int) -> PettingZooWrapper:
    return PettingZooWrapper(
        ccpp_env.parallel_env(**ENV_KWARGS),
        group_map=None,  # default: robot_i -> group "robot"
        use_mask=True,  # ("robot", "mask"): which robots are alive (all, until truncation)
        categorical_actions=True,
        done_on_any=True,  # all robots are truncated together anyway
        seed=seed,
    )


def make_actor_critic(env: PettingZooWrapper) -> tuple[ProbabilisticActor, TensorDictModule]:
    n_robots = len(env.group_map[GROUP])
    n_obs = env.observation_spec[GROUP, "observation"].shape[-1]
    n_actions = env.full_action_spec[GROUP, "action"].space.n
    logits = MultiAgentMLP(
        n_obs, n_actions, n_robots, centralized=False, share_params=True, depth=2, num_cells=64
    )
    actor = ProbabilisticActor(
        TensorDictModule(logits, in_keys=[(GROUP, "observation")], out_keys=[(GROUP, "logits")]),
        in_keys={"logits": (GROUP, "logits"), "mask": (GROUP, "action_mask")},
        out_keys=[(GROUP, "action")],
        spec=env.full_action_spec_unbatched[GROUP, "action"],
        distribution_class=MaskedCategorical,
        return_log_prob=True,
        log_prob_key=(GROUP, "action_log_prob"),
    )
    value = MultiAgentMLP(
        n_obs, 1, n_robots, centralized=True, share_params=True, depth=2, num_cells=64
    )
    critic = TensorDictModule(
        value, in_keys=[(GROUP, "observation")], out_keys=[(GROUP, "state_value")]
    )
    return actor, critic


def raw_env_steps_per_second(n_steps: int, seed: int) -> float:
    """Random legal actions on the bare ParallelEnv, reset when an episode ends."""
    env = ccpp_env.parallel_env(**ENV_KWARGS)
    rng = np.random.default_rng(seed)
    _, infos = env.reset(seed=seed)
    start = time.perf_counter()
    for _ in range(n_steps):
        actions = {a: rng.choice(np.flatnonzero(info["action_mask"])) for a, info in infos.items()}
        _, _, _, truncations, infos = env.step(actions)
        if any(truncations.values()):
            _, infos = env.reset()
    return n_steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=10)
    parser.add_argument("--quick", action="store_true", help="3 iterations")
    args = parser.parse_args()
    iterations = 3 if args.quick else args.iterations
    torch.manual_seed(0)
    torch.set_num_threads(1)  # tiny nets: a second intra-op thread costs 100x on 2 busy cores

    env = make_env(seed=0)
    check_env_specs(env)  # raises if the specs and the data disagree

    actor, critic = make_actor_critic(env)
    loss_module = ClipPPOLoss(actor, critic, entropy_coeff=0.01, normalize_advantage=False)
    loss_module.set_keys(
        reward=(GROUP, "reward"),
        action=(GROUP, "action"),
        sample_log_prob=(GROUP, "action_log_prob"),
        value=(GROUP, "state_value"),
        done=(GROUP, "done"),
        terminated=(GROUP, "terminated"),
    )
    loss_module.make_value_estimator(ValueEstimators.GAE, gamma=0.99, lmbda=0.95)
    optimizer = torch.optim.Adam(loss_module.parameters(), lr=3e-4)

    collector = Collector(
        env,
        actor,
        frames_per_batch=FRAMES_PER_BATCH,
        total_frames=FRAMES_PER_BATCH * iterations,
        auto_register_policy_transforms=False,  # a feed-forward policy needs no InitTracker
    )
    losses, collect_seconds, batches = [], 0.0, []
    started = time.perf_counter()
    for iteration, batch in enumerate(collector):
        collect_seconds += time.perf_counter() - started
        batches.append(batch)
        with torch.no_grad():
            loss_module.value_estimator(
                batch,
                params=loss_module.critic_network_params,
                target_params=loss_module.target_critic_network_params,
            )
        for _ in range(4):  # epochs over the whole batch
            terms = loss_module(batch)
            loss = terms["loss_objective"] + terms["loss_critic"] + terms["loss_entropy"]
            optimizer.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(loss_module.parameters(), 1.0)
            optimizer.step()
        losses.append(loss.item())
        tick = int(batch["next", GROUP, "info", "tick"].max())
        print(f"iteration {iteration}: loss {losses[-1]:.4f}, max tick in batch {tick}")
        collector.update_policy_weights_()
        started = time.perf_counter()
    collector.shutdown()

    data = torch.cat(batches)
    taken = data[GROUP, "action"].unsqueeze(-1)
    assert data[GROUP, "action_mask"].gather(-1, taken).all(), "an illegal action was taken"
    choices = int((data[GROUP, "action_mask"].sum(-1) > 1).sum())  # others may only NOOP
    assert choices > 0, "no robot had a choice"
    tick, d = data["next", GROUP, "info", "tick"], data["next", GROUP, "info", "D"]
    assert (tick > 100).any(), "the rollout never crossed a 100-tick window"
    closed = tick >= 100  # the first 100-tick window closes at tick 100
    assert (d[closed].isfinite() & (d[closed] > 0)).all(), "D is a number once a window closed"
    assert (d[~closed].isnan() | (d[~closed] == 0)).all(), "D has no value before the first window"
    assert data["next", "truncated"].any(), "no episode ended (max_cycles) during the run"
    assert losses[0] != losses[-1] and all(map(math.isfinite, losses)), losses

    print(
        f"{choices} robot decisions with a choice, all legal; first closed window: D = "
        f"{d[closed][0]:.2f}; env steps/s over {len(data)} steps:"
    )
    start = time.perf_counter()
    env.rollout(len(data), break_when_any_done=False)  # random actions within the mask
    rates = {
        "TorchRL Collector + policy": len(data) / collect_seconds,
        "TorchRL PettingZooWrapper alone": len(data) / (time.perf_counter() - start),
        "raw ParallelEnv": raw_env_steps_per_second(len(data), seed=0),
    }
    for name, rate in rates.items():
        print(f"  {name:32} {rate:7.0f}")


if __name__ == "__main__":
    main()
