"""The fast paths of RS and of the tours dispatch give bit for bit what the plain loops give.

RS on an open grid sums the robots' distances to a candidate from per-row and per-column sums
(``_open_sums``) instead of over the robots; the tours dispatch takes each slot's meeting
search up where the last one stopped (``meeting``, ``Crews.search``) instead of searching
the cursor's path afresh. The plain algorithms are kept here as references: the sum over the
robots (``reference_repulsive``, which walled maps still run) and the search from scratch
(``reference_meeting``). Whole trials are compared with a reference path of the package
itself: an open map whose graph carries a distance table of the Manhattan distances (so RS
takes the sum over the robots; every distance is the same number) and whose meeting searches
are forgotten before every tick (so each one starts afresh). Nothing is stored: both sides
run in the test.
"""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

import ccpp_env
from ccpp_env.config import ModelConfig
from ccpp_env.controllers.tours.crews import cursor_node, meeting
from ccpp_env.controllers.tours.routes import Routes, plan_tours
from ccpp_env.core.graph import Graph, build_graph, distance
from ccpp_env.core.world import AGENT_DTYPE
from ccpp_env.planning.strategies import random_node, target_repulsive
from ccpp_env.planning.ties import offer
from ccpp_env.simulation import Simulation

TICKS = 20_000


@njit
def reference_repulsive(
    graph: Graph,
    agents: np.ndarray,
    i: int,
    n_rep: int,
    farthest: bool,
    include_self: bool,
    rng: np.random.Generator,
    distinct: bool,
) -> int:
    """RS as it was: every candidate sums d(v^j, v) over the robots, O(N_rep n)."""
    pos = agents[i].position
    m = graph.p.shape[0]
    best_v, best_score, ties = pos, 0.0, 0
    n_samples = min(n_rep, m - 1) if distinct else n_rep
    drawn = np.empty(n_samples if distinct else 0, dtype=np.int64)
    for s in range(n_samples):
        v = random_node(m, pos, rng)
        while distinct and v in drawn[:s]:
            v = random_node(m, pos, rng)
        if distinct:
            drawn[s] = v
        total = 0
        for j in range(agents.shape[0]):
            if j != i or include_self:
                total += distance(graph, agents[j].position, v)
        take, best_score, ties = offer(float(total if farthest else -total), best_score, ties, rng)
        if take:
            best_v = v
    return best_v


@njit
def reference_meeting(graph: Graph, routes: Routes, k: int, t: int) -> tuple[int, int, int]:
    """The meeting search as it was: from tick t along the cursor's path, every call."""
    w = routes.slot_walk[k]
    length = routes.walk_start[w + 1] - routes.walk_start[w]
    limit = t + int(length / routes.walk_speed[w]) + 2 * length + 2
    previous, steps = cursor_node(routes, k, t - 1), 0
    for tau in range(t, limit):
        x = cursor_node(routes, k, tau)
        if x != previous:
            steps += 1
            previous = x
        if distance(graph, graph.base, x) <= tau - t:
            return tau, x, steps
    return limit, graph.base, steps


def open_graph(height: int, width: int) -> Graph:
    floor = np.ones((height, width), dtype=bool)
    return build_graph(floor, np.full((height, width), 0.001), (height // 2, width // 2))


def with_table(graph: Graph) -> Graph:
    """``graph`` with a distance table of its Manhattan distances (the walled-map path)."""
    rows, cols = (graph.rc[:, axis].astype(np.int16) for axis in (0, 1))
    table = np.abs(rows[:, None] - rows[None, :])
    table += np.abs(cols[:, None] - cols[None, :])
    table.flags.writeable = False
    return graph._replace(open_grid=False, dist=table)


def fleets(m: int, rng: np.random.Generator) -> list[np.ndarray]:
    """Robot positions: single robots, pairs, fleets up to 500, crowded on a few nodes."""
    out = []
    for n in (1, 2, 3, 20, 100, 500):
        out.append(rng.integers(0, m, n))
        out.append(rng.choice(rng.integers(0, m, 3), n))  # several robots on each node
    out.append(np.array([0, m - 1, m - 1, 0]))  # corners
    return out


@pytest.mark.parametrize("distinct", [False, True])
@pytest.mark.parametrize("include_self", [False, True])
@pytest.mark.parametrize("farthest", [True, False])
def test_rs_on_an_open_grid_matches_the_sum_over_the_robots(farthest, include_self, distinct):
    # The same target and the same random draws after it, decision by decision.
    draws = np.random.default_rng(17)
    for height, width in ((201, 201), (1, 2), (3, 5), (7, 40), (40, 1)):
        graph = open_graph(height, width)
        assert graph.open_grid
        m = graph.p.shape[0]
        for positions in fleets(m, draws):
            agents = np.zeros(len(positions), dtype=AGENT_DTYPE)
            agents["position"] = positions
            for n_rep in (1, 7, 100):
                seed = int(draws.integers(2**32))
                fast, slow = np.random.default_rng(seed), np.random.default_rng(seed)
                for _ in range(5):
                    i = int(draws.integers(len(positions)))
                    args = (graph, agents, i, n_rep, farthest, include_self)
                    got = target_repulsive(*args, fast, distinct)
                    assert got == reference_repulsive(*args, slow, distinct), (height, width)
                    assert fast.bit_generator.state == slow.bit_generator.state


def test_rs_on_a_walled_map_is_the_sum_over_the_robots(walled_map):
    graph = Simulation(walled_map, ModelConfig(n_agents=1), 0, capacity=1).static.graph
    assert not graph.open_grid
    agents = np.zeros(6, dtype=AGENT_DTYPE)
    agents["position"] = [0, 3, 3, 5, graph.p.shape[0] - 1, 1]
    fast, slow = np.random.default_rng(3), np.random.default_rng(3)
    for i in range(6):
        for distinct in (False, True):
            args = (graph, agents, i, 100, True, False)
            assert target_repulsive(*args, fast, distinct) == reference_repulsive(
                *args, slow, distinct
            )
    assert fast.bit_generator.state == slow.bit_generator.state


def tour_cases(walled_map: ccpp_env.GridMap) -> list[tuple[Graph, Routes]]:
    cases = []
    for grid in [ccpp_env.get_map(name) for name in "abcd"] + [walled_map]:
        graph = Simulation(grid, ModelConfig(n_agents=1), 0, capacity=1).static.graph
        assert grid.d_req is not None
        cases.append((graph, plan_tours(graph, grid.d_req, 0.1).routes))
    return cases


def test_the_resumed_meeting_search_is_the_search_from_scratch(walled_map):
    # Departure ticks one apart (the dispatch's pattern), repeated, with gaps of every size
    # and going back: each answer is the plain search's, (tau, x, steps) alike.
    moves = np.random.default_rng(5)
    resumed = 0
    for graph, routes in tour_cases(walled_map):
        n_slots = routes.slot_walk.shape[0]
        search = np.full((n_slots, 3), -1, dtype=np.int64)
        for k in range(n_slots):
            t = 1
            for call in range(3000):
                t0, scanned = search[k, 0], search[k, 1]
                resumed += int(0 <= t0 <= t <= scanned)
                got = meeting(graph, routes, search, k, t)
                assert got == reference_meeting(graph, routes, k, t), (k, t)
                if call % 500 == 499:
                    t = max(1, t - int(moves.integers(0, 400)))  # back in time
                else:
                    t += int(moves.choice([0, 1, 1, 1, 1, 2, 5, 30, 400]))
    assert resumed > 10_000  # most searches took up an earlier one


def reference_trial(grid: ccpp_env.GridMap, strategy: str, seed: int, table: np.ndarray,
                    **options: object) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """D and C of ``run_trial`` through the plain algorithms (module docstring)."""
    config = ModelConfig.from_options(strategy=strategy, **options)
    windows = TICKS // config.window
    sim = Simulation(grid, config, seed, windows)
    m = sim.static.graph.p.shape[0]
    assert sim.static.graph.open_grid and table.shape == (m, m)  # open grids of one shape
    graph = sim.static.graph._replace(open_grid=False, dist=table)
    sim.static = sim.static._replace(graph=graph)
    search = getattr(sim.episode.controller, "search", None)  # tours' meeting searches
    if search is None:
        sim.run(TICKS)
    else:
        for _ in range(TICKS):
            search[:, 0] = -1  # forget every search: each starts afresh, as it used to
            sim.run(1)
    sim.close()
    n = int(sim.episode.metrics.window[0]["n_closed"])
    return sim.episode.metrics.D[:n].copy(), sim.episode.metrics.C[:n].copy()


@pytest.fixture(scope="module")
def manhattan_table() -> np.ndarray:
    """The distance table of the paper maps (all four are open 101 x 101 grids)."""
    grid = ccpp_env.get_map("a")
    graph = build_graph(grid.floor, grid.p_grid, grid.base)
    assert graph.open_grid
    return with_table(graph).dist


CASES: list[tuple[str, str, dict[str, object]]] = [
    (name, strategy, {}) for name in "abcd" for strategy in ("rs", "amtds-esc", "tours")
]
#: On map d with B_max = 900, 3 far B_cons > B_max: no crew is ever too full to search.
CASES.append(("d", "tours", {"b_max": 900.0, "n_agents": 60}))


@pytest.mark.filterwarnings("ignore:strategy='tours' needs about")
@pytest.mark.parametrize(("name", "strategy", "options"), CASES)
def test_trials_match_the_plain_algorithms(name, strategy, options, manhattan_table):
    grid = ccpp_env.get_map(name)
    for seed in (0, 1, 2):
        trial = ccpp_env.run_trial(name, strategy, ticks=TICKS, seed=seed, **options)
        d, c = reference_trial(grid, strategy, seed, manhattan_table, **options)
        np.testing.assert_array_equal(trial.D, d)
        np.testing.assert_array_equal(trial.C, c)
