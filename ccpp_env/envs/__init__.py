"""The PettingZoo adapter: :class:`CCPPEnv`, its config, its action codes and its recordings.

The env's constructors (``parallel_env``, ``env``, ``raw_env``, each taking ``task=``) are in
``ccpp_env.ccpp_v0``. Names load on first use: ``ccpp_env.envs.config`` (what the tasks
read) imports neither PettingZoo nor Gymnasium.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ccpp_env.extras import lazy_attributes

if TYPE_CHECKING:
    from ccpp_env.envs.config import EnvConfig
    from ccpp_env.envs.parallel import CCPPEnv
    from ccpp_env.envs.recording import record_episode, save_animation
    from ccpp_env.planning.codes import Action, Choice

__getattr__, __dir__ = lazy_attributes(__name__, {
    "Action": "ccpp_env.planning.codes",
    "CCPPEnv": "ccpp_env.envs.parallel",
    "Choice": "ccpp_env.planning.codes",
    "EnvConfig": "ccpp_env.envs.config",
    "record_episode": "ccpp_env.envs.recording",
    "save_animation": "ccpp_env.envs.recording",
})  # fmt: skip

__all__ = ["Action", "CCPPEnv", "Choice", "EnvConfig", "record_episode", "save_animation"]
