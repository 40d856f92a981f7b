"""``ccpp record``: an animated GIF or MP4 of one episode, a frame every K ticks.

``--policy scripted`` (the default) records the paper's scripted agents as ``ccpp run`` plays
them with the same model options and seed (``--strategy``, ``--regime`` and every other
``ModelConfig`` field apply); ``--policy random`` records the PettingZoo env in move mode with
uniformly random legal moves, what an untrained policy does. The frames are those of the env's
``render_mode="rgb_array"`` (``docs/rendering.md``): status strip, floor, base bay, legend.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ccpp_env.cli.options import UsageError, add_model_options, map_of, model_options
from ccpp_env.config import ModelConfig
from ccpp_env.envs.parallel import CCPPEnv
from ccpp_env.envs.recording import check_animation_path, save_animation
from ccpp_env.envs.rendering import FrameStatus, frame_shape, rgb_frame
from ccpp_env.maps import MAP_NAMES, GridMap
from ccpp_env.simulation import Episode, Simulation

#: Ticks recorded when neither ``--ticks`` nor ``--frames`` is given.
DEFAULT_TICKS = 1000
#: The most bytes of frames a recording holds before it writes them (1 GiB).
MAX_FRAME_BYTES = 2**30
POLICIES = ("scripted", "random")

#: (the nodes' rows and columns, the episode, B_max, the status) -> a frame.
Draw = Callable[[np.ndarray, Episode, FrameStatus], np.ndarray]


def add_record(commands: argparse._SubParsersAction) -> None:
    """``ccpp record``: a GIF or MP4 of the scripted agents or of random moves."""
    parser = commands.add_parser(
        "record",
        help="record an episode as an animated GIF or MP4",
        description="Record an episode as an animated GIF or MP4: a frame (tick, D, C, D_req, "
        "the floor, the robots at the base and a legend) every --every ticks.",
        usage="%(prog)s [--map NAME | --map-file PATH] [--policy {scripted,random}] "
        "[--ticks N | --frames N] [--every K] [--seed N] [--out FILE] [--cell PX] [--fps N] "
        "[MODEL OPTIONS] (see --help)",
    )
    parser.add_argument("--map", choices=MAP_NAMES, default=None, help="paper map (default: b)")
    parser.add_argument(
        "--map-file", type=Path, metavar="PATH", help="an ASCII map file instead of --map"
    )
    parser.add_argument(
        "--policy", choices=POLICIES, default="scripted",
        help="scripted: the paper's agents (--strategy, --regime); random: random legal moves "
        "in the env's move mode (default: scripted)",
    )  # fmt: skip
    parser.add_argument(
        "--ticks", type=int, default=None, help=f"ticks to play (default: {DEFAULT_TICKS})"
    )
    parser.add_argument(
        "--frames", type=int, default=None,
        help="frames to record instead of --ticks: ticks = (frames - 1) x every",
    )  # fmt: skip
    parser.add_argument(
        "--every", type=int, default=10, metavar="K", help="a frame every K ticks (default: 10)"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the episode (default: 0)")
    parser.add_argument(
        "--out", type=Path, default=Path("ccpp-record.gif"), metavar="FILE",
        help="the .gif or .mp4 to write (MP4 needs imageio-ffmpeg; default: ccpp-record.gif)",
    )  # fmt: skip
    parser.add_argument(
        "--cell", type=int, default=4, metavar="PX", help="pixels per grid cell (default: 4)"
    )
    parser.add_argument("--fps", type=int, default=10, help="frames per second (default: 10)")
    parser.add_argument(
        "--no-text", action="store_true", help="frames without words (no Pillow needed to draw)"
    )
    add_model_options(parser)
    parser.set_defaults(handler=record_command)


def _integer(option: str, value: int, minimum: int, maximum: int | None = None) -> int:
    if value < minimum or (maximum is not None and value > maximum):
        allowed = f">= {minimum}" if maximum is None else f"in [{minimum}, {maximum}]"
        raise UsageError(f"{option}={value} is not valid; it must be an integer {allowed}")
    return value


def _map(args: argparse.Namespace) -> GridMap:
    return map_of(args).grid_map()


def record_command(args: argparse.Namespace) -> int:
    """Check the options, play the episode, write the file and say where."""
    every = _integer("--every", args.every, 1)
    if args.ticks is not None and args.frames is not None:
        raise UsageError("give --ticks or --frames, not both")
    if args.frames is not None:
        ticks = (_integer("--frames", args.frames, 1) - 1) * every
    else:
        ticks = _integer("--ticks", DEFAULT_TICKS if args.ticks is None else args.ticks, 1)
    seed = _integer("--seed", args.seed, 0)
    cell = _integer("--cell", args.cell, 1, 32)
    fps = _integer("--fps", args.fps, 1, 100)  # a GIF frame lasts at least 10 ms
    if args.out.suffix.lower() not in (".gif", ".mp4"):
        raise UsageError(f"--out={str(args.out)!r} is not valid; the file must end in .gif or .mp4")
    path = check_animation_path(args.out)  # imageio (and imageio-ffmpeg): before playing
    options = model_options(args)
    if args.policy == "random" and {"strategy", "regime"} & set(options):
        raise UsageError("--strategy and --regime choose the scripted agents: drop them with "
                         "--policy random, or use --policy scripted")  # fmt: skip
    grid_map = _map(args)
    count = ticks // every + 1
    n_agents = int(options.get("n_agents", 20))
    shape = frame_shape(grid_map.height, grid_map.width, n_agents, cell)
    size = count * math.prod(shape)
    if size > MAX_FRAME_BYTES:
        raise UsageError(
            f"{count} frames of {shape[1]}x{shape[0]} pixels take {size / 2**20:,.0f} MiB; at "
            f"most {MAX_FRAME_BYTES // 2**20} MiB: use fewer --ticks or --frames, a larger "
            "--every or a smaller --cell"
        )
    text = False if args.no_text else None

    def draw(rc: np.ndarray, episode: Episode, status: FrameStatus) -> np.ndarray:
        agents = episode.world.agents
        battery = np.clip(agents["battery"] / agents["b_max"], 0.0, 1.0)
        return rgb_frame(grid_map.floor, rc, episode.dirt.amount, grid_map.bases,
                         agents["position"], battery, cell, status=status, text=text)  # fmt: skip

    play = _scripted if args.policy == "scripted" else _random
    frames = list(play(grid_map, options, seed, ticks, every, draw))
    path.parent.mkdir(parents=True, exist_ok=True)
    save_animation(frames, path, fps)
    print(f"wrote {path}: {len(frames)} frames of {shape[1]}x{shape[0]} pixels, ticks 0-"
          f"{(count - 1) * every} every {every}, {fps} fps")  # fmt: skip
    return 0


def _last_window(episode: Episode) -> tuple[float, float]:
    """D and C of the last closed window, (0.0, 0.0) before the first (as the env's infos)."""
    metrics = episode.metrics
    closed = int(metrics.window[0]["n_closed"])
    if not closed:
        return 0.0, 0.0
    k = (closed - 1) % len(metrics.D)
    return float(metrics.D[k]), float(metrics.C[k])


def _scripted(
    grid_map: GridMap, options: dict[str, Any], seed: int, ticks: int, every: int, draw: Draw
) -> Iterator[np.ndarray]:
    """Frames of the scripted agents: ``ccpp run``'s trial, paused every ``every`` ticks."""
    config = ModelConfig.from_options(**options)
    if config.return_mode == "dock" and config.regime != "return":
        raise ValueError(
            f"return_mode='dock' is not valid with regime={config.regime!r}: it says what a "
            "Return does, and only regime='return' has a choice ('both' always docks)"
        )
    sim = Simulation(grid_map, config, seed, capacity=2)  # the last closed window is kept
    rc = sim.static.graph.rc
    for tick in range(0, ticks + 1, every):
        if tick:
            sim.run(every)
        status = FrameStatus(sim.t, *_last_window(sim.episode), sim.d_req)
        yield draw(rc, sim.episode, status)


def _random(
    grid_map: GridMap, options: dict[str, Any], seed: int, ticks: int, every: int, draw: Draw
) -> Iterator[np.ndarray]:
    """Frames of the env in move mode, every robot taking a random legal move each tick."""
    env = CCPPEnv(map_name=grid_map, max_cycles=max(ticks, 1), **options)
    rng = np.random.default_rng((seed, 1))  # the moves' own stream, beside the env's
    agents = env.possible_agents
    observations, infos = env.reset(seed=seed)
    d_req = None if env.d_req is None else float(env.d_req)
    for tick in range(ticks + 1):
        if tick:
            masks = np.stack([observations[a]["action_mask"] for a in agents])
            moves = np.argmax((rng.random(masks.shape) + 1.0) * masks, axis=1)
            observations, _, _, _, infos = env.step(dict(zip(agents, moves.tolist(), strict=True)))
        if tick % every == 0:
            info = infos[agents[0]]
            status = FrameStatus(info["tick"], info["D"], info["C"], d_req)
            yield draw(env.graph.rc, env.episode, status)
