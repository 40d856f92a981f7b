"""Honest measures: the burn-in, the met share, C_ref and the saving; BNPS's threshold."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import ccpp_env
from ccpp_env.config import ModelConfig
from ccpp_env.simulation import Simulation
from ccpp_env.trial import default_warmup


def with_windows(result, d, c, warmup):
    return dataclasses.replace(result, D=np.array(d, float), C=np.array(c, float), warmup=warmup)


@pytest.fixture(scope="module")
def tiny():
    # 2 agents on a 2 x 3 floor: C_ref = 2 B_cons / (1 + k_charge B_cons) = 2 * 3 / 4 = 1.5
    return ccpp_env.run_trial(map_str="B..\n...", n_agents=2, ticks=500, seed=0, d_req=35.0)


def test_means_skip_the_windows_that_start_before_the_burn_in(tiny):
    result = with_windows(tiny, [10, 20, 30, 40, 50], [3, 2, 1, 1, 0.5], warmup=150)
    # windows start at 0, 100, 200, 300, 400: those from 200 on count
    assert result.D_mean == pytest.approx(40.0) and result.C_mean == pytest.approx(2.5 / 3)
    assert result.met_share == pytest.approx(1 / 3)  # 30 <= 35; 40 and 50 are over
    assert result.c_reference == 1.5
    assert result.saving == pytest.approx(1 - (2.5 / 3) / 1.5)
    assert result.tail == (50.0, 0.5)  # the last fifth: one window of five
    whole = with_windows(tiny, [10, 20, 30, 40, 50], [3, 2, 1, 1, 0.5], warmup=0)
    assert whole.D_mean == 30.0 and whole.met_share == pytest.approx(3 / 5)
    assert len(result.D) == 5  # the series stays whole


def test_a_burn_in_on_a_window_boundary_skips_exactly_those_windows(tiny):
    result = with_windows(tiny, [10, 20, 30, 40, 50], [1] * 5, warmup=200)
    assert result.D_mean == pytest.approx(40.0)


def test_run_trial_measures_after_its_warmup_and_says_so():
    kwargs = dict(map_name="d", strategy="pgs", ticks=3000, seed=1, n_agents=4)
    whole, late = ccpp_env.run_trial(**kwargs), ccpp_env.run_trial(**kwargs, warmup=1000)
    np.testing.assert_array_equal(whole.D, late.D)  # the same run
    assert late.D_mean == pytest.approx(whole.D[10:].mean())
    assert late.met_share == pytest.approx(np.mean(whole.D[10:] <= 110.0))
    assert "after a burn-in of 1000 ticks" in late.summary()
    assert "C_ref 3:" in late.summary()  # 4 agents x 3 / (1 + 3), not the paper's 15
    assert default_warmup(500_000) == 50_000 and default_warmup(20_000) == 2_000
    with pytest.raises(ValueError, match="warmup=3000"):
        ccpp_env.run_trial(**kwargs, warmup=3000)


def top_mean_el(sim, n_g):
    graph, world = sim.static.graph, sim.episode.world
    el = graph.p * (sim.t - world.t_visit)
    return float(np.sort(el)[-n_g:].mean())


@pytest.mark.parametrize("map_name", ["a", "b", "c", "d"])
def test_the_bnps_threshold_never_locks(map_name):
    grid = ccpp_env.get_map(map_name)
    sim = Simulation(grid, ModelConfig(strategy="bnps"), seed=0, capacity=600)
    sim.run(50_000)
    theta = sim.episode.fleet.planners["theta"]
    assert np.all(theta >= 0.1 * top_mean_el(sim, 5)), (theta, top_mean_el(sim, 5))


def test_the_fallback_rule_locks_theta_on_the_uniform_map():
    # The earlier reading: theta learned only on a PGS fallback freezes at the EL of the first
    # ticks (about 2.6e-4 on map a) while the top-5 EL grows to about 0.04.
    grid = ccpp_env.get_map("a")
    sim = Simulation(grid, ModelConfig(strategy="bnps", bnps_update="fallback"), 0, 600)
    sim.run(50_000)
    theta = sim.episode.fleet.planners["theta"]
    assert np.all(theta < 0.1 * top_mean_el(sim, 5))


def test_trial_results_report_each_agents_final_theta():
    result = ccpp_env.run_trial("d", "bnps", ticks=2000, seed=0, n_agents=3)
    assert result.theta.shape == (3,) and np.all(result.theta > 0)
    assert np.isnan(ccpp_env.run_trial("d", "pgs", ticks=200, seed=0, n_agents=2).theta).all()


def test_each_recorded_check_holds_the_estimate_and_the_truth_of_its_tick():
    # One robot on a 2 x 3 floor visits all 6 nodes, so the sample of eq. (9) (N_range = 100
    # distinct visited nodes) is every node it has visited: the estimate is |V| times their
    # mean EL at the decision time t - 1, the truth the dirt on the floor when it decides.
    grid = ccpp_env.parse_map("B..\n...", legend={".": 0.2}, d_req=50.0, name="tiny")
    config = ModelConfig(strategy="pgs", regime="both", n_agents=1, b_max=30.0, t_wait=3,
                         t_check=4, min_visited=1, return_mode="dock")  # fmt: skip
    sim = Simulation(grid, config, seed=5, capacity=100, check_capacity=1000)
    graph, episode = sim.static.graph, sim.episode
    log, counters = episode.checks, episode.dirt.counters
    checked = 0
    for _ in range(600):
        t = sim.t + 1
        t_visit = episode.world.t_visit.copy()
        visited = episode.world.visited_list[0, : episode.world.agents[0].n_visited].copy()
        remaining, arrived = int(counters[2]), int(counters[0])
        before = int(log.written[0])
        sim.run(1)
        for record in log.records[before : int(log.written[0])]:
            assert (record.tick, record.agent) == (t, 0)
            el = graph.p[visited] * ((t - 1) - t_visit[visited])
            assert record.estimate == pytest.approx(6 * el.mean(), rel=1e-12)
            assert record.truth == remaining + int(counters[0]) - arrived
            assert record.met == (record.estimate < 50.0)
            assert record.p_act == pytest.approx(1.0 - record.imp)
            assert record.acted <= record.met  # no saving on an unmet estimate
            checked += 1
    kinds = set(log.records["kind"][: int(log.written[0])].tolist())
    assert checked > 20 and {1, 4} <= kinds  # Wait (1) and Return (4) tests were seen


def test_the_check_summary_counts_bias_agreement_and_cycles():
    from ccpp_env.diagnostics import summarize_checks
    from ccpp_env.planning.fleet import CHECK_DTYPE

    records = np.zeros(4, dtype=CHECK_DTYPE)
    records["tick"] = [5, 50, 60, 70]
    records["kind"] = [1, 1, 1, 4]
    records["estimate"] = [1.0, 30.0, 60.0, 40.0]
    records["truth"] = [1.0, 60.0, 40.0, 80.0]
    records["met"] = records["estimate"] < 50.0
    records["u_l"] = [0.0, 0.0, 1.0, 2.0]
    records["p_act"] = [1.0, 1.0, 0.5, 0.2]
    records["acted"] = [True, True, False, False]
    table = summarize_checks(records, d_req=50.0, charges=2, after=10)  # the first is burn-in
    wait = table["wait"]
    assert wait["tests"] == 2 and wait["per_cycle"] == 1.0
    assert wait["bias_mean"] == pytest.approx((0.5 + 1.5) / 2)
    assert wait["met"] == 0.5 and wait["truly_met"] == 0.5 and wait["agree"] == 0.0
    assert wait["u_l_zero"] == 0.5 and wait["acted"] == 0.5
    assert table["return"]["tests"] == 1 and table["all"]["tests"] == 3
    assert table["dock"]["tests"] == 0
