"""The env as a BenchMARL task, and a short MAPPO experiment on it (BenchMARL 1.5).

    /work/venvs/benchmarl/bin/python examples/benchmarl_task.py

needs the benchmarl venv (``requirements/benchmarl.txt``: BenchMARL pins torchrl<0.12, which
the main project does not). ``CCPPTask.CCPP.get_task(config)`` builds a ``TaskClass`` like
BenchMARL's own PettingZoo tasks: torchrl's ``PettingZooWrapper`` around
``ccpp_env.parallel_env``, one group ``robot`` of shared-parameter agents, the action mask from
``infos[agent]["action_mask"]`` and the episode length from ``max_cycles``. The experiment
runs a few MAPPO iterations on CPU with no loggers, checks that every action it played was
legal, that losses and returns were recorded and changed, and prints its throughput beside
the raw env's and the torchrl-wrapped env's.
"""

import shutil
import tempfile
import time

import numpy as np
import torch
from benchmarl.algorithms import MappoConfig
from benchmarl.environments import PettingZooClass, Task
from benchmarl.experiment import Callback, Experiment, ExperimentConfig
from benchmarl.models.mlp import MlpConfig
from torchrl.envs.libs.pettingzoo import PettingZooWrapper
from typing_extensions import override

import ccpp_env


class CCPPClass(PettingZooClass):
    """The task: specs, group map and action mask as in BenchMARL's PettingZoo tasks."""

    @override
    def get_env_fun(self, num_envs, continuous_actions, seed, device):
        # Flat observations: torchrl takes the mask from the infos (with a Dict observation
        # it finds the mask twice and fails on the copy left in the infos).
        config = {**self.config, "flat_observation": True}
        return lambda: PettingZooWrapper(
            ccpp_env.parallel_env(**config), categorical_actions=True, seed=seed, device=device
        )

    @override
    def supports_continuous_actions(self):
        return False

    @override
    def supports_discrete_actions(self):
        return True

    @override
    def has_state(self):
        return False  # state() is 2 H W + 3 n floats: MAPPO's critic reads all observations

    @override
    def has_render(self, env):
        return False

    @staticmethod
    @override
    def log_info(batch):
        info = batch.get(("next", "robot", "info"))
        closed = info.get("window_count") > 0  # D is 0.0 until the first window closes
        return {"collection/ccpp/D": float(info.get("D")[closed].mean())} if closed.any() else {}

    @staticmethod
    @override
    def env_name():
        return "ccpp"


class CCPPTask(Task):
    """BenchMARL's task enum; ``get_task(config)`` takes ``ccpp_env.parallel_env``'s kwargs."""

    CCPP = None

    @staticmethod
    @override
    def associated_class():
        return CCPPClass


class Record(Callback):
    """Keeps each iteration's mean return, losses and whether its actions were legal."""

    def __init__(self):
        super().__init__()
        self.returns, self.losses, self.illegal = [], [], 0

    @override
    def on_batch_collected(self, batch):
        self.returns.append(self.experiment.mean_return)
        mask, action = batch.get(("robot", "action_mask")), batch.get(("robot", "action"))
        self.illegal += int((~mask.gather(-1, action.unsqueeze(-1))).sum())

    @override
    def on_train_end(self, training_td, group):
        keys = ("loss_objective", "loss_critic", "loss_entropy")
        self.losses.append([float(training_td.get(k).mean()) for k in keys])


def raw_steps_per_second(env_kwargs, steps=2000):
    env, rng = ccpp_env.parallel_env(**env_kwargs, flat_observation=True), np.random.default_rng(0)
    _, infos = env.reset(seed=0)
    start = time.perf_counter()
    for _ in range(steps):
        if not env.agents:
            _, infos = env.reset()
        actions = {a: rng.choice(np.flatnonzero(infos[a]["action_mask"])) for a in env.agents}
        _, _, _, _, infos = env.step(actions)
    return steps / (time.perf_counter() - start)


def main():
    torch.manual_seed(0)
    torch.set_num_threads(1)  # tiny tensors: a second thread only waits (100x slower when busy)
    env_kwargs = {"map_name": "d", "n_agents": 4, "max_cycles": 100}
    task = CCPPTask.CCPP.get_task(config=dict(env_kwargs))
    config = ExperimentConfig.get_from_yaml()
    frames, iterations = 800, 5
    config.__dict__.update(
        sampling_device="cpu", train_device="cpu", buffer_device="cpu", loggers=[],
        create_json=False, render=False, evaluation=False, checkpoint_at_end=False,
        on_policy_collected_frames_per_batch=frames, on_policy_n_envs_per_worker=2,
        on_policy_n_minibatch_iters=4, on_policy_minibatch_size=200,
        max_n_iters=iterations, max_n_frames=None, lr=3e-4,
        save_folder=tempfile.mkdtemp(prefix="benchmarl_ccpp_"),
    )  # fmt: skip
    model = MlpConfig(num_cells=[64, 64], layer_class=torch.nn.Linear,
                      activation_class=torch.nn.Tanh)  # fmt: skip
    algorithm = MappoConfig.get_from_yaml()
    algorithm.entropy_coef = 0.01  # the yaml's 0 leaves loss_entropy at 0
    record = Record()
    experiment = Experiment(task=task, algorithm_config=algorithm,
                            model_config=model, critic_model_config=model, seed=0,
                            config=config, callbacks=[record])  # fmt: skip
    start = time.perf_counter()
    experiment.run()
    seconds = time.perf_counter() - start
    shutil.rmtree(config.save_folder)  # only config.pkl: no loggers, no checkpoints

    assert experiment.n_iters_performed == iterations, experiment.n_iters_performed
    assert experiment.total_frames == frames * iterations, experiment.total_frames
    assert record.illegal == 0, f"{record.illegal} illegal actions played"
    losses = np.array(record.losses)
    assert losses.shape == (iterations, 3) and np.isfinite(losses).all(), losses
    assert np.ptp(losses, axis=0).min() > 0, f"a loss never changed: {losses}"
    returns = np.array(record.returns)
    assert np.isfinite(returns).all() and np.ptp(returns) > 0, returns
    print("mean return per iteration:", np.round(returns, 3))
    print("losses (objective, critic, entropy) per iteration:\n", np.round(losses, 4))

    wrapped = task.get_env_fun(1, False, 0, "cpu")()
    start = time.perf_counter()
    wrapped.rollout(1000, break_when_any_done=False)  # random legal actions
    wrapped_rate = 1000 / (time.perf_counter() - start)
    print(
        f"MAPPO: {iterations} iterations, {experiment.total_frames} frames in {seconds:.1f} s"
        f" = {experiment.total_frames / seconds:.0f} frames/s (collection and training)"
    )
    print(f"torchrl PettingZooWrapper, random actions: {wrapped_rate:.0f} steps/s")
    print(f"raw env, random legal actions: {raw_steps_per_second(env_kwargs):.0f} steps/s"
          f" (a frame is one env step of {env_kwargs['n_agents']} robots)")  # fmt: skip


if __name__ == "__main__":
    main()
