"""Shared-parameter PPO on the env: one network drives every robot.

``Recipe`` is a whole training run (env, algorithm, budget) as one frozen, validated config;
``default_recipe(action_mode)`` gives the documented default of each action mode: SB3's PPO
for ``move``, sb3-contrib's MaskablePPO for ``strategy`` (most robots may only NOOP at most
steps, and the mask says so). ``train(recipe, out)`` writes

- ``out/model.zip``: the trained model, which carries its recipe (``load_policy`` rebuilds
  the env it was trained for from it);
- ``out/checkpoints/model_<agent-steps>_steps.zip`` every ``checkpoint_every`` agent-steps
  and when interrupted; ``train`` on the same ``out`` resumes from the latest one;
- ``out/tensorboard/``: SB3's TensorBoard logs (episode reward, losses, fps);
- ``out/recipe.json``.
"""

from __future__ import annotations

import dataclasses
import json
import re
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ccpp_env.envs.parallel import ACTION_MODES, REWARDS
from ccpp_env.maps import MAP_NAMES

#: The algorithm of each action mode's default recipe.
ALGORITHMS = ("ppo", "maskable_ppo")
#: Recipe fields a resumed run may change (train longer, checkpoint more often).
RESUMABLE = ("total_timesteps", "checkpoint_every")


@dataclass(frozen=True)
class Recipe:
    """A shared-parameter PPO run. Agent-steps count one robot's step (slots x env steps)."""

    action_mode: str = "move"
    """``move`` (one action per robot and tick) or ``strategy`` (the paper's decisions)."""
    algorithm: str = "ppo"
    """``ppo`` (SB3) or ``maskable_ppo`` (sb3-contrib, uses the action masks)."""
    map: str = "b"
    """Paper map the robots train on."""
    n_agents: int = 20
    """Robots per env copy."""
    num_envs: int = 4
    """Env copies stepped together (K); a rollout holds n_steps x num_envs x n_agents steps."""
    episode_ticks: int = 5_000
    """Simulated ticks per episode of a copy (truncation). Episodes start clean: on map d
    (sum P = 0.046 per tick) an untended floor exceeds D_req = 110 after about 2,400 ticks, so
    shorter episodes teach robots to rest, and much longer ones spend most samples in floors
    too dirty to save, where only the energy price still differs between actions."""
    total_timesteps: int = 5_000_000
    """Training budget in agent-steps."""
    learning_rate: float = 3e-4
    """Adam step size."""
    n_steps: int = 64
    """Env steps per slot in each rollout."""
    batch_size: int = 1_024
    """Minibatch size in agent-steps."""
    n_epochs: int = 4
    """Passes over each rollout."""
    gamma: float = 0.99
    """Discount per env step."""
    gae_lambda: float = 0.95
    """GAE lambda."""
    clip_range: float = 0.2
    """PPO clipping."""
    ent_coef: float = 0.05
    """Entropy bonus."""
    vf_coef: float = 0.5
    """Value loss weight."""
    hidden: int = 128
    """Units per hidden layer of the policy and value networks."""
    layers: int = 2
    """Hidden layers."""
    normalize_reward: bool = False
    """Scale rewards by a running estimate of the return's spread (SB3's VecNormalize)."""
    obs_radius: int = 3
    """Radius of the robot's local observation window."""
    coarse_size: int = 4
    """Side of the coarse map of the whole floor in the observation."""
    reward: str = "paper"
    """Reward of the env: ``paper``, ``dirt`` or ``dirt_energy``."""
    energy_weight: float = 0.01
    """Price of one unit of energy in the reward."""
    requirement_penalty: float = 1.0
    """Penalty per unit of max(0, D_t / D_req - 1) in the ``paper`` reward."""
    team_reward: bool = True
    """Every robot is paid the fleet's mean reward (the env's ``team_reward``). With its own
    reward a robot's energy outweighs its share of the requirement penalty: on map d the
    robots of such a run learned to stand still (C = 0, D = 8-9 D_req over 30,000 ticks)."""
    initial_battery: str = "staggered"
    """``staggered`` (b^i(0) = B_max (n - i) / n: episodes start near the fleet's steady duty
    cycle) or ``full`` (the paper's start: every robot leaves and charges at once)."""
    checkpoint_every: int = 500_000
    """Agent-steps between checkpoints."""
    seed: int = 0
    """Seed of the networks, the sampling and the env copies."""

    def __post_init__(self) -> None:
        choices = {
            "action_mode": ACTION_MODES, "algorithm": ALGORITHMS, "map": MAP_NAMES,
            "reward": REWARDS, "initial_battery": ("staggered", "full"),
        }  # fmt: skip
        for name, allowed in choices.items():
            if getattr(self, name) not in allowed:
                raise ValueError(
                    f"{name}={getattr(self, name)!r} is not valid; choose one of "
                    f"{', '.join(allowed)}"
                )
        positive = (
            "n_agents", "num_envs", "episode_ticks", "total_timesteps", "n_steps", "batch_size",
            "n_epochs", "hidden", "layers", "obs_radius", "coarse_size", "checkpoint_every",
        )  # fmt: skip
        for name in positive:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name}={value!r} is not valid; it must be an integer >= 1")
        for name, low, high in (
            ("learning_rate", 0.0, None), ("gamma", 0.0, 1.0), ("gae_lambda", 0.0, 1.0),
            ("clip_range", 0.0, None), ("ent_coef", None, None), ("vf_coef", 0.0, None),
            ("energy_weight", None, None), ("requirement_penalty", None, None),
        ):  # fmt: skip
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"{name}={value!r} is not valid; it must be a number")
            if (low is not None and not value > low) or (high is not None and value > high):
                bounds = f"> {low}" + (f" and <= {high}" if high is not None else "")
                raise ValueError(f"{name}={value!r} is not valid; it must be {bounds}")
        for name in ("energy_weight", "requirement_penalty", "ent_coef"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name}={getattr(self, name)!r} is not valid; it must be >= 0")
        if self.action_mode == "strategy" and self.algorithm == "ppo":
            raise ValueError(
                "algorithm='ppo' is not valid with action_mode='strategy': most robots may only "
                "NOOP at most steps, which only maskable_ppo knows; use algorithm='maskable_ppo'"
            )
        if self.batch_size > self.rollout_size:
            raise ValueError(
                f"batch_size={self.batch_size} is not valid; it must be at most the rollout "
                f"size n_steps x num_envs x n_agents = {self.rollout_size}"
            )

    @property
    def rollout_size(self) -> int:
        """Agent-steps per rollout."""
        return self.n_steps * self.num_envs * self.n_agents

    def env_kwargs(self) -> dict[str, Any]:
        """Arguments of ``parallel_env`` / ``make_vec_env`` for this recipe's env."""
        length = (
            {"max_cycles": self.episode_ticks}
            if self.action_mode == "move"
            else {"max_ticks": self.episode_ticks, "max_cycles": 2**62}
        )
        return {
            "map_name": self.map, "n_agents": self.n_agents, "action_mode": self.action_mode,
            **length, "obs_radius": self.obs_radius,
            "coarse_size": self.coarse_size, "reward": self.reward,
            "energy_weight": self.energy_weight, "requirement_penalty": self.requirement_penalty,
            "initial_battery": self.initial_battery, "team_reward": self.team_reward,
        }  # fmt: skip

    def as_dict(self) -> dict[str, Any]:
        """The recipe as plain values (what ``recipe.json`` and the model hold)."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> Recipe:
        """The recipe of ``as_dict``; unknown keys are an error."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - names)
        if unknown:
            raise ValueError(f"unknown recipe field(s) {', '.join(unknown)}")
        return cls(**values)


def default_recipe(action_mode: str = "move", **changes: Any) -> Recipe:
    """The documented default recipe of ``action_mode``, with ``changes``.

    ``move``: PPO, 4 copies x 20 robots, episodes of 5,000 ticks, rollouts of 64 steps (5,120
    agent-steps), minibatches of 1,024, 4 epochs, gamma 0.99, entropy 0.05, the team reward,
    5 M agent-steps. ``strategy``: MaskablePPO, otherwise the same, 3 M agent-steps.
    ``docs/learning.md`` gives the measurements behind each choice.
    """
    if action_mode not in ACTION_MODES:
        raise ValueError(
            f"action_mode={action_mode!r} is not valid; choose one of {', '.join(ACTION_MODES)}"
        )
    base: dict[str, Any] = {"action_mode": action_mode}
    if action_mode == "strategy":
        base.update(algorithm="maskable_ppo", total_timesteps=3_000_000)
    return Recipe(**{**base, **changes})


def _algorithm_class(name: str) -> Any:
    if name == "maskable_ppo":
        from sb3_contrib import MaskablePPO

        return MaskablePPO
    from stable_baselines3 import PPO

    return PPO


def _latest_checkpoint(out: Path) -> Path | None:
    found = []
    for path in (out / "checkpoints").glob("model_*_steps.zip"):
        match = re.fullmatch(r"model_(\d+)_steps\.zip", path.name)
        if match:
            found.append((int(match.group(1)), path))
    return max(found)[1] if found else None


def _steps_of(checkpoint: Path) -> int:
    return int(checkpoint.name.split("_")[1])


def _tensorboard_dir(out: Path) -> str | None:
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        return None
    return str(out / "tensorboard")


def make_training_env(recipe: Recipe, normalizer: Path | None = None) -> Any:
    """The recipe's vector env: K copies, episode statistics, normalised rewards if asked.

    ``normalizer``: a saved ``VecNormalize`` whose running statistics to continue.
    """
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from ccpp_env.vector import make_vec_env

    venv: Any = VecMonitor(make_vec_env(recipe.num_envs, **recipe.env_kwargs()))
    if not recipe.normalize_reward:
        return venv
    if normalizer is not None and normalizer.exists():
        return VecNormalize.load(str(normalizer), venv)
    return VecNormalize(venv, norm_obs=False, norm_reward=True, gamma=recipe.gamma)


def build_model(
    recipe: Recipe, venv: Any, tensorboard_log: str | None = None, verbose: int = 0
) -> Any:
    """A fresh PPO or MaskablePPO model of ``recipe`` on ``venv`` (networks of the recipe)."""
    arch = [recipe.hidden] * recipe.layers
    return _algorithm_class(recipe.algorithm)(
        "MlpPolicy", venv, learning_rate=recipe.learning_rate, n_steps=recipe.n_steps,
        batch_size=recipe.batch_size, n_epochs=recipe.n_epochs, gamma=recipe.gamma,
        gae_lambda=recipe.gae_lambda, clip_range=recipe.clip_range, ent_coef=recipe.ent_coef,
        vf_coef=recipe.vf_coef, policy_kwargs={"net_arch": {"pi": arch, "vf": arch}},
        tensorboard_log=tensorboard_log, seed=recipe.seed, device="cpu", verbose=verbose,
    )  # fmt: skip


def _progress_callback() -> Any:
    from stable_baselines3.common.callbacks import BaseCallback

    class Progress(BaseCallback):
        """The agent-steps the network has learned from, and the training wall time so far.

        ``steps`` is ``num_timesteps`` at the start of the open rollout; the model's
        ``ccpp_training_seconds`` (saved with it) grows at every rollout's end.
        """

        steps = 0

        def _on_training_start(self) -> None:
            self.base = getattr(self.model, "ccpp_training_seconds", 0.0)
            self.start = time.perf_counter()

        def _on_rollout_start(self) -> None:
            self.steps = self.model.num_timesteps

        def _on_rollout_end(self) -> None:
            seconds = self.base + time.perf_counter() - self.start
            self.model.ccpp_training_seconds = seconds  # type: ignore[attr-defined]

        def _on_step(self) -> bool:
            return True

    return Progress()


def _save(model: Any, venv: Any, out: Path, steps: int, normalize: bool) -> None:
    model.save(out / "checkpoints" / f"model_{steps}_steps.zip")
    if normalize:
        venv.save(str(out / "checkpoints" / f"model_vecnormalize_{steps}_steps.pkl"))


def train(recipe: Recipe, out: str | Path, *, resume: bool = True, verbose: int = 0) -> Path:
    """Train ``recipe`` and write ``out/model.zip`` (see the module docstring).

    With ``resume`` (default) a run whose checkpoints are in ``out`` continues from the latest
    one; its recipe must be the same but for ``RESUMABLE`` fields (a larger budget trains on).
    An interrupted run (Ctrl-C) saves a checkpoint first.

    Returns:
        The path of ``model.zip``.

    Raises:
        ValueError: if ``out`` holds a run of another recipe.
    """
    from stable_baselines3.common.callbacks import CheckpointCallback

    out = Path(out)
    (out / "checkpoints").mkdir(parents=True, exist_ok=True)
    recipe_file = out / "recipe.json"
    if recipe_file.exists():
        stored = Recipe.from_dict(json.loads(recipe_file.read_text())).as_dict()
        changed = sorted(
            k for k, v in recipe.as_dict().items() if stored[k] != v and k not in RESUMABLE
        )
        if changed and resume:
            raise ValueError(
                f"out={str(out)!r} holds a run of another recipe (differs in "
                f"{', '.join(changed)}); use a new --out or resume=False"
            )
    recipe_file.write_text(json.dumps(recipe.as_dict(), indent=2) + "\n")
    algorithm = _algorithm_class(recipe.algorithm)
    latest = _latest_checkpoint(out) if resume else None
    path = out / "model.zip"
    if latest is not None and path.exists() and _steps_of(latest) >= recipe.total_timesteps:
        return path  # finished before
    normalizer = None
    if latest is not None:
        normalizer = latest.with_name(latest.name.replace("model_", "model_vecnormalize_"))
        normalizer = normalizer.with_suffix(".pkl")
    venv = make_training_env(recipe, normalizer)
    if latest is not None:
        model = algorithm.load(latest, env=venv, device="cpu")
        model.set_random_seed(recipe.seed + model.num_timesteps)
    else:
        model = build_model(recipe, venv, tensorboard_log=_tensorboard_dir(out), verbose=verbose)
    model.ccpp_recipe = recipe.as_dict()  # saved with every checkpoint and the model
    checkpoints = CheckpointCallback(
        save_freq=max(recipe.checkpoint_every // venv.num_envs, 1),
        save_path=str(out / "checkpoints"),
        name_prefix="model",
        save_vecnormalize=True,
    )
    progress = _progress_callback()
    try:
        model.learn(
            max(recipe.total_timesteps - model.num_timesteps, 0), callback=[checkpoints, progress],
            reset_num_timesteps=latest is None, tb_log_name=recipe.algorithm,
        )  # fmt: skip
        _save(model, venv, out, model.num_timesteps, recipe.normalize_reward)  # resumable
    except KeyboardInterrupt:  # keep every finished update; the open rollout is dropped
        model.num_timesteps = progress.steps
        _save(model, venv, out, progress.steps, recipe.normalize_reward)
        raise
    finally:
        venv.close()
    model.save(path)
    return path


class LearnedPolicy:
    """A trained model acting for every robot of ``parallel_env`` (shared parameters).

    Args:
        model: an SB3 PPO or sb3-contrib MaskablePPO model trained by ``train``.
        deterministic: take the most likely action instead of sampling (the default samples,
            as in training: a shared deterministic policy sends every robot that sees alike
            the same way).
    """

    def __init__(self, model: Any, deterministic: bool = False) -> None:
        if not hasattr(model, "ccpp_recipe"):
            raise ValueError("the model carries no ccpp recipe: train it with baselines.learning")
        self.model = model
        self.recipe = Recipe.from_dict(model.ccpp_recipe)
        self.deterministic = deterministic
        self.masked = self.recipe.algorithm == "maskable_ppo"
        self._agents: list[str] = []

    def env_kwargs(self, **changes: Any) -> dict[str, Any]:
        """Arguments of ``parallel_env`` for the env the model was trained on, with changes."""
        return {**self.recipe.env_kwargs(), **changes}

    def make_env(self, **changes: Any) -> Any:
        """``parallel_env(**self.env_kwargs(**changes))``."""
        import ccpp_env

        return ccpp_env.parallel_env(**self.env_kwargs(**changes))

    def reset(self, env: Any) -> None:
        """Check that ``env`` gives the observations the model was trained on."""
        space = env.observation_space(env.possible_agents[0])
        box = space["observation"] if hasattr(space, "spaces") else space
        expected = self.model.observation_space.shape
        if box.shape != expected:
            raise ValueError(
                f"the env's observations have shape {box.shape}, the model's {expected}: make "
                f"the env with obs_radius={self.recipe.obs_radius}, "
                f"coarse_size={self.recipe.coarse_size} (policy.make_env() does)"
            )
        if env.action_mode != self.recipe.action_mode:
            raise ValueError(
                f"the env has action_mode={env.action_mode!r}, the model was trained for "
                f"{self.recipe.action_mode!r}"
            )
        self._agents = list(env.possible_agents)

    def act(self, observations: dict[str, Any]) -> dict[str, int]:
        """One action per robot from ``parallel_env``'s observations (with action masks)."""
        agents = [a for a in self._agents if a in observations] or list(observations)
        obs = np.stack([observations[a]["observation"] for a in agents])
        masks = np.stack([observations[a]["action_mask"] for a in agents]).astype(bool)
        import torch

        policy = self.model.policy
        with torch.no_grad():  # the policy's own forward pass, without predict's checks
            tensor = torch.as_tensor(obs, device=policy.device)
            if self.masked:
                chosen = policy._predict(tensor, self.deterministic, action_masks=masks)
            else:
                chosen = policy._predict(tensor, self.deterministic)
        actions = chosen.cpu().numpy()
        return {a: int(action) for a, action in zip(agents, actions, strict=True)}


def load_policy(path: str | Path, deterministic: bool = False) -> LearnedPolicy:
    """The policy in ``path`` (a ``model.zip`` written by ``train``), ready for ``parallel_env``.

    Example: ``policy = load_policy("runs/ppo/model.zip"); env = policy.make_env();
    obs, _ = env.reset(seed=0); policy.reset(env); env.step(policy.act(obs))``.
    """
    import zipfile

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"path={str(path)!r} is not a file")
    with zipfile.ZipFile(path) as archive:
        data = json.loads(archive.read("data"))
    recipe = data.get("ccpp_recipe")
    if recipe is None:
        raise ValueError(f"{path} carries no ccpp recipe: train it with baselines.learning")
    algorithm = _algorithm_class(recipe["algorithm"])
    return LearnedPolicy(algorithm.load(path, device="cpu"), deterministic)
