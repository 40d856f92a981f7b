"""Walled maps too large for a distance table: the cache of distance fields.

A walled map of more than ``MAX_TABLE_NODES`` nodes keeps the bases' fields and a cache of
others instead of the m x m table. The rules: every distance is the table's, whatever the
cache holds (a trial is the same bit for bit), the bases' fields stay, the cache never holds
more than its rows, a copy or a pickle starts with the pinned fields only, and a map whose
distances could overflow an int16 is refused by name. Small maps are forced onto fields by
setting ``MAX_TABLE_NODES`` to 0 and the cache shrunk to a few rows, so that fields are
replaced all the time.
"""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

import ccpp_env
import ccpp_env.core.fields as fields_module
import ccpp_env.core.graph as graph_module
from ccpp_env.core.dirt import ARRIVED, REMAINING, VACUUMED
from ccpp_env.core.fields import PINNED
from ccpp_env.core.graph import build_graph, distance, distances_from, within_one_move
from ccpp_env.simulation import Simulation

#: 9 rows x 13 columns: walls that force detours, two bases, three dirt classes.
MAZE = """
#############
#x...#..y..B#
#.##.#.###..#
#.#..y...#.x#
#.#.####.#..#
#y..#..x.#.##
###.#.##...y#
#B....#x....#
#############
"""
MAZE_LEGEND = {"x": 0.05, "y": 0.01}


@pytest.fixture
def fields_only(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every walled map keeps fields, in a cache of the bases' rows and four more."""
    monkeypatch.setattr(graph_module, "MAX_TABLE_NODES", 0)
    monkeypatch.setattr(fields_module, "FIELD_CACHE_BYTES", 1)


@pytest.fixture(scope="module")
def maze() -> ccpp_env.GridMap:
    return ccpp_env.parse_map(MAZE, legend=MAZE_LEGEND, d_req=3.0, name="maze")


def _graph(grid: ccpp_env.GridMap, robots: int = 1) -> graph_module.Graph:
    return build_graph(grid.floor, grid.p_grid, grid.base, grid.bases, robots=robots)


def test_every_distance_is_the_tables_whatever_the_cache_holds(maze, monkeypatch):
    table = _graph(maze)
    assert table.dist.shape == (len(table.p),) * 2 and table.fields.capacity == 0
    monkeypatch.setattr(graph_module, "MAX_TABLE_NODES", 0)
    monkeypatch.setattr(fields_module, "FIELD_CACHE_BYTES", 1)
    fields = _graph(maze)
    m, cache = len(fields.p), fields.fields
    assert fields.dist.shape == (0, 0) and cache.capacity == 2 + 4  # two bases, four more
    pairs = np.random.default_rng(0).permutation([(a, b) for a in range(m) for b in range(m)])
    for a, b in pairs:  # in random order, so that fields come and go
        assert distance(fields, a, b) == distance(table, a, b)
        assert within_one_move(fields, a, b) == (distance(table, a, b) <= 1)
    assert cache.searches[0] > cache.capacity  # fields were replaced
    pinned = cache.stamp == PINNED
    assert sorted(cache.source[pinned]) == sorted(fields.bases)  # the bases' fields stayed
    assert (cache.slot[cache.source[cache.source >= 0]] == np.flatnonzero(cache.source >= 0)).all()
    assert (cache.slot >= 0).sum() == (cache.source >= 0).sum() <= cache.capacity
    for node in (0, m // 2, m - 1, int(fields.bases[1])):
        assert (distances_from(fields, node) == distances_from(table, node)).all()


def test_the_cache_holds_two_fields_a_robot_within_its_memory():
    assert fields_module.cache_capacity(1000, 2, 10) == 2 + fields_module.MIN_CACHE_FIELDS
    assert fields_module.cache_capacity(1000, 2, 100) == 2 + 200
    m = 249_001  # 501 x 501 with a wall border: 498 KB a field
    affordable = fields_module.FIELD_CACHE_BYTES // (2 * m)
    assert fields_module.cache_capacity(m, 1, 500) == 1 + 1000 < affordable
    assert fields_module.cache_capacity(m, 1, 600) == affordable == 1078  # 512 MiB
    assert fields_module.cache_capacity(10**8, 3, 1) == 3 + 4  # never fewer than four free


def test_a_pickled_or_copied_graph_keeps_only_the_bases_fields(maze, fields_only):
    graph = _graph(maze)
    for a in range(len(graph.p)):
        distance(graph, 0, a)  # fills rows
    for clone in (pickle.loads(pickle.dumps(graph)), copy.deepcopy(graph)):
        cache = clone.fields
        assert cache.capacity == graph.fields.capacity and cache.searches[0] == 2
        assert sorted(cache.source[cache.source >= 0]) == sorted(graph.bases)
        assert all(distance(clone, a, 5) == distance(graph, a, 5) for a in range(len(graph.p)))


def test_a_map_whose_distances_could_overflow_int16_is_refused(maze, fields_only, monkeypatch):
    monkeypatch.setattr(fields_module, "MAX_FIELD_DISTANCE", 20)
    with pytest.raises(ValueError, match=r"no node may lie more than 10 moves from the base"):
        _graph(maze)


def _trial(grid: ccpp_env.GridMap, strategy: str, regime: str, **options) -> ccpp_env.TrialResult:
    return ccpp_env.run_trial(grid, strategy, regime, ticks=3000, seed=4, **options)


@pytest.mark.parametrize(
    ("strategy", "regime", "options"),
    [
        ("amtds-esc", "usual", {"n_agents": 4}),
        ("amtds-esc", "both", {"n_agents": 4}),
        ("amtds-esc", "both", {"n_agents": 4, "known_p": False}),
        ("bnps", "usual", {"n_agents": 4}),
        ("rs", "usual", {"n_agents": 4}),
        ("r", "usual", {"n_agents": 4, "charge_at": "nearest"}),
        ("pgs", "return", {"n_agents": 4}),
        ("tours", "usual", {"n_agents": 10}),
    ],
)
def test_a_trial_is_the_same_bit_for_bit_with_fields(maze, monkeypatch, strategy, regime, options):
    if strategy == "tours":  # tours plans from one base
        maze = ccpp_env.parse_map(MAZE.replace("B#\n#.##", ".#\n#.##"), legend=MAZE_LEGEND,
                                  d_req=3.0)  # fmt: skip
    with_table = _trial(maze, strategy, regime, **options)
    monkeypatch.setattr(graph_module, "MAX_TABLE_NODES", 0)
    monkeypatch.setattr(fields_module, "FIELD_CACHE_BYTES", 1)
    with_fields = _trial(maze, strategy, regime, **options)
    assert with_fields.energy == with_table.energy > 0
    assert with_fields.dirt_vacuumed == with_table.dirt_vacuumed > 0
    np.testing.assert_array_equal(with_fields.D, with_table.D)
    np.testing.assert_array_equal(with_fields.q, with_table.q)
    assert with_fields.actions == with_table.actions


def test_the_env_steps_the_same_with_fields(maze, monkeypatch):
    def play(env_seed: int) -> list:
        env = ccpp_env.parallel_env(map_name=maze, n_agents=3, max_cycles=80, action_mode="move")
        observations, _ = env.reset(seed=env_seed)
        rng, seen = np.random.default_rng(1), []
        while env.agents:
            actions = {}
            for agent in env.agents:
                mask = observations[agent]["action_mask"]
                actions[agent] = int(rng.choice(np.flatnonzero(mask)))
            observations, rewards, *_ = env.step(actions)
            seen.append(({a: o["observation"] for a, o in observations.items()}, rewards))
        return seen

    with_table = play(5)
    monkeypatch.setattr(graph_module, "MAX_TABLE_NODES", 0)
    monkeypatch.setattr(fields_module, "FIELD_CACHE_BYTES", 1)
    with_fields = play(5)
    assert len(with_fields) == len(with_table) == 80
    for (obs_f, rew_f), (obs_t, rew_t) in zip(with_fields, with_table, strict=True):
        assert rew_f == rew_t
        for agent, obs in obs_t.items():
            np.testing.assert_array_equal(obs_f[agent], obs)


@pytest.mark.slow
def test_a_walled_map_of_501_x_401_runs_and_keeps_the_core_invariants():
    """A walled map of 160,000 nodes (five times the table's limit): rooms, doors, two bases."""
    height, width = 401, 501
    floor = np.ones((height, width), dtype=bool)
    floor[[0, -1], :] = floor[:, [0, -1]] = False
    for c in range(100, width - 1, 100):  # walls across, each with two doors
        floor[1:-1, c] = False
        floor[[height // 4, 3 * height // 4], c] = True
    rows = ["".join("." if cell else "#" for cell in line) for line in floor]
    rows[200] = rows[200][:250] + "B" + rows[200][251:]
    rows[100] = rows[100][:50] + "B" + rows[100][51:]
    text = "\n".join(rows)
    text = text.replace("." * 40, "x" + "." * 39)  # some dirtier cells
    grid = ccpp_env.parse_map(text, legend={"x": 1e-4}, d_req=50.0, name="halls")
    sim = Simulation(grid, ccpp_env.ModelConfig(n_agents=30, regime="both"), seed=2, capacity=100)
    graph = sim.static.graph
    assert graph.dist.shape == (0, 0) and len(graph.p) > 5 * graph_module.MAX_TABLE_NODES
    sim.run(4000)
    dirt = sim.episode.dirt.counters
    assert dirt[ARRIVED] == dirt[VACUUMED] + dirt[REMAINING] and dirt[VACUUMED] > 0
    agents = sim.episode.world.agents
    assert ((agents["battery"] >= 0) & (agents["battery"] <= agents["b_max"])).all()
    cache = graph.fields
    assert cache.searches[0] > len(graph.bases)  # targets' fields were searched for
    assert (cache.source >= 0).sum() <= cache.capacity == len(graph.bases) + 64
    # a robot always has the energy to reach its home from where it stands (never stranded)
    home = np.array([distance(graph, int(a["position"]), int(a["home"])) for a in agents])
    assert (agents["battery"] >= agents["b_cons"] * home).all()
