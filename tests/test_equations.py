"""One test (or a few) per equation of the paper, on tiny non-square maps, with exact values.

Statistical tests use fixed seeds and a tolerance of 5 standard deviations per category.
Node numbering is row-major over the floor cells (walls skipped); the maps below list it.
"""

import math
from collections import Counter, deque

import numpy as np
import pytest

from ccpp_env import ModelConfig, parse_map
from ccpp_env.core.dirt import (
    ARRIVED,
    REMAINING,
    VACUUMED,
    arrive_dirt,
    count_table,
    init_dirt,
    sample_gap,
    vacuum,
)
from ccpp_env.core.graph import build_graph, distance
from ccpp_env.core.metrics import accumulate_metrics, close_window, init_metrics
from ccpp_env.core.visit_order import NONE, init_visit_order, record_visit
from ccpp_env.core.world import Act, Battery, init_world, step_world
from ccpp_env.planning.codes import PathRule
from ccpp_env.planning.energy_saving import (
    action_probability,
    estimate_requirement,
    importance,
    past_rates,
    requirement_met,
)
from ccpp_env.planning.meta import select_strategy, trip_reward, update_q
from ccpp_env.planning.neighbourhood import build_class_rows, dirtiest_neighbour
from ccpp_env.planning.paths import can_reach, next_step, planned_path_dirt
from ccpp_env.planning.strategies import (
    expected_dirt,
    target_bnps,
    target_pgs,
    target_pgs_scan,
    target_random,
    target_repulsive,
)
from ccpp_env.simulation import Simulation

# 3x5, a wall in column 2 of rows 0-1.  Nodes:   0 1 # 2 3 / 4 5 # 6 7 / 8 9 10 11 12
WALLED = "B.#..\n..#..\n.....\n"
# The same layout, every node red (1e-3) except the base (1e-6) and node 6 (gray, 1e-4).
WALLED_R = "Br#rr\nrr#gr\nrrrrr\n"
# 2x4 open grid.  Nodes: 0 1 2 3 / 4 5 6 7
OPEN = "B...\n....\n"
# 2x4 with one wall.  Nodes: 0 1 2 # / 3 4 5 6
SMALL = "B..#\n.r..\n"
BATTERY = Battery(2700.0, 3.0, 1.0)
P_RED = 1e-3


def build(text, legend=None, base_p=None):
    grid_map = parse_map(text, legend=legend or {}, base_p=base_p)
    return grid_map, build_graph(grid_map.floor, grid_map.p_grid, grid_map.base)


def bfs_table(graph):
    """Independent all-pairs BFS over ``graph.neighbours``."""
    m = len(graph.p)
    table = np.full((m, m), -1)
    for s in range(m):
        table[s, s], queue = 0, deque([s])
        while queue:
            u = queue.popleft()
            for w in graph.neighbours[u]:
                if w >= 0 and table[s, w] < 0:
                    table[s, w] = table[s, u] + 1
                    queue.append(w)
    return table


def assert_frequencies(draws, probs, sigmas=5.0):
    """Each category's count lies within ``sigmas`` binomial SDs of n q; q = 0 never drawn."""
    n, counts = len(draws), Counter(int(v) for v in draws)
    assert set(counts) <= {v for v, q in probs.items() if q > 0}, counts
    for v, q in probs.items():
        assert abs(counts[v] - n * q) <= sigmas * math.sqrt(n * q * (1 - q)) + 1e-9, (v, counts)


def visit_order_from(p, t_visit):
    """A VisitOrder consistent with ``t_visit`` (0 = never cleaned, still pooled)."""
    order = init_visit_order(p)
    for v in np.argsort(t_visit, kind="stable"):
        if t_visit[v] > 0:
            record_visit(order.nodes, order.classes, order.pool, int(v))
    return order


# --------------------------------------------------------------- eq. (2) and the graph
def test_eq2_expected_dirt_is_p_times_time_since_visit():
    assert expected_dirt(1e-3, 250, 50) == 1e-3 * 200
    assert expected_dirt(0.25, 7, 3) == 1.0  # 0.25 * 4
    assert expected_dirt(0.0, 10**6, 0) == 0.0
    assert expected_dirt(0.5, 9, 9) == 0.0  # cleaned this tick


@pytest.mark.parametrize(
    "text, exact",
    [(OPEN, {(0, 7): 4, (1, 6): 2}),  # Manhattan: |dr| + |dc|
     (WALLED, {(1, 2): 6, (0, 3): 8})],  # Manhattan 2 and 4; around the wall 6 and 8
)  # fmt: skip
def test_graph_distance_manhattan_on_open_grid_bfs_table_with_walls(text, exact):
    _, g = build(text)
    m, open_grid = len(g.p), "#" not in text
    assert g.open_grid == open_grid and g.dist.shape == ((0, 0) if open_grid else (m, m))
    table = bfs_table(g)
    for a in range(m):
        for b in range(m):
            assert distance(g, a, b) == table[a, b] == table[b, a]
            if open_grid:
                assert table[a, b] == abs(g.rc[a] - g.rc[b]).sum()
    assert {pair: distance(g, *pair) for pair in exact} == exact


def test_graph_neighbour_order_is_north_south_west_east():
    _, g = build(WALLED)
    assert list(g.neighbours[5]) == [1, 9, 4, -1]  # (1,1): N (0,1), S (2,1), W (1,0), E wall
    assert list(g.neighbours[0]) == [-1, 4, -1, 1]  # corner (0,0)
    assert list(g.neighbours[10]) == [-1, -1, 9, 11]  # (2,2): wall above, bottom edge
    assert list(g.rc[2]) == [0, 3] and g.node_index[1, 2] == -1


# --------------------------------------------------------------------------- eq. (1)
@pytest.mark.parametrize(
    "text, amount",
    [("Bxoo\noo#o\n", [0, 1, 0, 0, 0, 0, 0]),  # one node with P = 1
     ("Bxx#\nxooo\n", [0, 1, 1, 1, 0, 0, 0])],  # a class of three nodes with P = 1
)  # fmt: skip
def test_eq1_p_one_nodes_get_one_piece_every_tick_p_zero_never(text, amount):
    _, g = build(text, legend={"x": 1.0}, base_p=0.0)
    amount = np.array(amount)
    rng = np.random.default_rng(1)
    dirt = init_dirt(g.p, rng)
    for t in range(1, 11):
        assert arrive_dirt(dirt, t, rng) == amount.sum()
        assert list(dirt.amount) == list(t * amount)  # P = 0 nodes stay clean


@pytest.mark.parametrize("n, p", [(5, 0.3), (12, 0.05), (3, 0.9), (40, 1e-3), (1, 1.0), (3, 1.0)])
def test_count_table_is_binomial_cdf_given_at_least_one(n, p):
    q = 1.0 - (1.0 - p) ** n
    pmf = [math.comb(n, k) * p**k * (1.0 - p) ** (n - k) / q for k in range(1, n + 1)]
    direct = np.cumsum(pmf)  # P(K <= k | K >= 1), k = 1..n
    table = count_table(n, p)
    assert 1 <= len(table) <= n and table[-1] == 1.0
    np.testing.assert_allclose(table[:-1], direct[: len(table) - 1], rtol=0, atol=1e-12)
    assert direct[len(table) - 1] >= 1.0 - 1e-12, "P(K <= len(table) | K >= 1) < 1"


# 3x5, P = 0.3 on x (5 nodes), 0.05 on y and the base (5), 0 on o (3).
STAT_MAP = "Bxx#y\nxyyoo\nyx#xo\n"
STAT_LEGEND = {"x": 0.3, "y": 0.05}


def test_eq1_total_arrivals_mean_and_counters_conserve():
    _, g = build(STAT_MAP, STAT_LEGEND, base_p=0.05)
    rng = np.random.default_rng(3)
    dirt = init_dirt(g.p, rng)
    n_ticks, total = 4000, 0
    for t in range(1, n_ticks + 1):
        total += arrive_dirt(dirt, t, rng)
        vacuum(dirt.amount, dirt.counters, int(rng.integers(len(g.p))))
        arrived, vacuumed, remaining = dirt.counters[[ARRIVED, VACUUMED, REMAINING]]
        assert arrived - vacuumed == remaining == dirt.amount.sum() and arrived == total
    # mean T sum P_v = 4000 * 1.75 = 7000, SD sqrt(T sum P(1-P)) = sqrt(5150) ~ 71.8
    assert abs(total - n_ticks * g.p.sum()) <= 5 * math.sqrt(n_ticks * (g.p * (1 - g.p)).sum())


@pytest.mark.slow  # 4-7 s: the fast tier leaves it to make test
def test_eq1_per_node_counts_are_binomial_mean_and_variance():
    _, g = build(STAT_MAP, STAT_LEGEND, base_p=0.05)
    rng = np.random.default_rng(4)
    dirt = init_dirt(g.p, rng)
    reps, n_ticks, t = 1000, 40, 0
    counts = np.zeros((reps, len(g.p)))
    for r in range(reps):  # disjoint windows of a memoryless process are independent
        for _ in range(n_ticks):
            t += 1
            arrive_dirt(dirt, t, rng)
        counts[r] = dirt.amount
        for v in range(len(g.p)):
            vacuum(dirt.amount, dirt.counters, v)
    for v, p in enumerate(g.p):
        if p == 0.0:
            assert counts[:, v].max() == 0
            continue
        mean, var = n_ticks * p, n_ticks * p * (1 - p)
        pmf = [math.comb(n_ticks, k) * p**k * (1 - p) ** (n_ticks - k) for k in range(41)]
        mu4 = sum(q * (k - mean) ** 4 for k, q in enumerate(pmf))
        assert abs(counts[:, v].mean() - mean) <= 5 * math.sqrt(var / reps)
        assert abs(counts[:, v].var(ddof=1) - var) <= 5 * math.sqrt((mu4 - var**2) / reps)
    # two nodes of one class are independent: covariance ~ 0 (SD ~ var / sqrt(reps))
    cov = np.cov(counts[:, 1], counts[:, 2])[0, 1]
    assert abs(cov) <= 5 * n_ticks * 0.3 * 0.7 / math.sqrt(reps)


def test_sample_gap_is_geometric():
    rng = np.random.default_rng(5)
    q, n = 0.2, 20000
    gaps = np.array([sample_gap(math.log1p(-q), rng) for _ in range(n)])
    assert gaps.min() >= 1
    assert abs(gaps.mean() - 1 / q) <= 5 * math.sqrt((1 - q) / q**2 / n)  # mean 5, var 20
    for k in (1, 3):  # P(gap > k) = (1 - q)^k
        tail = (1 - q) ** k
        assert abs((gaps > k).mean() - tail) <= 5 * math.sqrt(tail * (1 - tail) / n)
    assert sample_gap(-math.inf, rng) == 1  # q = 1: every tick


# ------------------------------------------------------------------- eqs. (3)-(5)
def small_world(n_agents, battery=2700.0, positions=None, robot=BATTERY):
    _, g = build(SMALL)
    world = init_world(n_agents, len(g.p), g.base, np.full(n_agents, battery), robot)
    if positions is not None:
        world.agents["position"] = positions
    return world, init_dirt(g.p, np.random.default_rng(0)), init_visit_order(g.p)


def put_dirt(dirt, v, k):
    dirt.amount[v] += k
    dirt.counters[ARRIVED] += k
    dirt.counters[REMAINING] += k


def step(state, kinds, targets, t):
    world, dirt, order = state
    kinds, targets = np.array(kinds, dtype=np.int64), np.array(targets, dtype=np.int64)
    return step_world(world, dirt, order, kinds, targets, t)


def test_eq3_eq5_moving_costs_b_cons_staying_and_charging_cost_zero():
    world = (state := small_world(3, battery=2000.0))[0]
    # agent 0 moves 0 -> 1, agent 1 "moves" to its own node (stays), agent 2 charges
    assert step(state, [Act.MOVE, Act.MOVE, Act.CHARGE], [1, 0, 0], 1) == 3.0  # fleet energy
    assert list(world.agents["position"]) == [1, 0, 0]
    assert list(world.agents["energy"]) == [3.0, 0.0, 0.0]  # E_t(i) = B_cons when moving
    assert list(world.agents["battery"]) == [1997.0, 2000.0, 2001.0]


@pytest.mark.parametrize(
    "b_max, k_charge, b0, ticks",
    [(2700.0, 2.0, 2698.5, 3), (10.0, 4.0, 7.0, 12), (2700.0, 1.0, 2699.75, 1)],
)
def test_eq4_charge_adds_one_over_k_and_caps_at_b_max(b_max, k_charge, b0, ticks):
    # full after k_charge (B_max - b) ticks: 2*1.5 = 3, 4*3 = 12, ceil(0.25) = 1 (capped)
    state, n = small_world(1, battery=b0, robot=Battery(b_max, 3.0, k_charge)), 0
    while state[0].agents[0].battery < b_max:
        n += 1
        assert step(state, [Act.CHARGE], [0], n) == 0.0
        assert state[0].agents[0].battery == min(b_max, b0 + n / k_charge)
    assert n == ticks
    step(state, [Act.CHARGE], [0], n + 1)
    assert state[0].agents[0].battery == b_max


def test_each_robot_moves_and_charges_with_its_own_battery():
    robots = Battery(np.array([10.0, 100.0]), np.array([1.0, 4.0]), np.array([1.0, 0.5]))
    world = (state := small_world(2, battery=5.0, robot=robots))[0]
    assert step(state, [Act.MOVE, Act.MOVE], [1, 1], 1) == 5.0  # B_cons 1 and 4, eqs. (3), (5)
    assert list(world.agents["battery"]) == [4.0, 1.0]
    step(state, [Act.CHARGE, Act.CHARGE], [1, 1], 2)  # 1 / k_charge: 1 and 2, eq. (4)
    assert list(world.agents["battery"]) == [5.0, 3.0]


def test_charge_cleans_the_base_rest_does_not_clean():
    world, dirt, order = state = small_world(2, positions=[0, 4])
    put_dirt(dirt, 0, 2)
    put_dirt(dirt, 4, 3)
    step(state, [Act.CHARGE, Act.REST], [0, 4], 7)
    assert list(world.agents["vacuumed"]) == [2, 0]
    assert list(dirt.amount[[0, 4]]) == [0, 3] and list(world.t_visit[[0, 4]]) == [7, 0]
    assert world.agents[1].battery == 2700.0 and world.agents[1].energy == 0.0
    assert not world.visited[1, 4] and world.agents[1].n_visited == 1  # resting is no visit
    step(state, [Act.REST, Act.MOVE], [0, 4], 8)  # now stay (MOVE to own node): cleans
    assert world.agents[1].vacuumed == 3 and world.t_visit[4] == 8 and world.visited[1, 4]


def test_two_agents_on_one_node_lower_index_gets_the_dirt():
    world, dirt, order = state = small_world(3, positions=[0, 1, 0])
    put_dirt(dirt, 1, 4)
    assert step(state, [Act.MOVE, Act.MOVE, Act.MOVE], [1, 1, 1], 5) == 6.0  # agents 0, 2 move in
    assert list(world.agents["vacuumed"]) == [4, 0, 0]
    assert list(dirt.counters) == [4, 4, 0] and world.t_visit[1] == 5


def test_t_visit_and_visited_bookkeeping():
    world, dirt, order = state = small_world(2)
    for t, v in enumerate([1, 2, 1, 0], start=1):  # agent 0 walks 0-1-2-1-0, agent 1 stays
        step(state, [Act.MOVE, Act.MOVE], [v, 0], t)
    assert world.clock[0] == 4
    assert list(world.t_visit[:3]) == [4, 3, 2] and world.t_visit[3:].max() == 0
    assert list(world.agents["n_visited"]) == [3, 1]
    assert list(world.visited_list[0, :3]) == [0, 1, 2] and world.visited_list[1, 0] == 0
    assert set(np.flatnonzero(world.visited[0])) == {0, 1, 2}
    assert set(np.flatnonzero(world.visited[1])) == {0}


# ------------------------------------------------------------------- eqs. (7)-(8)
def test_eq7_eq8_windows_partial_last_window_and_ring():
    metrics = init_metrics(3, 2)
    dirt, energy = [1, 2, 3, 4, 5, 6, 7, 8], [0.0, 3.0, 6.0, 6.0, 6.0, 3.0, 6.0, 3.0]
    closed = [accumulate_metrics(metrics, d, e) for d, e in zip(dirt, energy, strict=True)]
    assert closed == [False, False, True, False, False, True, False, False]
    # window 0: D = 6/3 = 2, C = 9/3 = 3; window 1: D = 15/3 = 5, C = 15/3 = 5
    assert list(metrics.D) == [2.0, 5.0] and list(metrics.C) == [3.0, 5.0]
    close_window(metrics)  # partial window of 2 ticks: D = 15/2, C = 9/2, into slot 2 % 2 = 0
    assert list(metrics.D) == [7.5, 5.0] and list(metrics.C) == [4.5, 5.0]
    w = metrics.window[0]
    assert (w.n_closed, w.ticks, w.dirt_sum, w.energy_sum) == (3, 0, 0, 0.0)
    close_window(metrics)  # empty window: nothing stored
    assert metrics.window[0].n_closed == 3 and list(metrics.D) == [7.5, 5.0]


# ------------------------------------------------------------------- visit order
def class_list(order, c):
    forward, u = [], order.classes[c].head
    while u != NONE:
        forward.append(int(u))
        u = order.nodes[u].next
    backward, u = [], order.classes[c].tail
    while u != NONE:
        backward.append(int(u))
        u = order.nodes[u].prev
    assert backward[::-1] == forward
    return forward


def class_pool(order, c):
    cls = order.classes[c]
    pooled = [int(v) for v in order.pool[cls.pool_start : cls.pool_start + cls.pool_size]]
    assert all(order.pool[order.nodes[v].pool_pos] == v for v in pooled)
    return set(pooled)


def test_visit_order_pools_and_lists_per_class():
    # Nodes: 0 B(1e-6) 1 r 2 r # / 3 r 4 .(1e-6) 5 o 6 o; classes by P: [1e-3, 1e-6, 0]
    _, g = build("Brr#\nr.oo\n")
    order = init_visit_order(g.p)
    assert list(order.classes["p"]) == [1e-3, 1e-6, 0.0]
    assert [class_pool(order, c) for c in range(3)] == [{1, 2, 3}, {0, 4}, {5, 6}]
    for v in (2, 1):
        record_visit(order.nodes, order.classes, order.pool, v)
    assert class_pool(order, 0) == {3} and class_list(order, 0) == [2, 1]
    for v in (3, 2, 2, 0, 5, 6, 5):  # 2 moves to the tail; revisiting the tail changes nothing
        record_visit(order.nodes, order.classes, order.pool, v)
    assert class_pool(order, 0) == set() and class_list(order, 0) == [1, 3, 2]
    assert class_pool(order, 1) == {4} and class_list(order, 1) == [0]
    assert class_pool(order, 2) == {5, 6} and class_list(order, 2) == []  # P = 0: pooled for good
    assert order.nodes[1].pool_pos == NONE


# -------------------------------------------------------------------- strategies
def test_target_random_never_own_node_and_uniform():
    _, g = build(WALLED)
    rng = np.random.default_rng(6)
    draws = [target_random(g, 5, rng) for _ in range(12000)]
    assert_frequencies(draws, {v: (0.0 if v == 5 else 1 / 12) for v in range(13)})


def pgs_probabilities(el, pos, n_g):
    """Exact law of PGS: uniform member of a randomly tie-broken top-N_g (pos excluded)."""
    others = [v for v in range(len(el)) if v != pos]
    if len(others) <= n_g:
        return {v: 1 / len(others) for v in others}
    cut = sorted((el[v] for v in others), reverse=True)[n_g - 1]
    strict = [v for v in others if el[v] > cut]
    tied = [v for v in others if el[v] == cut]
    probs = {v: 1 / n_g for v in strict}
    probs.update({v: (n_g - len(strict)) / (n_g * len(tied)) for v in tied})
    return probs


def test_target_pgs_returns_only_true_top_ng_members():
    grid_map = parse_map("Bog#r\nrg.#x\no.rgx\n", legend={"x": 0.02})
    sim = Simulation(grid_map, ModelConfig(strategy="pgs", n_agents=3, b_max=60.0), 7, 4)
    rng, m = np.random.default_rng(8), len(sim.static.graph.p)
    for _ in range(8):
        sim.run(40)
        t, t_visit = sim.t, sim.episode.world.t_visit  # the decision time of the next tick
        el = sim.static.graph.p * (t - t_visit)
        for pos in range(m):
            allowed = set(pgs_probabilities(el, pos, 5))
            for _ in range(10):
                assert target_pgs(sim.episode.order, t_visit, t, pos, 5, rng) in allowed


# 2x4 open.  Nodes 1-5 red: a=1 b=2 c=3 d=4 e=5; nodes 0, 6, 7 have P = 1e-6.  t = 10.
# RUNS: a cleaned at 1, b c d at 2, e never: EL e 10p > a 9p > b = c = d 8p.
# POOL: only a cleaned (at 5): b c d e tie in the pool at 10p.
RUNS = {1: 1, 2: 2, 3: 2, 4: 2}
POOL = {1: 5}


@pytest.mark.parametrize(
    "visits, n_g, pos, expected",
    [
        (RUNS, 3, 6, {5: 1 / 3, 1: 1 / 3, 2: 1 / 9, 3: 1 / 9, 4: 1 / 9}),  # 1 slot, 3 tied
        (RUNS, 3, 1, {5: 1 / 3, 2: 2 / 9, 3: 2 / 9, 4: 2 / 9}),  # own a excluded: 2 slots
        (RUNS, 3, 3, {5: 1 / 3, 1: 1 / 3, 2: 1 / 6, 4: 1 / 6}),  # own c in the tied run
        (POOL, 3, 6, {2: 1 / 4, 3: 1 / 4, 4: 1 / 4, 5: 1 / 4}),  # 4 pooled for 3 slots
        (POOL, 3, 2, {3: 1 / 3, 4: 1 / 3, 5: 1 / 3}),  # own b pooled: exactly 3 left
        (POOL, 2, 2, {3: 1 / 3, 4: 1 / 3, 5: 1 / 3}),  # 3 pooled for 2 slots, own excluded
    ],
)
def test_target_pgs_boundary_ties_have_the_right_frequencies(visits, n_g, pos, expected):
    _, g = build("Brrr\nrr..\n")
    t_visit = np.zeros(8, dtype=np.int64)
    for v, tick in visits.items():
        t_visit[v] = tick
    order = visit_order_from(g.p, t_visit)
    assert pgs_probabilities(g.p * (10 - t_visit), pos, n_g) == pytest.approx(expected)
    rng = np.random.default_rng(9)
    draws = [target_pgs(order, t_visit, 10, pos, n_g, rng) for _ in range(6000)]
    assert_frequencies(draws, {v: expected.get(v, 0.0) for v in range(8)})
    # the scan PGS uses when P is an estimate (no classes) follows the same rule
    draws = [target_pgs_scan(g.p, t_visit, 10, pos, n_g, False, rng) for _ in range(6000)]
    assert_frequencies(draws, {v: expected.get(v, 0.0) for v in range(8)})


def test_target_pgs_merges_equal_el_across_classes_into_one_tie():
    # 2x4 open, legend x = 0.5, y = 0.25.  At t = 10: node 1 (x, cleaned at 8) has EL 1.0,
    # nodes 4 and 5 (y, cleaned at 6) have EL 1.0 too, node 2 (x, cleaned at 2) has 4.0 and
    # the P = 1e-6 nodes almost nothing.  N_g = 2: node 2, then one of the three tied at 1.0.
    _, g = build("Bxxo\nyyo.\n", legend={"x": 0.5, "y": 0.25})
    t_visit = np.array([0, 8, 2, 0, 6, 6, 0, 0], dtype=np.int64)
    order = visit_order_from(g.p, t_visit)
    expected = {2: 1 / 2, 1: 1 / 6, 4: 1 / 6, 5: 1 / 6}
    assert pgs_probabilities(g.p * (10 - t_visit), 0, 2) == pytest.approx(expected)
    rng = np.random.default_rng(10)
    draws = [target_pgs(order, t_visit, 10, 0, 2, rng) for _ in range(6000)]
    assert_frequencies(draws, {v: expected.get(v, 0.0) for v in range(8)})
    draws = [target_pgs_scan(g.p, t_visit, 10, 0, 2, False, rng) for _ in range(6000)]
    assert_frequencies(draws, {v: expected.get(v, 0.0) for v in range(8)})
    sqrt_expected = pgs_probabilities(np.sqrt(g.p) * (10 - t_visit), 0, 2)  # pgs_weight sqrt_p
    draws = [target_pgs_scan(g.p, t_visit, 10, 0, 2, True, rng) for _ in range(6000)]
    assert_frequencies(draws, {v: sqrt_expected.get(v, 0.0) for v in range(8)})


@pytest.mark.parametrize(
    "farthest, include_self, best",
    [(True, False, {3}), (True, True, {3}), (False, False, {0, 1, 4, 8, 9, 10}),
     (False, True, {1, 4, 9})],
)  # fmt: skip
def test_eq6_rs_sum_of_distances(farthest, include_self, best):
    # Agent 0 at (1,1)=5, others at (0,0)=0 and (2,2)=10 on WALLED. Sum over the others:
    # 4 at {0,1,4,5,8,9,10}, 6 at 11, 8 at {6,12}, 10 at {2,7}, 12 at node 3 (0,4).
    # Adding d from (1,1): 18 at node 3; minimum 5 at {1,4,9}. Own node 5 is never returned.
    _, g = build(WALLED)
    agents, rng = init_world(3, 13, 0, np.full(3, 2700.0)).agents, np.random.default_rng(10)
    agents["position"] = [5, 0, 10]
    draws = [target_repulsive(g, agents, 0, 500, farthest, include_self, rng) for _ in range(300)]
    assert set(draws) == best  # N_rep = 500 samples every node; ties: each tied node shows up


def bnps_state():
    # WALLED_R at t = 100, agent at (0,1)=1. Neighbourhood (true distance <= 3) {0,4,5,8,9,10};
    # (0,3)=2 and (1,3)=6 are Manhattan-close but 6 and 5 away behind the wall.
    _, g = build(WALLED_R)
    t_visit = np.full(13, 90, dtype=np.int64)
    t_visit[[1, 2]] = 0  # EL 0.1: own node, and node 2 (out of the neighbourhood)
    t_visit[10] = 10  # (2,2), d = 3: EL 0.09
    t_visit[9] = 50  # (2,1), d = 2: EL 0.05
    return g, build_class_rows(g, g.p), visit_order_from(g.p, t_visit), t_visit


def test_dirtiest_neighbour_within_true_distance():
    g, rows, _, t_visit = bnps_state()
    rng = np.random.default_rng(11)
    assert dirtiest_neighbour(g, g.p, rows, t_visit, 100, 1, 3, rng) == (10, P_RED * 90)
    assert dirtiest_neighbour(g, g.p, rows, t_visit, 100, 1, 2, rng) == (9, P_RED * 50)
    assert dirtiest_neighbour(g, g.p, rows, t_visit, 100, 1, 0, rng) == (-1, -1.0)
    t_visit[4] = 10  # (1,0), d = 2: ties with node 10, each is chosen
    draws = [dirtiest_neighbour(g, g.p, rows, t_visit, 100, 1, 3, rng)[0] for _ in range(2000)]
    assert_frequencies(draws, {4: 0.5, 10: 0.5})


def test_bnps_theta_rules():
    g, rows, order, t_visit = bnps_state()
    rng, alpha = np.random.default_rng(12), 0.1

    def bnps(theta, t=100, tv=t_visit, od=order):
        return target_bnps(g, g.p, rows, od, tv, t, 1, theta, 1, alpha, 3, rng)

    v, theta = bnps(np.nan)  # unset: PGS (N_g = 1: node 2, EL 0.1) and theta = EL
    assert (v, theta) == (2, P_RED * 100)
    assert bnps(P_RED * 90) == (10, P_RED * 90)  # a neighbour with EL >= theta: kept theta
    v, theta = bnps(0.095)  # no neighbour reaches theta: PGS and the EMA update
    assert (v, theta) == (2, (1 - alpha) * 0.095 + alpha * (P_RED * 100))
    zeros = np.zeros(13, dtype=np.int64)  # tick 0: every EL is 0, theta is never set
    clean_order = init_visit_order(g.p)
    assert np.isnan(bnps(np.nan, 0, zeros, clean_order)[1])
    assert bnps(0.5, 0, zeros, clean_order)[1] == 0.5


# -------------------------------------------------------------------------- paths
def test_gpg_steps_to_dirtiest_shortest_path_neighbour_shortest_ignores_el():
    _, g = build(WALLED_R)
    rng, t_visit = np.random.default_rng(13), np.full(13, 90, dtype=np.int64)
    # (0,0) -> (2,4), d = 6: E (0,1)=1 and S (1,0)=4 both on shortest paths.
    t_visit[1], t_visit[4] = 0, 50
    assert {next_step(g, g.p, t_visit, 100, 0, 12, PathRule.GPG, rng) for _ in range(50)} == {1}
    t_visit[1] = 50  # equal EL: random between the two
    draws = [next_step(g, g.p, t_visit, 100, 0, 12, PathRule.GPG, rng) for _ in range(2000)]
    assert_frequencies(draws, {1: 0.5, 4: 0.5})
    # (1,1) -> (0,3): only S (2,1)=9 is on a shortest path, however dirty N and W are.
    t_visit[[1, 4]], t_visit[9] = 0, 99
    assert {next_step(g, g.p, t_visit, 100, 5, 2, PathRule.GPG, rng) for _ in range(50)} == {9}
    assert next_step(g, g.p, t_visit, 100, 7, 7, PathRule.GPG, rng) == 7
    # SHORTEST ignores EL: node 1 much dirtier than node 4, still each half the time
    t_visit[:], t_visit[1] = 99, 0
    draws = [next_step(g, g.p, t_visit, 100, 0, 12, PathRule.SHORTEST, rng) for _ in range(2000)]
    assert_frequencies(draws, {1: 0.5, 4: 0.5})


def test_eq11_planned_path_dirt_is_mean_future_el():
    # OPEN (all red via base_p), pos (0,0)=0 -> (1,3)=7, t_c = 10, future ticks 11..14.
    _, g = build("Brrr\nrrrr\n", base_p=P_RED)
    t_visit = np.array([0, 2, 0, 3, 5, 8, 3, 7], dtype=np.int64)
    # GPG: t11 E node 1 (9p > S node 4 6p); t12 E node 2 (12p > S node 5 4p);
    # t13 tie node 6 = node 3 = 10p, S first in N,S,W,E order: node 6; t14 node 7 (7p).
    expected = (P_RED * 9 + P_RED * 12 + P_RED * 10 + P_RED * 7) / 4
    assert planned_path_dirt(g, g.p, t_visit, 10, 0, 7, PathRule.GPG) == pytest.approx(
        expected, rel=1e-12
    )
    # SHORTEST: first shortest neighbour each step: nodes 4 5 6 7 -> 6p, 4p, 10p, 7p.
    expected = (P_RED * 6 + P_RED * 4 + P_RED * 10 + P_RED * 7) / 4
    assert planned_path_dirt(g, g.p, t_visit, 10, 0, 7, PathRule.SHORTEST) == pytest.approx(
        expected, rel=1e-12
    )
    assert planned_path_dirt(g, g.p, t_visit, 10, 3, 3, PathRule.GPG) == 0.0


def test_can_reach_boundary():
    _, g = build(WALLED)
    # (0,1)=1 -> (0,4)=3 is 7 around the wall, (0,4) -> base 8: need 3 * 15 = 45
    assert distance(g, 1, 3) == 7 and distance(g, 3, g.base) == 8
    robot = init_world(1, len(g.p), g.base, np.array([45.0])).agents[0]
    assert can_reach(g, robot, 1, 3)
    robot.battery = 44.5
    assert not can_reach(g, robot, 1, 3)
    robot.battery = 0.0
    assert can_reach(g, robot, 0, 0)
    robot.home, robot.battery = 3, 21.0  # another home: 7 out, 0 back, 3 * 7 = 21
    assert can_reach(g, robot, 1, 3)


# ------------------------------------------------------------------ eqs. (9)-(13)
def test_eq9_estimate_uses_all_visited_when_fewer_than_n_range():
    _, g = build(WALLED_R)
    t_visit = np.arange(13, dtype=np.int64) * 3
    visited = np.array([3, 0, 7, 5, 11, 12], dtype=np.int32)
    ev = estimate_requirement(visited, 4, g.p, t_visit, 50, 10, np.random.default_rng(15))
    expected = sum(g.p[v] * (50 - t_visit[v]) for v in (3, 0, 7, 5)) / 4
    assert ev == pytest.approx(expected, rel=1e-12)
    assert set(visited[:4]) == {3, 0, 7, 5} and list(visited[4:]) == [11, 12]


def test_eq9_estimate_samples_n_range_distinct_nodes():
    _, g = build("Bhhhh\nhhhhh\nhh#hh\n", legend={"h": 0.125}, base_p=0.125)
    rng, nodes = np.random.default_rng(16), list(range(10))
    same = np.full(14, 2, dtype=np.int64)  # EL = 0.125 * 8 = 1 everywhere
    visited = np.array(nodes, dtype=np.int32)
    assert estimate_requirement(visited, 10, g.p, same, 10, 4, rng) == 1.0
    t_visit = np.arange(14, dtype=np.int64)  # distinct EL per node
    included = Counter()
    for _ in range(4000):
        ev = estimate_requirement(visited, 10, g.p, t_visit, 20, 4, rng)
        sample = [int(v) for v in visited[:4]]
        assert sorted(visited) == nodes and len(set(sample)) == 4
        assert ev == pytest.approx(sum(0.125 * (20 - v) for v in sample) / 4, rel=1e-12)
        included.update(sample)
    for v in nodes:  # each visited node is in the sample with probability 4/10
        assert abs(included[v] - 1600) <= 5 * math.sqrt(4000 * 0.4 * 0.6)


def test_requirement_met_total_and_per_node_scales():
    assert requirement_met(0.25, 12, 3.5, True)  # 12 * 0.25 = 3 < 3.5
    assert not requirement_met(0.25, 12, 3.0, True)  # 3 < 3 fails
    assert not requirement_met(0.25, 12, 1.0, True)
    assert requirement_met(0.25, 12, 1.0, False)  # literal: 0.25 < 1
    assert not requirement_met(0.25, 12, 0.25, False)


def test_eq10_past_rates_over_a_ring():
    t_s, t_l = 2, 5
    recent = np.zeros(t_l, dtype=np.int64)
    for count, amount in enumerate(range(1, 8)):  # written as record_tick does
        recent[count % t_l] = amount
        if count + 1 == 5:  # last 5: 1..5 -> U_l = 15/5; last 2: 4, 5 -> U_s = 9/2
            assert past_rates(recent, 5, t_s, t_l) == (4.5, 3.0)
    assert list(recent) == [6, 7, 3, 4, 5]
    assert past_rates(recent, 7, t_s, t_l) == (6.5, 5.0)  # (6+7)/2, (3+4+5+6+7)/5


@pytest.mark.parametrize(
    "u_s, u_f, u_l, imp",
    [(1.0, 1.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0), (1.0, 0.5, 3.0, 0.5), (1.0, 2.0, 3.0, 1.0),
     (2.0, 2.0, 3.0, 1.0), (0.0, 0.0, 2.0, 0.0)],
)  # fmt: skip
def test_eq12_eq13_importance_and_action_probability(u_s, u_f, u_l, imp):
    assert importance(u_s, u_f, u_l) == imp  # U_l = 0 first: 0 even when U_s + U_f > U_l
    assert action_probability(importance(u_s, u_f, u_l)) == 1.0 - imp


# ------------------------------------------------------------------ eqs. (14)-(15)
def test_eq14_trip_reward():
    assert trip_reward(6.0, 12.0, 4, True) == 0.125  # ESC: 6 / 12 / 4
    assert math.isnan(trip_reward(6.0, 0.0, 4, True))
    assert math.isnan(trip_reward(6.0, 12.0, 0, True))
    assert trip_reward(6.0, 12.0, 4, False) == 1.5  # plain AMTDS: 6 / 4
    assert trip_reward(6.0, 0.0, 4, False) == 1.5
    assert math.isnan(trip_reward(6.0, 0.0, 0, False))


def test_eq15_update_q():
    q = np.array([0.0, 0.5, 0.25, 1.0])
    update_q(q, 1, 1.5, 0.1)
    assert list(q) == [0.0, (1 - 0.1) * 0.5 + 0.1 * 1.5, 0.25, 1.0]
    assert q[1] == pytest.approx(0.6)


def test_select_strategy_greedy_ties_and_uniform_exploration():
    rng, uniform = np.random.default_rng(17), dict.fromkeys(range(4), 0.25)

    def draws(q, epsilon):
        return [select_strategy(np.array(q), epsilon, rng) for _ in range(4000)]

    assert set(draws([0.1, 0.3, 0.2, 0.0], 0.0)) == {1}
    assert_frequencies(draws([0.1, 0.3, 0.2, 0.3], 0.0), {1: 0.5, 3: 0.5})  # ties at random
    assert_frequencies(draws([0.0] * 4, 0.0), uniform)  # Q = 0 at the start: all four tie
    assert_frequencies(draws([0.1, 0.3, 0.2, 0.3], 1.0), uniform)  # epsilon = 1: uniform
