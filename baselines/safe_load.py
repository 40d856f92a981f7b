"""Load a trained model without unpickling anything from its file.

An SB3 ``model.zip`` holds its weights as ``.pth`` tensors (SB3 reads them with
``torch.load(weights_only=True)``, which builds no objects) and its other attributes as JSON in
``data``, where the ones JSON cannot hold (the policy class, the spaces, the schedules, the
last observation) are cloudpickled. ``cloudpickle.loads`` runs whatever code the file says:
a crafted ``model.zip`` would run it on ``load``. SB3 skips an entry that ``custom_objects``
names, so ``model_objects`` rebuilds every pickled entry of a model this package trains from
the model's own recipe (plain JSON) and its env, and refuses a file with any other pickled
entry. What cannot be made safe this way is listed in ``docs/learning.md`` ("Files you did
not make").
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

#: The pickled entries of the models ``baselines.learning.train`` writes, and what replaces
#: each: rebuilt from the recipe and the env, or dropped (None: SB3 sets it up afresh).
REBUILT = ("policy_class", "observation_space", "action_space", "lr_schedule", "clip_range",
           "rollout_buffer_class")  # fmt: skip
DROPPED = ("_last_obs", "_last_episode_starts", "_last_original_obs", "ep_info_buffer",
           "ep_success_buffer")  # fmt: skip


def model_data(path: str | Path) -> dict[str, Any]:
    """The JSON ``data`` entry of a ``model.zip`` (read as text; nothing is unpickled).

    Raises:
        ValueError: if ``path`` is not a zip file with a JSON ``data`` entry.
    """
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data"))
    except (zipfile.BadZipFile, KeyError, json.JSONDecodeError, UnicodeDecodeError) as error:
        raise ValueError(f"path={str(path)!r} is not a model.zip of SB3 ({error})") from error
    if not isinstance(data, dict):
        raise ValueError(f"path={str(path)!r} is not a model.zip of SB3 (data is not a dict)")
    return data


def pickled_entries(data: dict[str, Any]) -> list[str]:
    """The entries of ``data`` that SB3 would unpickle."""
    return sorted(k for k, v in data.items() if isinstance(v, dict) and ":serialized:" in v)


def model_objects(
    data: dict[str, Any], algorithm: str, learning_rate: float, clip_range: float,
    observation_space: Any, action_space: Any, path: str | Path = "model.zip",
) -> dict[str, Any]:  # fmt: skip
    """``custom_objects`` for SB3's ``load`` that replace every pickled entry of ``data``.

    Raises:
        ValueError: if ``data`` has a pickled entry this package's models do not have.
    """
    from stable_baselines3.common.buffers import RolloutBuffer
    from stable_baselines3.common.policies import ActorCriticPolicy
    from stable_baselines3.common.utils import ConstantSchedule

    unknown = [k for k in pickled_entries(data) if k not in (*REBUILT, *DROPPED)]
    if unknown:
        raise ValueError(
            f"path={str(path)!r} has pickled entries {', '.join(unknown)} that models trained "
            "by this package do not have; unpickling them could run code, so it is not loaded"
        )
    policy: Any = ActorCriticPolicy
    buffer: Any = RolloutBuffer
    if algorithm == "maskable_ppo":
        from sb3_contrib.common.maskable.buffers import MaskableRolloutBuffer
        from sb3_contrib.common.maskable.policies import MaskableActorCriticPolicy

        policy, buffer = MaskableActorCriticPolicy, MaskableRolloutBuffer
    rebuilt: dict[str, Any] = {
        "policy_class": policy, "observation_space": observation_space,
        "action_space": action_space, "lr_schedule": ConstantSchedule(learning_rate),
        "clip_range": ConstantSchedule(clip_range), "rollout_buffer_class": buffer,
    }  # fmt: skip
    return {**rebuilt, **dict.fromkeys(DROPPED)}
