"""Each [recon] option switches the rule it names, exactly."""

from __future__ import annotations

import math

import numpy as np
import pytest

import ccpp_env
from ccpp_env.config import ModelConfig
from ccpp_env.core.graph import build_graph
from ccpp_env.core.world import AGENT_DTYPE
from ccpp_env.planning.codes import Mode
from ccpp_env.planning.energy_saving import estimate_requirement
from ccpp_env.planning.strategies import target_repulsive
from ccpp_env.simulation import Simulation

# 3 x 4, open: nodes 0..11 row by row, base at node 5 (row 1, col 1).
OPEN = "xxxx\nxBxx\nxxyy"
LEGEND = {"x": 0.01, "y": 0.2}


def sim_for(strategy="bnps", regime="usual", n_agents=1, **options):
    grid = ccpp_env.parse_map(OPEN, legend=LEGEND, d_req=1e9)
    config = ModelConfig(strategy=strategy, regime=regime, n_agents=n_agents, **options)
    return Simulation(grid, config, seed=0, capacity=10)


def test_el_time_decision_sees_el_zero_at_time_0_and_tick_sees_el_1():
    # BNPS falls back to PGS at its first decision. Planning tick 1 at the decision time 0
    # every EL is 0, so theta stays unset; at the tick itself EL is P * 1 for the PGS target,
    # a y node (P = 0.2, the largest), so theta = 0.2.
    decision, tick = sim_for(), sim_for(el_time="tick")
    decision.run(1)
    tick.run(1)
    assert math.isnan(decision.episode.fleet.planners[0].theta)
    assert tick.episode.fleet.planners[0].theta == pytest.approx(0.2)


def test_bnps_learn_zero_lets_an_el_of_0_set_theta():
    sim = sim_for(bnps_learn_zero=True)
    sim.run(1)
    assert sim.episode.fleet.planners[0].theta == 0.0


@pytest.mark.parametrize("wait_at_start", [False, True])
def test_wait_at_start_makes_the_initial_battery_count_as_a_charge(wait_at_start):
    # d_req huge and min_visited 0: the requirement is met and U_l = 0 gives Imp = 0,
    # P_act = 1, so a Wait check at tick 1 always rests.
    sim = sim_for("pgs", "wait", 2, min_visited=0, wait_at_start=wait_at_start)
    sim.run(1)
    resting = sim.episode.fleet.planners["mode"] == Mode.RESTING
    assert resting.all() if wait_at_start else not resting.any()


def test_requirement_sample_with_replacement_draws_n_range_times():
    p = np.array([0.5, 0.1, 0.0])
    t_visit = np.zeros(3, dtype=np.int64)
    visited = np.array([0, 1], dtype=np.int32)
    rng = np.random.default_rng(3)
    # Two visited nodes with EL 5 and 1 at t = 10: distinct sampling of 100 uses both once.
    assert estimate_requirement(visited.copy(), 2, p, t_visit, 10, 100, rng) == 3.0
    draws = [
        estimate_requirement(visited.copy(), 2, p, t_visit, 10, 1, rng, False) for _ in range(4000)
    ]
    assert set(draws) == {5.0, 1.0}
    assert abs(np.mean(draws) - 3.0) < 5 * 2.0 / math.sqrt(4000)  # sd of one draw is 2


def test_rs_distinct_samples_every_other_node_when_n_rep_covers_the_map():
    grid = ccpp_env.parse_map(OPEN, legend=LEGEND)
    graph = build_graph(grid.floor, grid.p_grid, grid.base)
    agents = np.zeros(2, dtype=AGENT_DTYPE)
    agents["position"] = [5, 0]  # agent 0 at (1, 1), agent 1 at (0, 0)
    rng = np.random.default_rng(4)
    # Farthest from agent 1 at (0, 0): node 11 at (2, 3), distance 5, the unique maximum.
    picks = {target_repulsive(graph, agents, 0, 11, True, False, rng, True) for _ in range(50)}
    assert picks == {11}
    with_replacement = {
        target_repulsive(graph, agents, 0, 11, True, False, rng, False) for _ in range(200)
    }
    assert with_replacement > {11}  # 11 draws with replacement often miss node 11
