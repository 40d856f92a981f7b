"""The PettingZoo environment ``ccpp_v0``: ``parallel_env``, ``env`` (AEC) and ``raw_env``.

Like a PettingZoo environment module (``pistonball_v6``), it holds the three constructors.
Each takes ``task="tiny-v0"`` (a named task of ``ccpp_env.tasks``) beside the env's keyword
arguments, which then override the task's values. ``ccpp_env.parallel_env`` is this module's.
"""

from __future__ import annotations

from typing import Any

from pettingzoo.utils import wrappers
from pettingzoo.utils.conversions import parallel_to_aec

from ccpp_env.envs.parallel import CCPPEnv
from ccpp_env.tasks import get_task


def parallel_env(**kwargs: Any) -> CCPPEnv:
    """The ParallelEnv (see :class:`ccpp_env.envs.CCPPEnv` for every argument).

    ``task="tiny-v0"`` names a task of ``ccpp_env.tasks`` (``ccpp tasks`` lists them): its
    map, fleet and options, the other ``kwargs`` winning; ``env_config`` replaces the task's
    env options.

    Raises:
        ValueError: for an unknown task, or a map argument beside ``task``.
    """
    task = kwargs.pop("task", None)
    if task is not None:
        kwargs = get_task(task).env_kwargs(**kwargs)
    return CCPPEnv(**kwargs)


def raw_env(**kwargs: Any) -> Any:
    """The AEC env without wrappers: ``parallel_to_aec(parallel_env(**kwargs))``."""
    return parallel_to_aec(parallel_env(**kwargs))


def env(**kwargs: Any) -> Any:
    """The AEC env with PettingZoo's standard wrappers (order enforcing)."""
    return wrappers.OrderEnforcingWrapper(raw_env(**kwargs))


__all__ = ["env", "parallel_env", "raw_env"]
