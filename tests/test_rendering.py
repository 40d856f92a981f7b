"""Frames (rgb_array and ansi), ``ccpp record`` and docs/rendering.md."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pytest

import ccpp_env
from ccpp_env.cli import command as cli
from ccpp_env.envs import rendering
from ccpp_env.envs.rendering import FrameStatus, ansi_frame, frame_shape, rgb_frame
from ccpp_env.extras import DependencyNotInstalled

WALLED = "#######\n#rr.gg#\n#.#B#r#\n#g....#\n#######"
TINY_MAP = "#####\n#.B.#\n#r.g#\n#####\n"
DOC = Path(__file__).resolve().parents[1] / "docs" / "rendering.md"
FULL = (0, 200, 40)  # a full battery's colour


def floor_of(n_agents=2, **kwargs):
    """The env's map arrays, for calling the frame functions directly."""
    env = ccpp_env.parallel_env(map_str=WALLED, n_agents=n_agents, **kwargs)
    env.reset(seed=0)
    base = int(env.episode.world.agents["position"][0])  # every robot starts at the base
    away = int(np.flatnonzero(env.graph.rc[:, 0] == 1)[0])  # a node of the top row
    args = (env.grid_map.floor, env.graph.rc, np.zeros(len(env.graph.rc), int), env.grid_map.base)
    return env, args, base, away


def count_colour(image, colour):
    return int(np.all(image == np.asarray(colour, np.uint8), axis=-1).sum())


def random_moves(rng, observations):
    return {a: int(rng.choice(np.flatnonzero(o["action_mask"]))) for a, o in observations.items()}


def test_a_frame_without_status_is_the_floor_alone():
    _, args, base, _ = floor_of()
    image = rgb_frame(*args, np.array([base, base]), np.ones(2))
    assert image.shape == (5 * 4, 7 * 4, 3)
    assert rgb_frame(*args, np.array([base]), np.ones(1), cell=2).shape == (10, 14, 3)


@pytest.mark.parametrize("mode", ["move", "strategy"])
def test_the_frame_shape_is_the_same_at_every_tick(mode):
    env = ccpp_env.parallel_env(map_str=WALLED, n_agents=3, max_cycles=80, action_mode=mode,
                                b_max=40.0, render_mode="rgb_array")  # fmt: skip
    rng = np.random.default_rng(0)
    observations, _ = env.reset(seed=0)
    shapes, bays = {env.render().shape}, set()
    while env.agents:
        observations, *_ = env.step(random_moves(rng, observations))
        frame = env.render()
        shapes.add(frame.shape)
        bays.add(frame[rendering.STRIP + 20 :].tobytes())
    assert shapes == {frame_shape(5, 7, 3)}
    assert len(bays) > 1  # robots left the base and came back: the bay changed


def test_the_robots_at_the_base_are_counted_in_the_bay():
    _, args, base, away = floor_of(n_agents=3)
    status = FrameStatus(5, 0.0, 0.0, None)
    below_floor = slice(rendering.STRIP + 5 * 4, None)
    filled = []
    for home in range(4):  # 0..3 of the 3 robots at the base, all full
        positions = np.array([base] * home + [away] * (3 - home))
        frame = rgb_frame(*args, positions, np.ones(3), status=status, text=False)
        filled.append(count_colour(frame[below_floor], FULL))
    slot = rendering.SLOT**2
    assert [f - filled[0] for f in filled] == [0, slot, 2 * slot, 3 * slot]
    # the floor alone draws robots at the base over each other: it cannot tell 1 from 3
    one = rgb_frame(*args, np.array([base, away, away]), np.ones(3))
    three = rgb_frame(*args, np.array([base, base, base]), np.ones(3))
    r, c = args[3]
    assert np.array_equal(one[r * 4 : r * 4 + 4, c * 4 : c * 4 + 4],
                          three[r * 4 : r * 4 + 4, c * 4 : c * 4 + 4])  # fmt: skip


def test_the_status_strip_and_the_legend_are_drawn():
    pytest.importorskip("PIL")
    _, args, base, _ = floor_of()
    positions, battery = np.array([base, base]), np.ones(2)
    strip = slice(0, rendering.STRIP)
    legend = slice(-rendering.LEGEND, None)
    early = rgb_frame(*args, positions, battery, status=FrameStatus(0, 0.0, 0.0, 2.0))
    later = rgb_frame(*args, positions, battery, status=FrameStatus(100, 1.5, 0.25, 2.0))
    over = rgb_frame(*args, positions, battery, status=FrameStatus(200, 3.5, 0.25, 2.0))
    plain = rgb_frame(*args, positions, battery, status=FrameStatus(0, 0.0, 0.0, 2.0), text=False)
    assert not np.array_equal(early[strip], later[strip])  # the tick and D are written
    assert np.array_equal(early[rendering.STRIP :], later[rendering.STRIP :])
    assert count_colour(early[strip], rendering.INK) > count_colour(plain[strip], rendering.INK)
    assert count_colour(over[strip], rendering.ALERT) > count_colour(later[strip], rendering.ALERT)
    for colour in (rendering.WALL, rendering.BASE, rendering.CLEAN, rendering.DIRTY, FULL,
                   (255, 0, 40)):  # fmt: skip
        assert count_colour(plain[legend], colour) >= 36, colour  # a swatch of the legend
    assert count_colour(early[legend], rendering.INK) > count_colour(plain[legend], rendering.INK)


def test_without_pillow_the_frame_has_no_words(monkeypatch):
    _, args, base, _ = floor_of()
    status = FrameStatus(3, 0.0, 0.0, None)
    plain = rgb_frame(*args, np.array([base, base]), np.ones(2), status=status, text=False)
    monkeypatch.setattr(rendering, "_pillow", lambda: None)
    bare = rgb_frame(*args, np.array([base, base]), np.ones(2), status=status)
    assert np.array_equal(bare, plain)
    with pytest.raises(DependencyNotInstalled, match=r"ccpp-env\[plot\]"):
        rgb_frame(*args, np.array([base, base]), np.ones(2), status=status, text=True)


def test_the_ansi_header_on_a_tiny_map():
    env = ccpp_env.parallel_env(map_str=WALLED, n_agents=2, render_mode="ansi")
    env.reset(seed=0)
    assert env.render().splitlines() == [
        "tick 0  D 0.0  C 0.00  D_req none  at base 2/2",
        "#######", "#.....#", "#.#2#.#", "#.....#", "#######",
    ]  # fmt: skip
    _, args, base, away = floor_of()
    text = ansi_frame(*args, np.array([base, away]), FrameStatus(250, 1.26, 0.5, 2.0))
    assert text.splitlines()[0] == "tick 250  D 1.3  C 0.50  D_req 2  at base 1/2"
    assert ansi_frame(*args, np.array([base, away])) == "\n".join(text.splitlines()[1:])


def test_the_header_shows_the_infos_tick_d_and_c():
    env = ccpp_env.parallel_env(map_str=WALLED, n_agents=2, action_mode="strategy", b_max=60.0,
                                max_ticks=250, d_req=2.0, render_mode="ansi")  # fmt: skip
    env.reset(seed=1)
    while env.agents:
        *_, infos = env.step({})
    info = infos["robot_0"]
    assert info["window_count"] == 2
    assert env.render().splitlines()[0] == (
        f"tick {info['tick']}  D {info['D']:.1f}  C {info['C']:.2f}  D_req 2  at base 2/2"
    )


def record(capsys, tmp_path, *argv):
    code = cli.main(["record", "--map-file", str(tmp_path / "tiny.txt"), "--agents", "2", *argv])
    return code, capsys.readouterr()


@pytest.fixture
def tiny(tmp_path):
    (tmp_path / "tiny.txt").write_text(TINY_MAP, encoding="utf-8")
    return tmp_path


@pytest.mark.parametrize(
    ("argv", "count"),
    [
        (["--ticks", "50", "--every", "5"], 11),
        (["--frames", "7", "--every", "3", "--strategy", "pgs", "--regime", "wait",
          "--d-req", "1"], 7),
        (["--policy", "random", "--ticks", "20", "--every", "4", "--cell", "3"], 6),
    ],
)  # fmt: skip
def test_ccpp_record_writes_a_gif_of_the_frames(capsys, tiny, argv, count):
    imageio = pytest.importorskip("imageio.v2")
    out = tiny / "sub" / "episode.gif"
    code, captured = record(capsys, tiny, *argv, "--out", str(out))
    assert code == 0, captured.err
    frames = imageio.mimread(out)  # the tick changes in every frame: none are merged
    cell = int(argv[argv.index("--cell") + 1]) if "--cell" in argv else 4
    assert len(frames) == count
    assert {frame.shape[:2] for frame in frames} == {frame_shape(4, 5, 2, cell)[:2]}
    assert f"wrote {out}: {count} frames" in captured.out


@pytest.mark.parametrize(
    ("argv", "name"),
    [
        (["--every", "0"], "--every=0"),
        (["--ticks", "0"], "--ticks=0"),
        (["--frames", "0"], "--frames=0"),
        (["--ticks", "5", "--frames", "5"], "--ticks or --frames"),
        (["--seed", "-1"], "--seed=-1"),
        (["--cell", "0"], "--cell=0"),
        (["--cell", "33"], "--cell=33"),
        (["--fps", "0"], "--fps=0"),
        (["--out", "{tmp}/x.avi"], "--out="),
        (["--policy", "random", "--strategy", "pgs"], "--policy random"),
        (["--map", "b"], "--map or --map-file"),
        (["--regime", "wait"], "d_req"),
        (["--agents", "0"], "n_agents"),
        (["--cell", "32", "--ticks", "100000", "--every", "1"], "--every"),
    ],
)
def test_bad_record_options_exit_2_naming_the_option(capsys, tiny, argv, name):
    argv = [a.format(tmp=tiny) for a in argv]
    code, captured = record(capsys, tiny, *argv, *([] if "--out" in argv else
                                                 ["--out", str(tiny / "x.gif")]))  # fmt: skip
    assert code == 2
    assert captured.err.startswith("ccpp: error: ") and name in captured.err
    assert "Traceback" not in captured.err and captured.out == ""
    assert not (tiny / "x.gif").exists() and not (tiny / "x.avi").exists()


def test_a_non_integer_option_is_argparse_usage_error(capsys, tiny):
    code, captured = record(capsys, tiny, "--every", "often")
    assert code == 2 and "--every" in captured.err and "error:" in captured.err


def test_save_animation_refuses_frames_of_different_shapes(tmp_path):
    pytest.importorskip("imageio")
    frames = [np.zeros((4, 4, 3), np.uint8), np.zeros((4, 6, 3), np.uint8)]
    with pytest.raises(ValueError, match="different shapes"):
        ccpp_env.envs.save_animation(frames, tmp_path / "x.gif")


def test_the_rendering_document_examples_run(tmp_path, monkeypatch):
    pytest.importorskip("imageio")
    monkeypatch.chdir(tmp_path)  # what the examples write lands here
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(encoding="utf-8"), re.S)
    assert blocks
    for block in blocks:
        exec(compile(block, str(DOC), "exec"), {})


@pytest.mark.parametrize(
    ("missing", "out", "message"),
    [("imageio", "x.gif", r"ccpp-env\[plot\]"), ("imageio_ffmpeg", "x.mp4", "imageio-ffmpeg")],
)
def test_a_missing_writer_names_what_to_install(capsys, monkeypatch, tiny, missing, out, message):
    monkeypatch.setitem(sys.modules, missing, None)  # importing it raises ImportError
    with pytest.raises(DependencyNotInstalled, match=message):
        ccpp_env.envs.save_animation([np.zeros((4, 4, 3), np.uint8)], tiny / out)
    code, captured = record(capsys, tiny, "--out", str(tiny / out))
    assert code == 2 and captured.err.startswith("ccpp: error: ")
    assert re.search(message, captured.err) and not (tiny / out).exists()
