"""The energy lower bounds (``ccpp_env.bounds``, derived in ``docs/bounds.md``)."""

from __future__ import annotations

import itertools
import math
import re
from pathlib import Path

import numpy as np
import pytest

import ccpp_env
from ccpp_env.bounds import energy_lower_bound, ring_of, ring_program
from ccpp_env.config import ModelConfig
from ccpp_env.envs import Action

# A 2 x 3 floor, base in the corner: P = 0.09 (z), 0.04 (x), 0.01 (y), a clean node (o).
TINY = ccpp_env.parse_map("Bxy\nozx", legend={"x": 0.04, "y": 0.01, "z": 0.09}, base_p=0.0)
B_CONS = 3.0


def dirt_of(rates: np.ndarray, p: np.ndarray) -> float:
    """Mean dirt of periodic visits at rates f: sum_v P_v (1 / f_v - 1) / 2."""
    dirty = p > 0
    return float(np.sum(p[dirty] * (1.0 / rates[dirty] - 1.0) / 2.0))


def test_the_visit_rate_bound_is_the_closed_form():
    bound = energy_lower_bound(TINY, d_req=0.5, n_agents=2)
    root = 0.3 + 0.2 + 0.1 + 0.2  # sum of sqrt(P_v)
    expected = B_CONS * root**2 / (2 * (0.5 + 0.18 / 2))  # sum P = 0.18
    assert bound.c_min == pytest.approx(expected, rel=1e-12)
    assert bound.c_reference == 2 * 3 / (1 + 3) and bound.max_saving == 1 - expected / 1.5
    f = bound.visit_rates
    assert f[TINY.p == 0].sum() == 0.0  # the base and the clean node need no visits
    assert f[TINY.p > 0] / np.sqrt(TINY.p[TINY.p > 0]) == pytest.approx(f[1] / 0.2)  # ~ sqrt(P)
    assert dirt_of(f, TINY.p) == pytest.approx(0.5)  # the requirement is met exactly
    assert bound.fraction_reached(bound.max_saving / 2) == pytest.approx(0.5)


def test_no_visit_rates_that_meet_d_req_cost_less_than_the_bound():
    # brute force: every visit-rate vector on a grid, and random ones, scaled to meet D_req
    bound = energy_lower_bound(TINY, d_req=0.5, n_agents=2)
    p = TINY.p[TINY.p > 0]
    rng = np.random.default_rng(0)
    grid = np.array(list(itertools.product(np.linspace(0.01, 1, 40), repeat=len(p))))
    candidates = np.vstack([grid, rng.uniform(1e-3, 1, size=(20_000, len(p)))])
    # the scale s with sum P (1 / (s f) - 1) / 2 = 0.5: 1/s = (2 0.5 + sum P) / sum(P / f)
    rates = candidates * (np.sum(p / candidates, axis=1) / (2 * 0.5 + p.sum()))[:, None]
    best = B_CONS * rates[rates.max(axis=1) <= 1.0].sum(axis=1).min()
    assert best >= bound.c_min * (1 - 1e-12)
    assert best == pytest.approx(bound.c_min, rel=2e-3)  # the grid comes within its step


def test_a_node_is_cleaned_at_most_once_a_tick():
    # D_req below what visiting z every other tick leaves: z is cleaned at every tick
    bound = energy_lower_bound(TINY, d_req=0.02, n_agents=2)
    z = TINY.node_index[1, 1]
    assert bound.visit_rates[z] == 1.0 and bound.visit_rates.max() == 1.0
    assert dirt_of(bound.visit_rates, TINY.p) == pytest.approx(0.02)


def periodic_schedules(grid, max_moves: int):
    """Closed walks from the base (each tick one move), as node lists, up to ``max_moves``."""
    neighbours = {
        int(grid.node_index[r, c]): [
            int(grid.node_index[r + dr, c + dc])
            for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1))
            if 0 <= r + dr < grid.height and 0 <= c + dc < grid.width
        ]
        for r, c in grid.node_rc
    }
    base = grid.base_node
    walks = [[base]]
    for _ in range(max_moves):
        walks = [w + [u] for w in walks if len(w) == 1 or w[-1] != base for u in neighbours[w[-1]]]
        yield from (w[1:] for w in walks if w[-1] == base)


def schedule_measures(visits: list[int], rest: int, p: np.ndarray) -> tuple[float, float]:
    """(D, C) of a walk repeated forever with ``rest`` ticks at the base after each round."""
    period = len(visits) + rest
    dirt = 0.0
    for v in np.nonzero(p)[0]:
        times = [t for t, u in enumerate(visits) if u == v]
        if not times:
            return math.inf, 0.0
        gaps = np.diff(times + [times[0] + period])
        dirt += p[v] * np.sum(gaps * (gaps - 1)) / (2 * period)
    return dirt, B_CONS * len(visits) / period


@pytest.mark.parametrize("moves_per_cycle", [6, 8])
def test_every_periodic_schedule_costs_at_least_both_bounds(moves_per_cycle):
    config = ModelConfig(n_agents=1, b_max=B_CONS * moves_per_cycle)
    seen = 0
    ratios = []
    for visits in periodic_schedules(TINY, moves_per_cycle):
        for rest in (0, 3, 10, 40):
            dirt, energy = schedule_measures(visits, rest, TINY.p)
            if not math.isfinite(dirt) or dirt <= 0:
                continue
            loose = energy_lower_bound(TINY, d_req=dirt, n_agents=1, config=config)
            tight = energy_lower_bound(TINY, d_req=dirt, n_agents=1, config=config,
                                       kind="base_trips")  # fmt: skip
            assert loose.c_min <= tight.c_min <= energy * (1 + 1e-12), (visits, rest)
            ratios.append(energy / tight.c_min)
            seen += 1
    assert seen >= 10
    assert min(ratios) < 1.2  # the best walks come within 20% of the bound on this floor


def test_the_base_trips_bound_is_exact_for_a_round_trip_to_one_node():
    # base - x: every cycle is base -> x -> base (B_max allows 2 moves), then rest k ticks
    grid = ccpp_env.parse_map("Bx", legend={"x": 0.2}, base_p=0.0)
    config = ModelConfig(n_agents=1, b_max=2 * B_CONS)
    for rest in (0, 1, 5, 20):
        period = 2 + rest
        d_req = 0.2 * (period - 1) / 2  # x is visited every `period` ticks
        tight = energy_lower_bound(grid, d_req=d_req, n_agents=1, config=config, kind="base_trips")
        loose = energy_lower_bound(grid, d_req=d_req, n_agents=1, config=config)
        assert tight.c_min == pytest.approx(2 * B_CONS / period, rel=1e-12)  # what it spends
        assert loose.c_min == pytest.approx(B_CONS / period, rel=1e-12)  # blind to the trip home


@pytest.mark.slow  # 4-7 s: the fast tier leaves it to make test
def test_a_simulated_periodic_round_holds_the_dirt_the_bound_assumes():
    # one robot in the env goes base -> x -> base and rests 3 ticks: x is cleaned every 5
    # ticks, so its mean dirt is P (5 - 1) / 2 = 0.4, and C is 2 moves x B_cons / 5 ticks
    grid = ccpp_env.parse_map("Bx", legend={"x": 0.2}, base_p=0.0)
    env = ccpp_env.parallel_env(map_name=grid, n_agents=1, b_max=1e6, max_cycles=50_000, d_req=1.0,
                                info_windows=True)  # fmt: skip
    env.reset(seed=3)
    rounds = itertools.cycle([Action.EAST, Action.WEST] + [Action.WAIT] * 3)
    windows = []
    while env.agents:
        *_, infos = env.step({"robot_0": int(next(rounds))})
        windows += infos["robot_0"]["windows"]
    d, c = np.array(windows).T
    se = d.std(ddof=1) / math.sqrt(len(d))
    assert abs(d.mean() - 0.4) < 4 * se  # a 4-standard-error tolerance
    assert c == pytest.approx(np.full(len(c), 2 * B_CONS / 5))
    config = ModelConfig(n_agents=1, b_max=2 * B_CONS)
    bound = energy_lower_bound(grid, d_req=0.4, n_agents=1, config=config, kind="base_trips")
    assert bound.c_min == pytest.approx(c.mean())


def test_ring_program_solves_the_trip_constraints_exactly():
    # three rings: brute force over the shares on a fine grid
    root_p, moves = np.array([0.0, 0.05, 0.6]), 5  # c_0 = 1/4, c_1 = 2/2 = 1
    value, pi = ring_program(root_p, moves)
    assert pi.sum() == pytest.approx(1.0)
    assert pi[0] >= 0.25 * (pi[1] + pi[2]) - 1e-12 and pi[1] >= pi[2] - 1e-12
    assert value == pytest.approx(np.sum(root_p[1:] ** 2 / pi[1:]))
    a, b = np.meshgrid(np.linspace(1e-4, 1, 3001), np.linspace(1e-4, 1, 3001), indexing="ij")
    c = 1 - a - b
    allowed = (c > 0) & (a >= 0.25 * (b + c)) & (b >= c)
    best = np.min(np.where(allowed, 0.05**2 / b + 0.6**2 / np.where(c > 0, c, 1), np.inf))
    assert value <= best and value == pytest.approx(best, rel=1e-3)  # the grid's step


def test_standing_agents_keep_their_nodes_clean_for_free():
    grid = ccpp_env.parse_map("Bx", legend={"x": 0.2}, base_p=0.0)
    assert energy_lower_bound(grid, d_req=0.1, n_agents=1, standing=True).c_min == 0.0
    # two dirty nodes, one robot: it stands on z, and the rest of the fleet's time is none
    bound = energy_lower_bound(TINY, d_req=0.5, n_agents=1, standing=True)
    assert bound.standing_nodes <= 1
    assert bound.c_min <= energy_lower_bound(TINY, d_req=0.5, n_agents=1).c_min
    many = energy_lower_bound(TINY, d_req=0.5, n_agents=4, standing=True)
    assert many.c_min == 0.0 and many.standing_nodes == 4  # one robot on each dirty node


def test_the_paper_maps_bounds():
    for name, about in zip("abcd", (3.2, 5.0, 4.2, 2.4), strict=True):
        grid = ccpp_env.get_map(name)
        loose = energy_lower_bound(name)
        root = np.sqrt(grid.p).sum()
        assert loose.c_min == pytest.approx(
            B_CONS * root**2 / (2 * (grid.d_req + grid.p.sum() / 2))
        )
        assert loose.c_min == pytest.approx(about, abs=0.05)
        tight = energy_lower_bound(name, kind="base_trips")
        assert loose.c_min < tight.c_min < 1.03 * loose.c_min  # the trips add little
        assert energy_lower_bound(name, standing=True).c_min < loose.c_min
        assert loose.feasible and loose.c_reference == 15.0


def test_rings_are_distances_around_walls():
    grid = ccpp_env.parse_map("B#.\n...", base_p=0.0)
    assert ring_of(grid).tolist() == [0, 4, 1, 2, 3]


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ({"kind": "tour"}, "kind='tour' is not valid"),
        ({"kind": "base_trips", "standing": True}, "standing=True applies to kind='visit_rate'"),
        ({"d_req": -1.0}, "d_req=-1.0"),
        ({"n_agents": 0}, "n_agents=0"),
        ({"standing": 1}, "standing=1 is not valid"),
    ],
)
def test_bad_arguments_name_the_parameter(arguments, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace("[", r"\[")):
        energy_lower_bound(TINY, **{"d_req": 0.5, **arguments})


def test_a_map_without_d_req_or_out_of_reach_is_refused():
    with pytest.raises(ValueError, match="has no D_req; give d_req"):
        energy_lower_bound(TINY)
    far = ccpp_env.parse_map("B....x", legend={"x": 0.1}, base_p=0.0)
    with pytest.raises(ValueError, match="out of reach: a battery cycle has at most 6 moves"):
        energy_lower_bound(far, d_req=1.0, n_agents=1, kind="base_trips",
                           config=ModelConfig(n_agents=1, b_max=18.0))  # fmt: skip


DOCS = Path(__file__).resolve().parents[1] / "docs" / "bounds.md"


def test_the_derivation_document_runs_and_its_table_is_what_the_code_gives():
    import doctest

    assert doctest.testfile(str(DOCS), module_relative=False).failed == 0
    rows = [line.split("|")[1:-1] for line in DOCS.read_text().splitlines()
            if re.match(r"\| [abcd] \|", line)]  # fmt: skip
    assert [row[0].strip() for row in rows] == list("abcd")
    for name, _, _, loose, tight, standing in rows:
        name = name.strip()
        for kind, cell in (("visit_rate", loose), ("base_trips", tight)):
            bound = energy_lower_bound(name, kind=kind)
            assert cell.strip() == f"{bound.c_min:.3f} ({bound.max_saving:.1%})", (name, kind)
        assert standing.strip() == f"{energy_lower_bound(name, standing=True).c_min:.3f}"


def test_the_committed_bounds_tables_are_what_benchmarks_bounds_computes():
    import runpy

    root = Path(__file__).resolve().parents[1]
    script = runpy.run_path(str(root / "benchmarks" / "bounds.py"))
    lines = script["table"]()
    committed = (root / "benchmarks" / "results" / "bounds.md").read_text()
    for name in ("README.md", "REPRODUCTION.md"):
        text = (root / name).read_text()
        assert all(line in text for line in lines[2:]), name
    assert all(line in committed for line in lines)
