"""The PettingZoo environment ``ccpp_v0``: ``parallel_env``, ``env`` (AEC) and ``raw_env``."""

from __future__ import annotations

from typing import Any

from pettingzoo.utils import wrappers
from pettingzoo.utils.conversions import parallel_to_aec

from ccpp_env.envs.config import EnvConfig
from ccpp_env.envs.parallel import CCPPEnv
from ccpp_env.envs.recording import record_episode, save_animation
from ccpp_env.planning.codes import Action, Choice


def parallel_env(**kwargs: Any) -> CCPPEnv:
    """The ParallelEnv (see :class:`CCPPEnv` for every argument)."""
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
