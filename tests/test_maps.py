import dataclasses
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import ccpp_env
from ccpp_env.maps import (
    D_REQ,
    LAYOUTS,
    LEGEND,
    MAP_NAMES,
    GridMap,
    data_file_text,
    format_data_file,
    generate_layout,
    get_map,
    layout_options,
    parse_map,
)
from ccpp_env.maps import layouts as layouts_module

RED, GRAY, FLOOR, UNI = 1e-3, 1e-4, 1e-6, 5e-6

# name -> (red, gray, p=5e-6, p=0); the rest of the 10,201 nodes have p=1e-6
PAPER_COUNTS = {
    "a": (0, 0, 4386, 10201 - 4386),
    "b": (792, 1128, 0, 0),
    "c": (500, 872, 0, 0),
    "d": (4, 320, 0, 0),
}

TINY = """\
#..r#
.B#g.
..o..
"""


def count(m, p):
    return int(np.sum(m.p == p))


# ----------------------------------------------------------------- paper maps


@pytest.mark.parametrize("name", MAP_NAMES)
def test_paper_map_counts(name):
    m = get_map(name)
    red, gray, uni, zero = PAPER_COUNTS[name]
    assert (m.name, m.height, m.width, m.n_nodes) == (name, 101, 101, 10201)
    assert (count(m, RED), count(m, GRAY), count(m, UNI), count(m, 0.0)) == (red, gray, uni, zero)
    assert count(m, FLOOR) == 10201 - red - gray - uni - zero
    assert m.base == (50, 50)
    assert tuple(m.coords[m.base_node]) == (0, 0)
    assert not m.has_walls
    assert m.d_req == {"a": 45.0, "b": 600.0, "c": 400.0, "d": 110.0}[name] == D_REQ[name]


def test_map_a_share_and_base():
    m = get_map("a")
    assert count(m, UNI) == round(0.43 * 10201)
    assert count(m, UNI) / m.n_nodes == pytest.approx(0.43, abs=1e-4)
    assert m.base_p == 0.0
    assert set(np.unique(m.p)) == {0.0, UNI}


def chebyshev(m, cx=0, cy=0):
    return np.maximum(np.abs(m.coords[:, 0] - cx), np.abs(m.coords[:, 1] - cy))


def test_paper_map_shapes():
    b = get_map("b")
    r = chebyshev(b)
    assert np.all((b.p == RED) == (r >= 49))
    assert np.all((b.p == GRAY) == ((r >= 46) & (r <= 48)))
    c = get_map("c")
    d = [chebyshev(c, sx * 25, sy * 25) for sx in (-1, 1) for sy in (-1, 1)]
    near = np.min(d, axis=0)
    assert np.all(c.p[near <= 2] == RED)
    assert np.all(c.p[near == 3] == GRAY)
    assert np.all(c.p[chebyshev(c) == 50] == RED)
    dm = get_map("d")
    reds = {tuple(xy) for xy in dm.coords[dm.p == RED]}
    assert reds == {(25, 25), (25, -25), (-25, 25), (-25, -25)}
    near = np.min([chebyshev(dm, x, y) for x, y in reds], axis=0)
    assert np.all(dm.p[(near >= 1) & (near <= 4)] == GRAY)


@pytest.mark.parametrize("name", MAP_NAMES)
def test_data_files_equal_generators(name):
    assert data_file_text(name) == LAYOUTS[name]() == generate_layout(name)
    assert get_map(name) == parse_map(LAYOUTS[name](**layout_options(name)))


def test_main_check_and_write(tmp_path, monkeypatch, capsys):
    assert layouts_module.main(["--check"]) == 0
    monkeypatch.setattr(layouts_module, "DATA_DIR", tmp_path)
    assert layouts_module.main(["--check"]) == 1
    assert layouts_module.main([]) == 0
    for name in MAP_NAMES:
        assert (tmp_path / f"{name}.txt").read_text(encoding="utf-8") == data_file_text(name)
    assert layouts_module.main(["--check"]) == 0
    capsys.readouterr()


def test_module_runs_without_warnings():
    root = Path(__file__).resolve().parents[1]
    cmd = [sys.executable, "-W", "error", "-m", "ccpp_env.maps", "--check"]
    out = subprocess.run(cmd, cwd=root, capture_output=True, text=True, check=False)
    assert out.returncode == 0, out.stderr
    assert out.stderr == ""


def test_get_map_cache_and_options():
    assert get_map("b") is get_map("b")
    m = get_map("a", share=0.5, seed=7)
    assert count(m, UNI) == round(0.5 * 10201)
    with pytest.raises(ValueError, match=r"red_band.*half_size=10"):
        get_map("c", half_size=10)
    small = get_map(
        "c", half_size=10, red_band=(10, 10), gray_band=(9, 9), block_offset=5, block_size=3
    )
    assert (small.height, small.width, small.base) == (21, 21, (10, 10))
    assert (count(small, RED), count(small, GRAY)) == (4 * 9 + 80, 4 * 16 + 72)
    assert get_map("d", block_size=3).p[get_map("d", block_size=3).p == GRAY].size == 32


def test_get_map_bad_name_and_option():
    with pytest.raises(ValueError, match=r"'e'.*a, b, c, d"):
        get_map("e")
    with pytest.raises(TypeError, match=r"'shares'.*share, seed, half_size"):
        get_map("a", shares=0.5)


@pytest.mark.parametrize("bases", [["x"], ("centre",), None, "x", 1])
def test_get_map_bad_bases_is_a_value_error_naming_it(bases):
    # a list was a TypeError (unhashable type: 'list') that did not name bases
    message = f"bases={bases!r} is not valid; use one of 'centre', 'corners', 'blocks'"
    with pytest.raises(ValueError) as error:
        get_map("d", bases=bases)
    assert str(error.value) == message


def test_bases_off_a_small_map_are_off_the_map_not_a_wall():
    # was "cell (row -14, column -14) is a wall" for a cell that is not on the map at all
    with pytest.raises(ValueError) as error:
        get_map("a", bases="blocks", half_size=10)
    assert str(error.value) == (
        "bases='blocks' is not valid with half_size=10: its base at (x, y) = (-25, 25) is off "
        "the map, whose x and y lie in [-10, 10]; bases='blocks' needs half_size >= 25"
    )
    with pytest.raises(ValueError, match=r"half_size=24: its base at \(x, y\) = \(-25, 25\)"):
        get_map("a", bases="blocks", half_size=24)
    edge = get_map("a", bases="blocks", half_size=25)  # the blocks' centres are its corners
    assert (edge.height, edge.bases) == (51, ((0, 0), (0, 50), (50, 0), (50, 50)))


@pytest.mark.parametrize("offset", [10, 25, 40])
def test_block_bases_follow_the_blocks_block_offset(offset):
    # the bases stood at (+-25, +-25) whatever block_offset said: off the blocks' centres
    grid = get_map("d", bases="blocks", block_offset=offset)
    centre = grid.height // 2
    corners = {(centre - y, centre + x) for x in (-offset, offset) for y in (-offset, offset)}
    assert set(grid.bases) == corners
    for r, c in grid.bases:  # each at a red core's cell, amid the gray of its block
        assert grid.rows[r][c] == "B"
        assert (
            {grid.rows[r + dr][c + dc] for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1))}
            == {grid.rows[centre + offset + 1][centre + offset]}
            != {"."}
        )


@pytest.mark.parametrize(
    ("name", "options", "param"),
    [
        ("a", {"share": 1.5}, "share"),
        ("a", {"share": "0.5"}, "share"),
        ("a", {"seed": -1}, "seed"),
        ("a", {"half_size": 0}, "half_size"),
        ("b", {"red_band": (3, 2)}, "red_band"),
        ("b", {"gray_band": (40, 51)}, "gray_band"),
        ("b", {"red_band": (1.0, 2)}, "red_band"),
        ("c", {"block_size": 4}, "block_size"),
        ("c", {"ring_width": -1}, "ring_width"),
        ("c", {"block_offset": 48}, "block_offset"),
        ("d", {"block_offset": 3}, "block_offset"),
        ("d", {"core_size": 11}, "core_size"),
        ("d", {"block_size": 0}, "block_size"),
    ],
)
def test_layout_parameters_validated(name, options, param):
    with pytest.raises(ValueError, match=param):
        get_map(name, **options)


# ----------------------------------------------------------------- parsing


def test_tiny_walled_map():
    m = parse_map(TINY)
    assert (m.name, m.height, m.width, m.n_nodes, m.base, m.d_req) == (
        "custom",
        3,
        5,
        12,
        (1, 1),
        None,
    )
    assert m.has_walls
    assert m.rows == ("#..r#", ".B#g.", "..o..")
    rc = [(0, 1), (0, 2), (0, 3), (1, 0), (1, 1), (1, 3), (1, 4)]
    rc += [(2, 0), (2, 1), (2, 2), (2, 3), (2, 4)]
    assert m.node_rc.tolist() == [list(x) for x in rc]
    assert m.node_rc.dtype == np.int64 and m.coords.dtype == np.int64
    assert m.base_node == 4
    f = FLOOR
    assert m.p.tolist() == [f, f, RED, f, f, GRAY, f, f, f, 0.0, f, f]
    xy = [(0, 1), (1, 1), (2, 1), (-1, 0), (0, 0), (2, 0), (3, 0)]
    xy += [(-1, -1), (0, -1), (1, -1), (2, -1), (3, -1)]
    assert m.coords.tolist() == [list(x) for x in xy]
    assert m.node_index.tolist() == [[-1, 0, 1, 2, -1], [3, 4, -1, 5, 6], [7, 8, 9, 10, 11]]
    assert m.floor.tolist() == (m.node_index >= 0).tolist()
    assert m.p_grid.dtype == np.float64 and m.p_grid[0, 0] == 0.0 and m.p_grid[1, 2] == 0.0
    assert np.array_equal(m.p_grid[m.floor], m.p)


def test_gridmap_is_immutable():
    m = parse_map(TINY)
    for arr in (m.p_grid, m.floor, m.p, m.node_rc, m.coords, m.node_index):
        with pytest.raises(ValueError):
            arr[0] = 0
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.name = "x"  # type: ignore[misc]
    assert m == parse_map(TINY) and hash(m) == hash(parse_map(TINY))
    assert m != parse_map(TINY, base_p=0.5)
    assert "3x5" in repr(m)


def test_header_and_overrides():
    text = (
        "# a comment\n\nname: tiny\ndescription: a test\nd_req: 12.5\nbase_p: 0.25\n---\n\n" + TINY
    )
    m = parse_map(text)
    assert (m.name, m.description, m.d_req, m.base_p) == ("tiny", "a test", 12.5, 0.25)
    m = parse_map(text, name="other", d_req=3, base_p=0.0)
    assert (m.name, m.d_req, m.base_p) == ("other", 3.0, 0.0)
    m = parse_map("legend: x=0.02 .=0.5\n---\nBx.\r\n")
    assert m.p.tolist() == [1e-6, 0.02, 0.5]
    assert parse_map("B.  \n..\n\n").rows == ("B.", "..")


@pytest.mark.parametrize("m", [get_map(n) for n in MAP_NAMES] + [parse_map(TINY)], ids=repr)
def test_round_trip(m):
    back = parse_map(m.to_ascii(), base_p=m.base_p)
    assert back.rows == m.rows
    assert np.array_equal(back.floor, m.floor) and np.array_equal(back.p_grid, m.p_grid)
    text = format_data_file(
        m.rows, name=m.name, description=m.description, d_req=m.d_req, base_p=m.base_p
    )
    assert parse_map(text) == m


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("", "empty"),
        ("\n  \n", "empty"),
        ("name: x\n---\n", "empty"),
        ("B..\n..\n", r"row 2 \(1-based\) has width 2, expected width 3"),
        ("B..\n.x.\n", r"unknown symbol 'x' at row 2, column 2 \(1-based\).*'#'"),
        ("...\n...\n", "no base"),
        ("B", "at least 2"),
        ("B#\n##\n", "at least 2"),
        ("B.#.\n..#.\n", r"row 1, column 4 \(1-based\) is not reachable"),
        ("d_req: 0\n---\nB.\n", "d_req"),
        ("d_req: lots\n---\nB.\n", "d_req"),
        ("base_p: 2\n---\nB.\n", "base_p"),
        ("colour: red\n---\nB.\n", "header line 1"),
        ("name: a\nname: b\n---\nB.\n", "duplicate"),
        ("legend: x0.1\n---\nBx\n", "legend"),
    ],
)
def test_parse_errors(text, match):
    with pytest.raises(ValueError, match=match):
        parse_map(text)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"d_req": 0}, "d_req"),
        ({"d_req": -1.0}, "d_req"),
        ({"d_req": math.inf}, "d_req"),
        ({"base_p": 1.5}, "base_p"),
        ({"base_p": -0.1}, "base_p"),
        ({"base_p": math.nan}, "base_p"),
    ],
)
def test_parse_keyword_errors(kwargs, match):
    with pytest.raises(ValueError, match=match):
        parse_map("B.", **kwargs)


def test_legend_override():
    assert LEGEND["r"] == RED and LEGEND["#"] is None
    m = parse_map("Bxr\n...", legend={"x": 0.02, "r": 0.5})
    assert m.p.tolist() == [1e-6, 0.02, 0.5, 1e-6, 1e-6, 1e-6]
    assert parse_map("Bo").p.tolist() == [1e-6, 0.0]


@pytest.mark.parametrize(
    ("legend", "match"),
    [
        ({"x": 1.5}, r"legend\['x'\].*1\.5"),
        ({"x": -0.1}, r"legend\['x'\].*-0\.1"),
        ({"x": math.nan}, r"legend\['x'\].*nan"),
        ({"x": "0.1"}, r"legend\['x'\].*'0\.1'"),
        ({"x": True}, r"legend\['x'\].*True"),
        ({"#": 0.1}, r"legend symbol '#' \(value 0\.1\) is reserved"),
        ({"B": 0.1}, r"legend symbol 'B' \(value 0\.1\) is reserved"),
        ({"-": 0.1}, r"legend symbol '-'"),
        ({"xy": 0.1}, r"legend symbol 'xy' \(value 0\.1\)"),
        ({" ": 0.1}, r"legend symbol ' '"),
    ],
)
def test_bad_legend(legend, match):
    with pytest.raises(ValueError, match=match):
        parse_map("Bx", legend=legend)


def test_gridmap_constructor_validates():
    m = parse_map(TINY)
    fields = dict(name=m.name, rows=m.rows, p_grid=m.p_grid, floor=m.floor, base=m.base, d_req=None)
    assert GridMap(**fields) == m
    with pytest.raises(ValueError, match="p_grid must have shape"):
        GridMap(**{**fields, "p_grid": np.zeros((2, 2))})
    with pytest.raises(ValueError, match="base must be"):
        GridMap(**{**fields, "base": (0, 1)})
    with pytest.raises(ValueError, match=r"floor.*row 1, column 1"):
        GridMap(**{**fields, "floor": np.ones((3, 5), dtype=bool)})
    bad = m.p_grid.copy()
    bad[0, 0] = 0.5
    with pytest.raises(ValueError, match="0.0 on walls"):
        GridMap(**{**fields, "p_grid": bad})
    with pytest.raises(ValueError, match="d_req"):
        GridMap(**{**fields, "d_req": -2})
    source = m.p_grid.copy()
    copy = GridMap(**{**fields, "p_grid": source})
    source[0, 1] = 0.9
    assert copy.p_grid[0, 1] == FLOOR


def test_the_requirement_is_the_given_one_else_the_maps():
    from ccpp_env.maps import resolve_requirement

    paper, custom = ccpp_env.get_map("d"), ccpp_env.parse_map("#####\n#.B.#\n#####")
    assert resolve_requirement(None, paper) == paper.d_req == 110.0
    assert resolve_requirement(7.5, paper) == 7.5
    assert resolve_requirement(None, custom) is None
    assert ccpp_env.parallel_env(map_name="d", d_req=2.5).d_req == 2.5
    assert ccpp_env.parallel_env(map_str="#####\n#.B.#\n#####").d_req is None


ROOM = "name: room\nd_req: 2.0\n---\n#####\n#kB.#\n#####"


def test_a_map_spec_is_the_one_description_of_a_map_and_plays_what_it_says():
    from ccpp_env.maps import MAP_ARGUMENTS, MapSpec, map_spec, resolve_map

    assert MapSpec() == MapSpec("b") == MapSpec.of("b") == map_spec()
    assert MapSpec().grid_map() is ccpp_env.get_map("b")  # the packaged map, not a copy
    room = MapSpec(text=ROOM, legend={"k": 0.25})
    assert room == MapSpec("room", ROOM, legend=(("k", 0.25),))  # the label is the header's
    assert room.label == "room" and room.grid_map().p_grid[1, 1] == 0.25
    layout = MapSpec("a", options={"share": 0.3, "half_size": 10})
    assert layout.options == (("half_size", 10), ("share", 0.3))  # sorted pairs, hashable
    assert len({layout, MapSpec("a", options=(("share", 0.3), ("half_size", 10)))}) == 1
    for spec in (MapSpec("d"), room, layout):
        assert MapSpec.from_dict(spec.as_dict()) == spec
        assert set(spec.arguments()) <= set(MAP_ARGUMENTS)
        assert map_spec(**spec.arguments()) == spec and map_spec(spec) is spec
        assert resolve_map(**spec.arguments()) == spec.grid_map() == resolve_map(spec)
    assert MapSpec("d").as_dict() == {"map_name": "d"}  # the keys of older stores
    assert room.as_dict() == {"map_name": "room", "map_str": ROOM, "legend": {"k": 0.25}}
    assert room.arguments() == {"map_str": ROOM, "legend": {"k": 0.25}}
    trial = ccpp_env.run_trial(room, "pgs", ticks=60, n_agents=1, b_max=30.0)
    assert trial == ccpp_env.run_trial(map_str=ROOM, legend={"k": 0.25}, strategy="pgs",
                                       ticks=60, n_agents=1, b_max=30.0)  # fmt: skip
    assert ccpp_env.parallel_env(map_name=room).grid_map == room.grid_map()


@pytest.mark.parametrize(
    ("make", "error", "match"),
    [
        (lambda s: s.MapSpec("z"), ValueError, "map_name='z' is not valid"),
        (lambda s: s.MapSpec("b", legend={"k": 0.1}), ValueError, "legend applies to map_str"),
        (lambda s: s.MapSpec(text=ROOM, options={"share": 0.5}), ValueError, "paper maps"),
        (lambda s: s.MapSpec(text=b"B.."), TypeError, "map_str=b'B..' is not valid"),
        (lambda s: s.MapSpec("", ROOM), ValueError, "map_name='' is not valid"),
        (lambda s: s.MapSpec("a", options={"share": 2.0}), ValueError, "share"),
        (lambda s: s.MapSpec("a", options={"colour": 1}), TypeError, "colour"),
        (lambda s: s.MapSpec("a", options="share=0.5"), TypeError, "map_options='share=0.5'"),
        (lambda s: s.MapSpec(text="B.q"), ValueError, "column 3"),
        (lambda s: s.map_spec("d", "B.."), ValueError, "map_name='d' and map_str were both"),
        (
            lambda s: s.map_spec(s.MapSpec("d"), map_options={"share": 0.5}),
            ValueError,
            "a MapSpec holds its own",
        ),
        (lambda s: s.map_spec(legend=[("k", 0.1)]), TypeError, r"legend=\[\('k', 0.1\)\]"),
        (
            lambda s: s.resolve_map(ccpp_env.get_map("b"), legend={}),
            ValueError,
            "legend applies to map_str, not to a GridMap",
        ),
        (
            lambda s: s.resolve_map(ccpp_env.get_map("b"), map_options={"share": 0.5}),
            ValueError,
            "map_options apply to the paper maps, not to a GridMap",
        ),
    ],
)
def test_a_bad_map_spec_is_refused_on_construction_naming_the_argument(make, error, match):
    from ccpp_env.maps import spec

    with pytest.raises(error, match=match):
        make(spec)
