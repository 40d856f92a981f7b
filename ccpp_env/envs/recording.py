"""Save rendered episodes as GIF (imageio) or MP4 (imageio with its ffmpeg plugin)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ccpp_env.checks import check_int
from ccpp_env.extras import DependencyNotInstalled, require


def check_animation_path(path: str | Path) -> Path:
    """``path`` as a Path, after checking its type (.gif or .mp4) and what writing it needs.

    Raises:
        ValueError: for another file type.
        DependencyNotInstalled: without imageio (the ``plot`` extra), or for MP4 without
            ``imageio-ffmpeg``.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"path={str(path)!r}: the file must end in .gif or .mp4")
    require("imageio", "plot", "saving an animation")
    if suffix == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError as error:
            raise DependencyNotInstalled(
                "MP4 needs imageio-ffmpeg: pip install imageio-ffmpeg (or save a .gif)"
            ) from error
    return path


def save_animation(frames: Sequence[np.ndarray], path: str | Path, fps: int = 10) -> Path:
    """Write RGB frames (as from ``render_mode="rgb_array"``) to ``path`` (.gif or .mp4).

    A GIF merges identical consecutive frames into one (their durations add up).

    Raises:
        ValueError: for no frames, frames of different shapes, another file type or a bad fps.
        DependencyNotInstalled: without imageio (``pip install 'ccpp-env[plot]'``), or for MP4
            without ``imageio-ffmpeg``.
    """
    if not len(frames):
        raise ValueError("frames is empty: render at least one frame")
    shapes = sorted({np.shape(frame) for frame in frames})
    if len(shapes) > 1:
        raise ValueError(f"frames have different shapes {shapes}: a video needs one shape")
    check_int("fps", fps)
    path = check_animation_path(path)
    import imageio.v2 as imageio

    if path.suffix.lower() == ".mp4":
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
    every: int = 1,
) -> Path:
    """Play ``policy`` in an ``rgb_array`` env and save a frame every ``every`` steps.

    Args:
        env: a ParallelEnv made with ``render_mode="rgb_array"``.
        policy: observations -> actions.
        path: the .gif or .mp4 file.
        seed: the episode's seed.
        max_frames: at most this many frames (the episode may be longer).
        fps: frames per second of the file.
        every: steps between frames (the reset's frame comes first).
    """
    if getattr(env, "render_mode", None) != "rgb_array":
        raise ValueError("record_episode needs an env made with render_mode='rgb_array'")
    check_int("max_frames", max_frames)
    check_int("every", every)
    path = check_animation_path(path)  # before playing: a wrong name fails at once
    observations, _ = env.reset(seed=seed)
    frames = [env.render()]
    steps = 0
    while env.agents and len(frames) < max_frames:
        observations, *_ = env.step(policy(observations))
        steps += 1
        if steps % every == 0:
            frames.append(env.render())
    return save_animation(frames, path, fps)
