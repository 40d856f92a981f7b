"""The PettingZoo environment ``ccpp_v0``: ``parallel_env``, ``env`` (AEC) and ``raw_env``.

Each takes ``task="tiny-v0"`` (a named task of ``ccpp_env.tasks``) beside the env's keyword
arguments, which then override the task's values.
"""

from __future__ import annotations

from typing import Any

from pettingzoo.utils import wrappers
from pettingzoo.utils.conversions import parallel_to_aec

from ccpp_env.envs.config import EnvConfig
from ccpp_env.envs.parallel import CCPPEnv
from ccpp_env.envs.recording import record_episode, save_animation
from ccpp_env.planning.codes import Action, Choice


def parallel_env(**kwargs: Any) -> CCPPEnv:
    """The ParallelEnv (see :class:`CCPPEnv` for every argument).

    ``task="tiny-v0"`` names a task of ``ccpp_env.tasks`` (``ccpp tasks`` lists them): its
    map, fleet and options, the other ``kwargs`` winning; ``env_config`` replaces the task's
    env options.

    Raises:
        ValueError: for an unknown task, or a map argument beside ``task``.
    """
    task = kwargs.pop("task", None)
    if task is not None:
        from ccpp_env.tasks import get_task

        kwargs = get_task(task).env_kwargs(**kwargs)
    return CCPPEnv(**kwargs)


def raw_env(**kwargs: Any) -> Any:
    """The AEC env without wrappers: ``parallel_to_aec(parallel_env(**kwargs))``."""
    return parallel_to_aec(parallel_env(**kwargs))


def env(**kwargs: Any) -> Any:
    """The AEC env with PettingZoo's standard wrappers (order enforcing)."""
    return wrappers.OrderEnforcingWrapper(raw_env(**kwargs))


__all__ = [
    "Action",
    "CCPPEnv",
    "Choice",
    "EnvConfig",
    "env",
    "parallel_env",
    "raw_env",
    "record_episode",
    "save_animation",
]
