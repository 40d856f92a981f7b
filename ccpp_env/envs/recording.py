"""Save rendered episodes as GIF (imageio) or MP4 (imageio with its ffmpeg plugin)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np


def save_animation(frames: Sequence[np.ndarray], path: str | Path, fps: int = 10) -> Path:
    """Write RGB frames (as from ``render_mode="rgb_array"``) to ``path`` (.gif or .mp4).

    Raises:
        ValueError: for no frames, another file type, or MP4 without ``imageio-ffmpeg``.
        ImportError: without imageio (``pip install ccpp-env[plot]``).
    """
    path = Path(path)
    if not frames:
        raise ValueError("frames is empty: render at least one frame")
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"path={str(path)!r}: the file must end in .gif or .mp4")
    import imageio.v2 as imageio

    if suffix == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError as error:
            raise ValueError("MP4 needs imageio-ffmpeg: pip install imageio-ffmpeg") from error
        imageio.mimsave(path, list(frames), fps=fps)
    else:
        imageio.mimsave(path, list(frames), duration=1000 / fps, loop=0)
    return path


def record_episode(
    env: Any,
    policy: Callable[[dict[str, Any]], dict[str, Any]],
    path: str | Path,
    *,
    seed: int | None = None,
    max_frames: int = 500,
    fps: int = 10,
) -> Path:
    """Play ``policy`` in an ``rgb_array`` env and save one frame per step.

    Args:
        env: a ParallelEnv made with ``render_mode="rgb_array"``.
        policy: observations -> actions.
        path: the .gif or .mp4 file.
        seed: the episode's seed.
        max_frames: at most this many frames (the episode may be longer).
        fps: frames per second of the file.
    """
    if getattr(env, "render_mode", None) != "rgb_array":
        raise ValueError("record_episode needs an env made with render_mode='rgb_array'")
    observations, _ = env.reset(seed=seed)
    frames = [env.render()]
    while env.agents and len(frames) < max_frames:
        observations, *_ = env.step(policy(observations))
        frames.append(env.render())
    return save_animation(frames, path, fps)
