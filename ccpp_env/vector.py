"""An SB3 ``VecEnv`` over K copies of the env: K x n agent slots sharing one policy.

Slot ``k * n + i`` is robot i of copy k. Each copy has its own seed (``seed(s)`` gives copy k
the seed s + k at the next reset, and every later episode of it the next seed of its own
sequence). A copy whose episode ends is reset at once; its slots report ``done`` with
``infos[slot]["TimeLimit.truncated"] = True`` (the task never terminates, the episode is cut)
and ``"terminal_observation"``, so SB3 bootstraps the value correctly. ``action_masks()``
serves sb3-contrib's MaskablePPO.

One compiled call steps the episodes of all K copies (``ccpp_env.envs.copies``): a Python loop
over ``env.step`` would pay the entry price of a compiled call and the dicts of the PettingZoo
API K times per step (``benchmarks/train_speed.py`` measures both against SuperSuit).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import gymnasium
import numpy as np

from ccpp_env.checks import check_int
from ccpp_env.envs.copies import CopyBatch
from ccpp_env.envs.parallel import CCPPEnv
from ccpp_env.extras import DependencyNotInstalled

try:
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices
except ImportError as error:  # a Stable-Baselines3 VecEnv needs SB3
    raise DependencyNotInstalled(
        f"ccpp_env.vector needs stable_baselines3 ({error}): pip install 'ccpp-env[train]'"
    ) from error


#: SB3's rewards are float32: a finite float64 reward beyond this (energy_weight=1e308) is
#: held at it, not turned into inf.
FLOAT32_MAX = float(np.finfo(np.float32).max)


class CCPPVecEnv(VecEnv):
    """K copies of ``CCPPEnv(**env_kwargs)`` as one vectorised env of K * n_agents slots.

    Args:
        num_envs: K, the number of copies.
        **env_kwargs: arguments of ``ccpp_env.parallel_env`` (observations are always the
            flat Box; masks come from ``action_masks()``).
    """

    def __init__(self, num_envs: int = 1, **env_kwargs: Any) -> None:
        check_int("num_envs", num_envs)
        env_kwargs = _with_masks(env_kwargs)
        self.envs = [CCPPEnv(**env_kwargs) for _ in range(num_envs)]
        first = self.envs[0]
        self.n_agents = first.config.n_agents
        self.agents = first.possible_agents
        space = first.observation_space(self.agents[0])
        assert isinstance(space, gymnasium.spaces.Dict)
        super().__init__(
            num_envs * self.n_agents, space["observation"], first.action_space(self.agents[0])
        )
        self.render_mode = first.render_mode
        self._obs_shape: tuple[int, ...] = tuple(space["observation"].shape or ())
        n_actions = int(getattr(first.action_space(self.agents[0]), "n", 0))
        self._actions = np.zeros(self.num_envs, dtype=np.int64)
        self._masks = np.ones((self.num_envs, n_actions), dtype=np.bool_)
        self._episode_seeds: list[np.random.SeedSequence | None] = [None] * num_envs
        self._batch: CopyBatch | None = None

    # ------------------------------------------------------------------ stepping
    def reset(self) -> np.ndarray:
        """Reset every copy (with the seeds given to ``seed``, if any)."""
        first = self._seeds[0]  # seed(s) sets slot j's seed to s + j: copy k takes s + k
        for k in range(len(self.envs)):
            if first is not None:
                self._episode_seeds[k] = np.random.SeedSequence(first + k)
            self._reset_copy(k)
        self._reset_seeds()
        self._batch = CopyBatch(self.envs[0].static, [env.copy for env in self.envs])
        self._masks = self._all_masks()
        return self._all_observations()

    def _all_observations(self) -> np.ndarray:
        """(num_envs, k) float32, a fresh copy of every copy's observations."""
        return np.concatenate([env.copy.observations for env in self.envs])

    def _all_masks(self) -> np.ndarray:
        """(num_envs, n_actions) bool, every copy's action masks."""
        return np.concatenate([env.copy.masks for env in self.envs]).astype(bool)

    def _reset_copy(self, k: int) -> None:
        sequence = self._episode_seeds[k]
        seed = None
        if sequence is not None:  # copy k's next seed: its own reproducible sequence
            child = sequence.spawn(1)[0]
            seed = int(child.generate_state(1)[0])
        self.envs[k].reset(seed=seed)
        if self._batch is not None:
            self._batch.replace(k, self.envs[k].copy)

    def step_async(self, actions: np.ndarray) -> None:
        """Store the actions of every slot."""
        self._actions = np.asarray(actions, dtype=np.int64).reshape(self.num_envs)

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """Step every copy; reset the copies whose episode ended."""
        assert self._batch is not None, "call reset() before step()"
        n, copies = self.n_agents, len(self.envs)
        actions = self._actions.reshape(copies, n)  # out of range counts as action 0
        played = self._batch.step(actions)
        rewards = np.empty(self.num_envs, dtype=np.float32)
        dones = np.zeros(self.num_envs, dtype=bool)
        infos: list[dict[str, Any]] = []
        ended = []
        for k, env in enumerate(self.envs):
            reward, truncated, info = env.conclude_step(int(played[k]))
            rewards[k * n : (k + 1) * n] = np.clip(reward, -FLOAT32_MAX, FLOAT32_MAX)
            infos.extend(info)
            if truncated:
                ended.append(k)
        observations = self._all_observations()
        for k in ended:
            dones[k * n : (k + 1) * n] = True
            for slot in range(k * n, (k + 1) * n):
                infos[slot]["terminal_observation"] = observations[slot].copy()
                infos[slot]["TimeLimit.truncated"] = True
            self._reset_copy(k)
            observations[k * n : (k + 1) * n] = self.envs[k].copy.observations
        self._masks = self._all_masks()
        return observations, rewards, dones, infos

    def action_masks(self) -> np.ndarray:
        """(num_envs, n_actions) bool: the legal actions of every slot."""
        return self._masks.copy()

    def close(self) -> None:
        """Close every copy."""
        for env in self.envs:
            env.close()

    # ------------------------------------------------------------------ attributes
    def _copies(self, indices: VecEnvIndices) -> list[int]:
        slots = self._get_indices(indices)
        return sorted({slot // self.n_agents for slot in slots})

    def _per_slot(self, indices: VecEnvIndices, values: dict[int, Any]) -> list[Any]:
        return [values[slot // self.n_agents] for slot in self._get_indices(indices)]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The attribute of the copy behind each slot."""
        values = {k: getattr(self.envs[k], attr_name) for k in self._copies(indices)}
        return self._per_slot(indices, values)

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set the attribute on the copies behind the slots."""
        for k in self._copies(indices):
            setattr(self.envs[k], attr_name, value)

    def env_method(
        self, method_name: str, *args: Any, indices: VecEnvIndices = None, **kwargs: Any
    ) -> list[Any]:
        """Call the method on the copies behind the slots (once per copy).

        ``action_masks`` is answered per slot, as sb3-contrib's MaskablePPO asks for it. A copy
        reset this way (``"reset"``) starts its new episode in the batch too.
        """
        if method_name == "action_masks":
            return [self._masks[slot].copy() for slot in self._get_indices(indices)]
        values = {
            k: getattr(self.envs[k], method_name)(*args, **kwargs) for k in self._copies(indices)
        }
        if method_name == "reset" and self._batch is not None:
            n = self.n_agents
            for k in values:
                self._batch.replace(k, self.envs[k].copy)
                self._masks[k * n : (k + 1) * n] = self.envs[k].copy.masks.astype(bool)
        return self._per_slot(indices, values)

    def has_attr(self, attr_name: str) -> bool:
        """Whether the copies (or, for ``action_masks``, the slots) have the attribute."""
        return attr_name == "action_masks" or hasattr(self.envs[0], attr_name)

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        """The copies are bare ``CCPPEnv`` objects."""
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        """One frame per copy (``render_mode="rgb_array"``)."""
        return [env.render() for env in self.envs]  # type: ignore[misc]


def _with_masks(env_kwargs: dict[str, Any]) -> dict[str, Any]:
    """``env_kwargs`` with ``flat_observation=False``: the views split observation and mask."""
    config = env_kwargs.get("env_config")
    if config is not None:
        return {**env_kwargs, "env_config": dataclasses.replace(config, flat_observation=False)}
    return {**env_kwargs, "flat_observation": False}


def make_vec_env(num_envs: int = 1, **parallel_env_kwargs: Any) -> CCPPVecEnv:
    """K copies of ``parallel_env(**parallel_env_kwargs)`` as an SB3 VecEnv."""
    return CCPPVecEnv(num_envs, **parallel_env_kwargs)


class SingleAgentEnv(gymnasium.Env):
    """The env with one robot as a plain Gymnasium env.

    For SB3's ``check_env`` and tools that want one agent: the flat observation, and
    ``action_masks()`` for MaskablePPO.

    Args:
        **env_kwargs: arguments of ``ccpp_env.parallel_env`` (``n_agents`` is 1).
    """

    metadata = CCPPEnv.metadata

    def __init__(self, **env_kwargs: Any) -> None:
        self.env = CCPPEnv(**_with_masks({**env_kwargs, "n_agents": 1}))
        self.agent = self.env.possible_agents[0]
        space = self.env.observation_space(self.agent)
        assert isinstance(space, gymnasium.spaces.Dict)
        self.observation_space = space["observation"]
        self.action_space = self.env.action_space(self.agent)
        self.render_mode = self.env.render_mode
        self._mask = np.ones(int(getattr(self.action_space, "n", 0)), dtype=np.bool_)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode."""
        super().reset(seed=seed)
        obs, infos = self.env.reset(seed=seed, options=options)
        self._mask = obs[self.agent]["action_mask"].astype(bool)
        return obs[self.agent]["observation"], infos[self.agent]

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One step of the robot."""
        obs, rewards, terminations, truncations, infos = self.env.step({self.agent: int(action)})
        self._mask = obs[self.agent]["action_mask"].astype(bool)
        return (
            obs[self.agent]["observation"], rewards[self.agent], terminations[self.agent],
            truncations[self.agent], infos[self.agent],
        )  # fmt: skip

    def action_masks(self) -> np.ndarray:
        """The legal actions now."""
        return self._mask.copy()

    def render(self) -> Any:
        """Render the env."""
        return self.env.render()


__all__ = ["CCPPVecEnv", "SingleAgentEnv", "make_vec_env"]
