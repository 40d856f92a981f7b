"""Shared-parameter PPO on the env: one network drives every robot.

``train(recipe, out)`` trains a ``baselines.recipes.Recipe`` and writes

- ``out/model.zip``: the trained model, which carries its recipe (``load_policy`` rebuilds
  the env it was trained for from it);
- ``out/checkpoints/model_<agent-steps>_steps.zip`` every ``checkpoint_every`` agent-steps
  and when interrupted; ``train`` on the same ``out`` resumes from the latest one;
- ``out/tensorboard/``: SB3's TensorBoard logs (episode reward, losses, fps);
- ``out/recipe.json``;
- with a ``cost_budget`` (Lagrangian PPO, ``baselines.lagrangian``), ``out/learning_curve.csv``.

``load_policy(path)`` turns a ``model.zip`` into a ``LearnedPolicy`` that acts for every
robot of ``parallel_env``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from baselines.lagrangian import lagrangian_env, multiplier_callback
from baselines.recipes import RESUMABLE, Recipe, default_recipe
from baselines.safe_load import model_data, model_objects
from ccpp_env.config import ModelConfig
from ccpp_env.envs.config import ENV_FIELDS
from ccpp_env.extras import DependencyNotInstalled
from ccpp_env.maps import get_map


class MissingExtraError(DependencyNotInstalled):
    """An optional dependency of the learning side is not installed."""


def _algorithm_class(name: str) -> Any:
    try:
        import sb3_contrib  # noqa: F401
        import stable_baselines3  # noqa: F401
    except ImportError as error:
        raise MissingExtraError(
            f"training and loading models need the train extra ({error.name} is missing): "
            "pip install 'ccpp-env[train]'"
        ) from error
    if name == "maskable_ppo":
        from sb3_contrib import MaskablePPO

        return MaskablePPO
    from stable_baselines3 import PPO

    return PPO


def _checkpoint(out: Path, steps: int) -> tuple[Path, Path]:
    """The model and the reward normaliser's file of the checkpoint at ``steps`` agent-steps.

    The model's name is that of SB3's ``CheckpointCallback(name_prefix="model")``; the
    normaliser's statistics are JSON (``save_normalizer``), not SB3's pickle.
    """
    folder = out / "checkpoints"
    return folder / f"model_{steps}_steps.zip", folder / f"model_vecnormalize_{steps}_steps.json"


def save_normalizer(venv: Any, path: Path) -> None:
    """The running reward statistics of a ``VecNormalize`` (reward only) as JSON."""
    rms = venv.ret_rms
    state = {"mean": float(rms.mean), "var": float(rms.var), "count": float(rms.count),
             "returns": np.asarray(venv.returns, dtype=float).tolist()}  # fmt: skip
    path.write_text(json.dumps(state) + "\n", encoding="utf-8")


def load_normalizer(venv: Any, path: Path) -> None:
    """Go on with the statistics ``save_normalizer`` wrote (numbers only: nothing runs)."""
    state = json.loads(path.read_text(encoding="utf-8"))
    venv.ret_rms.mean, venv.ret_rms.var = float(state["mean"]), float(state["var"])
    venv.ret_rms.count = float(state["count"])
    returns = np.asarray(state["returns"], dtype=float)
    if returns.shape == venv.returns.shape:
        venv.returns = returns


def _latest_checkpoint(out: Path) -> int | None:
    """The agent-steps of the newest checkpoint in ``out``, if any."""
    found = []
    for path in (out / "checkpoints").glob("model_*_steps.zip"):
        match = re.fullmatch(r"model_(\d+)_steps\.zip", path.name)
        if match:
            found.append(int(match.group(1)))
    return max(found) if found else None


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

    kwargs = recipe.env_kwargs()  # the learning curve reads every window closed in a step
    kwargs["env_config"] = dataclasses.replace(kwargs["env_config"], info_windows=True)
    venv: Any = VecMonitor(make_vec_env(recipe.num_envs, **kwargs))
    if recipe.cost_budget is not None:  # Lagrangian PPO: r - mu x cost_indicator
        venv = lagrangian_env(venv, recipe.n_agents, recipe.multiplier_init)
    if not recipe.normalize_reward:
        return venv
    normalized = VecNormalize(venv, norm_obs=False, norm_reward=True, gamma=recipe.gamma)
    if normalizer is not None and normalizer.exists():
        load_normalizer(normalized, normalizer)
    return normalized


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


def _progress_callback(n_agents: int, d_req: float | None, bar: Any = None) -> Any:
    from stable_baselines3.common.callbacks import BaseCallback

    class Progress(BaseCallback):
        """Training wall time, the agent-steps learned from, and the paper's measures.

        ``steps`` is ``num_timesteps`` at the start of the open rollout; the model's
        ``ccpp_training_seconds`` (saved with it) grows at every rollout's end. Each
        rollout's closed 100-tick windows give ``ccpp/D``, ``ccpp/C`` and
        ``ccpp/D_over_D_req`` in the logs (TensorBoard): the fleet's dirt and energy as
        training goes, beside SB3's reward curves. ``rollout_windows`` keeps the (D, C) of
        the rollout that just ended, for the callbacks after this one. With a tqdm ``bar``
        it shows the agent-steps done and each rollout's D/D_req and C.
        """

        steps = 0
        rollout_windows: list[tuple[float, float]] = []

        def _on_training_start(self) -> None:
            self.base = getattr(self.model, "ccpp_training_seconds", 0.0)
            self.start = time.perf_counter()
            self.windows: list[tuple[float, float]] = []

        def _on_rollout_start(self) -> None:
            self.steps = self.model.num_timesteps

        def _on_rollout_end(self) -> None:
            seconds = self.base + time.perf_counter() - self.start
            self.model.ccpp_training_seconds = seconds  # type: ignore[attr-defined]
            self.rollout_windows, self.windows = self.windows, []
            if self.rollout_windows:
                d, c = np.mean(self.rollout_windows, axis=0)
                self.logger.record("ccpp/D", float(d))
                self.logger.record("ccpp/C", float(c))
                if d_req:
                    self.logger.record("ccpp/D_over_D_req", float(d) / d_req)
                if bar is not None:
                    shown = f"{d / d_req:.3f}" if d_req else f"{d:.1f}"
                    bar.set_postfix_str(f"D/D_req {shown}, C {c:.2f}", refresh=False)

        def _on_step(self) -> bool:
            for info in self.locals.get("infos", [])[::n_agents]:  # robot 0 of each copy
                self.windows.extend(info.get("windows", ()))
            if bar is not None:
                bar.update(self.model.num_timesteps - bar.n)
            return True

    return Progress()


def _save(model: Any, venv: Any, out: Path, steps: int, normalize: bool) -> None:
    model_file, normalizer_file = _checkpoint(out, steps)
    model.save(model_file)
    if normalize:
        save_normalizer(venv, normalizer_file)


def _checkpoint_callback(save_freq: int, out: Path, normalize: bool) -> Any:
    """SB3's checkpoints of the model, with the normaliser saved as JSON beside each one."""
    from stable_baselines3.common.callbacks import CheckpointCallback

    class Checkpoints(CheckpointCallback):
        def _on_step(self) -> bool:
            going_on = super()._on_step()
            if normalize and self.n_calls % self.save_freq == 0:
                save_normalizer(self.model.get_vec_normalize_env(),
                                _checkpoint(out, self.num_timesteps)[1])  # fmt: skip
            return going_on

    return Checkpoints(save_freq=save_freq, save_path=str(out / "checkpoints"),
                       name_prefix="model", save_vecnormalize=False)  # fmt: skip


def train(
    recipe: Recipe, out: str | Path, *, resume: bool = True, verbose: int = 0,
    progress: bool = False,
) -> Path:  # fmt: skip
    """Train ``recipe`` and write ``out/model.zip`` (see the module docstring).

    With ``resume`` (default) a run whose checkpoints are in ``out`` continues from the latest
    one; its recipe must be the same but for ``RESUMABLE`` fields (a larger budget trains on).
    An interrupted run (Ctrl-C) saves a checkpoint first. A resumed run is reproducible (the
    same checkpoint gives the same weights) but not the uninterrupted run's: its episodes
    start afresh (docs/learning.md). ``progress`` shows a bar on stderr when it is a terminal.

    Returns:
        The path of ``model.zip``.

    Raises:
        ValueError: if ``out`` holds a run of another recipe.
    """
    out = Path(out)
    (out / "checkpoints").mkdir(parents=True, exist_ok=True)
    recipe_file = out / "recipe.json"
    if recipe_file.exists():
        stored = Recipe.from_dict(json.loads(recipe_file.read_text())).flat()
        changed = sorted(
            k for k, v in recipe.flat().items() if stored[k] != v and k not in RESUMABLE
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
    if latest is not None and path.exists() and latest >= recipe.total_timesteps:
        return path  # finished before
    model_file, normalizer = _checkpoint(out, latest) if latest is not None else (None, None)
    venv = make_training_env(recipe, normalizer)
    if model_file is not None:
        model = algorithm.load(model_file, env=venv, device="cpu", custom_objects=_objects(
            model_file, recipe, venv.observation_space, venv.action_space))  # fmt: skip
        model.set_random_seed(recipe.seed + model.num_timesteps)
        done = f"{model.num_timesteps:,} of {recipe.total_timesteps:,} agent-steps done"
        print(f"resuming {out} from checkpoints/{model_file.name}: {done}", file=sys.stderr)
    else:
        model = build_model(recipe, venv, tensorboard_log=_tensorboard_dir(out), verbose=verbose)
    model.ccpp_recipe = recipe.as_dict()  # saved with every checkpoint and the model
    checkpoints = _checkpoint_callback(max(recipe.checkpoint_every // venv.num_envs, 1), out,
                                       recipe.normalize_reward)  # fmt: skip
    bar = _progress_bar(recipe.total_timesteps, model.num_timesteps) if progress else None
    tracker = _progress_callback(recipe.n_agents, get_map(recipe.map).d_req, bar)
    callbacks = [checkpoints, tracker]
    if recipe.cost_budget is not None:
        wrapper = venv.venv if recipe.normalize_reward else venv
        c_ref = ModelConfig(n_agents=recipe.n_agents).c_reference
        d_req = get_map(recipe.map).d_req or math.inf
        callbacks.append(multiplier_callback(wrapper, tracker, recipe.cost_budget,
                                             recipe.multiplier_lr, c_ref, d_req,
                                             out / "learning_curve.csv"))  # fmt: skip
    try:
        model.learn(
            max(recipe.total_timesteps - model.num_timesteps, 0), callback=callbacks,
            reset_num_timesteps=latest is None, tb_log_name=recipe.algorithm,
        )  # fmt: skip
        _save(model, venv, out, model.num_timesteps, recipe.normalize_reward)  # resumable
    except KeyboardInterrupt:  # keep every finished update; the open rollout is dropped
        model.num_timesteps = tracker.steps
        _save(model, venv, out, tracker.steps, recipe.normalize_reward)
        raise
    finally:
        venv.close()
        if bar is not None:
            bar.close()
    model.save(path)
    return path


def _progress_bar(total: int, done: int) -> Any:
    """A tqdm bar of agent-steps on stderr, shown only when stderr is a terminal."""
    from tqdm import tqdm

    return tqdm(total=total, initial=done, unit="step", desc="ccpp train",
                disable=not sys.stderr.isatty(), file=sys.stderr, mininterval=0.5)  # fmt: skip


def _train_job(job: tuple[dict[str, Any], str]) -> str:
    """One run of ``train_seeds``, in a worker: (the recipe as a dict, its folder)."""
    import torch

    torch.set_num_threads(1)  # one robot batch per step: threads cost more than they give
    recipe, out = job
    return str(train(Recipe.from_dict(recipe), out))


def train_seeds(
    recipe: Recipe,
    out: str | Path,
    seeds: list[int],
    *,
    workers: int = 2,
    backend: str = "local",
    address: str | None = None,
) -> dict[int, Path]:
    """Train ``recipe`` once per seed, into ``out/seed_<s>``, through the sweeps' executor.

    Each run is ``train`` (resumable: a rerun resumes or returns what is finished); runs go
    to ``workers`` processes or to Ray tasks (``ccpp_env.sweep.runner.run_tasks``). Scores
    over training seeds then come from ``baselines.evaluation`` on the returned models.

    Returns:
        seed -> the path of its ``model.zip``.
    """
    from ccpp_env.sweep.runner import run_tasks

    jobs = [(dataclasses.replace(recipe, seed=s).as_dict(), str(Path(out) / f"seed_{s}"))
            for s in seeds]  # fmt: skip
    paths: dict[int, Path] = {}

    def keep(job: tuple[dict[str, Any], str], path: str) -> None:
        paths[int(job[0]["seed"])] = Path(path)
        print(f"trained seed {job[0]['seed']}: {path}", flush=True)

    run_tasks(_train_job, jobs, keep, workers=workers, backend=backend, address=address)
    return dict(sorted(paths.items()))


class LearnedPolicy:
    """A trained model acting for every robot of ``parallel_env`` (shared parameters).

    Args:
        model: an SB3 PPO or sb3-contrib MaskablePPO model trained by ``train``.
        deterministic: take the most likely action (True) or sample (False); None (default)
            follows the recipe's ``sample_actions``.
    """

    def __init__(self, model: Any, deterministic: bool | None = None) -> None:
        if not hasattr(model, "ccpp_recipe"):
            raise ValueError("the model carries no ccpp recipe: train it with baselines.learning")
        self.model = model
        self.recipe = Recipe.from_dict(model.ccpp_recipe)
        self.deterministic = (
            not self.recipe.sample_actions if deterministic is None else deterministic
        )
        self.masked = self.recipe.algorithm == "maskable_ppo"
        self._agents: list[str] = []

    def env_kwargs(self, **changes: Any) -> dict[str, Any]:
        """Arguments of ``parallel_env`` for the env the model was trained on, with changes.

        Changes of ``EnvConfig`` fields (``max_cycles=100``) go into its ``env_config``.
        """
        kwargs = self.recipe.env_kwargs()
        env = {name: changes.pop(name) for name in ENV_FIELDS if name in changes}
        kwargs["env_config"] = dataclasses.replace(kwargs["env_config"], **env)
        return {**kwargs, **changes}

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
                f"the env with obs_radius={self.recipe.env.obs_radius}, "
                f"coarse_size={self.recipe.env.coarse_size} (policy.make_env() does)"
            )
        if env.action_mode != self.recipe.action_mode:
            raise ValueError(
                f"the env has action_mode={env.action_mode!r}, the model was trained for "
                f"{self.recipe.action_mode!r}"
            )
        self._agents = list(env.possible_agents)

    def act(
        self, observations: dict[str, Any], infos: dict[str, Any] | None = None
    ) -> dict[str, int]:
        """One action per robot from ``parallel_env``'s observations (with action masks).

        ``infos`` is accepted for the policies' common signature and not used.
        """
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


def load_policy(path: str | Path, deterministic: bool | None = None) -> LearnedPolicy:
    """The policy in ``path`` (a ``model.zip`` written by ``train``), ready for ``parallel_env``.

    Example: ``policy = load_policy("runs/ppo/model.zip"); env = policy.make_env();
    obs, _ = env.reset(seed=0); policy.reset(env); env.step(policy.act(obs))``.
    """
    from ccpp_env.vector import make_vec_env

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"path={str(path)!r} is not a file")
    data = model_data(path)
    if not isinstance(data.get("ccpp_recipe"), dict):
        raise ValueError(f"{path} carries no ccpp recipe: train it with baselines.learning")
    recipe = Recipe.from_dict(data["ccpp_recipe"])
    algorithm = _algorithm_class(recipe.algorithm)
    spaces = make_vec_env(1, **recipe.env_kwargs())  # the spaces the model was trained on
    objects = model_objects(data, recipe.algorithm, recipe.learning_rate, recipe.clip_range,
                            spaces.observation_space, spaces.action_space, path)  # fmt: skip
    spaces.close()
    return LearnedPolicy(algorithm.load(path, device="cpu", custom_objects=objects), deterministic)


def _objects(path: Path, recipe: Recipe, observation_space: Any, action_space: Any) -> Any:
    """``custom_objects`` that load ``path`` without unpickling (``baselines.safe_load``)."""
    return model_objects(model_data(path), recipe.algorithm, recipe.learning_rate,
                         recipe.clip_range, observation_space, action_space, path)  # fmt: skip


__all__ = ["LearnedPolicy", "MissingExtraError", "Recipe", "default_recipe", "load_policy", "train"]
