"""Controllers beyond the paper: the ``release`` regime and PGS's ``sqrt_p`` weight."""

from __future__ import annotations

import numpy as np
import pytest

import ccpp_env
from ccpp_env.config import ModelConfig
from ccpp_env.core.dirt import REMAINING
from ccpp_env.core.visit_order import record_visit
from ccpp_env.planning.codes import Check
from ccpp_env.planning.release import expected_dirt
from ccpp_env.planning.strategies import target_pgs
from ccpp_env.simulation import Simulation

SMALL = dict(b_max=90.0, n_range=6, t_check=10, t_wait=5, d_th=2)


def test_the_hold_at_the_base_follows_the_rule_test_by_test(walled_map):
    # every Wait test at the base: stay while the estimate is at most (1 - margin) D_req, or
    # while another robot left less than release_gap ticks ago; else leave
    result = ccpp_env.run_trial(walled_map, "pgs", "release", 12_000, seed=3, n_agents=3,
                                record_checks=True, release_gap=7, release_margin=0.25,
                                **SMALL)  # fmt: skip
    checks = result.checks
    assert checks is not None and len(checks) > 100
    target = 0.75 * walled_map.d_req
    last_leave = -(10**9)
    held = left = 0
    for record in checks:
        assert record["kind"] == Check.WAIT
        assert record["met"] == (record["estimate"] <= target)
        stays = record["met"] or record["tick"] - last_leave < 7
        assert record["acted"] == stays, record
        if not stays:
            last_leave = record["tick"]
        held, left = held + stays, left + (not stays)
    assert held > 20 and left > 20  # both sides of the rule were exercised


def test_the_visit_time_estimate_is_unbiased_on_every_map():
    # the estimate sum_v P_v (t - t_visit) against the true D_t at every test after the start
    # transient, 100,000 ticks, seeds 4-6. D_t's deviation from its expectation lasts as long
    # as the floor's visit intervals (10^4-10^5 ticks), so one run holds few independent
    # deviations: each seed's ratio of means is within 10 %, their mean within 4 %. (The
    # paper's estimate, eq. 9, is off by 0.64-1.18 on these maps: REPRODUCTION.md.)
    for name in "abcd":
        ratios = []
        for seed in (4, 5, 6):
            result = ccpp_env.run_trial(name, "amtds-esc", "release", 100_000, seed=seed,
                                        record_checks=True)  # fmt: skip
            checks = result.checks
            assert checks is not None
            later = checks[checks["tick"] > 20_000]
            assert len(later) > 1000
            ratios.append(later["estimate"].mean() / later["truth"].mean())
        assert all(abs(r - 1.0) < 0.10 for r in ratios), (name, ratios)
        assert abs(np.mean(ratios) - 1.0) < 0.04, (name, ratios)


def _tampered_run(walled_map, estimate: str, tamper: bool) -> np.ndarray:
    config = ModelConfig(strategy="pgs", regime="release", n_agents=3, release_estimate=estimate,
                         **SMALL)  # fmt: skip
    sim = Simulation(walled_map, config, seed=5, capacity=100)
    sim.run(1500)
    if tamper:  # a floor the robots never see: no dirt anywhere, or far too much in total
        sim.episode.dirt.amount[:] = 0
        sim.episode.dirt.counters[REMAINING] = 10**9
    sim.run(3000)
    return sim.episode.world.agents["position"].copy()


def test_the_decentralised_fleet_reads_no_dirt(walled_map):
    # PGS and the visit-time estimate use the visit times only: changing the true dirt
    # changes nothing the robots do. The centralised estimate reads it, and does change.
    np.testing.assert_array_equal(_tampered_run(walled_map, "visit_times", False),
                                  _tampered_run(walled_map, "visit_times", True))  # fmt: skip
    assert not np.array_equal(_tampered_run(walled_map, "true", False),
                              _tampered_run(walled_map, "true", True))  # fmt: skip


def test_expected_dirt_is_sum_of_p_times_time_since_the_visit():
    p = np.array([0.5, 0.0, 0.25, 0.125])
    t_visit = np.array([3, 0, 7, 10], dtype=np.int64)
    assert expected_dirt(p, t_visit, 11) == 0.5 * 8 + 0.25 * 4 + 0.125 * 1


@pytest.mark.parametrize(("weight", "expected"), [("p", 0), ("sqrt_p", 2)])
def test_sqrt_weighted_pgs_ranks_by_sqrt_p_times_age(weight, expected):
    # x (node 0, P = 0.36) was cleaned at tick 9, y (node 2, P = 0.01) never. At time 10,
    # EL = P age ranks x first (0.36 against 0.1); sqrt(P) age ranks y first (0.6 against 1.0)
    grid = ccpp_env.parse_map("xBy", legend={"x": 0.36, "y": 0.01}, base_p=0.0)
    config = ModelConfig(strategy="pgs", n_agents=1, n_g=1, pgs_weight=weight)
    sim = Simulation(grid, config, seed=0, capacity=10)
    order, t_visit = sim.episode.order, sim.episode.world.t_visit
    t_visit[0] = 9  # x was cleaned at tick 9, y never
    record_visit(order.nodes, order.classes, order.pool, 0)
    target = target_pgs(order, t_visit, 10, 1, 1, np.random.default_rng(0))
    assert target == expected


def test_bad_release_options_name_the_parameter():
    with pytest.raises(ValueError, match="release_estimate='oracle' is not valid"):
        ModelConfig(release_estimate="oracle")
    with pytest.raises(ValueError, match="release_margin=1.5"):
        ModelConfig(release_margin=1.5)
    with pytest.raises(ValueError, match="release_gap=0"):
        ModelConfig(release_gap=0)
    with pytest.raises(ValueError, match="pgs_weight='log' is not valid"):
        ModelConfig(pgs_weight="log")


def test_the_release_fleet_scores_through_the_env_as_in_run_trial():
    pytest.importorskip("torch")
    from baselines.evaluation import EvalSpec, evaluate

    score = evaluate(EvalSpec("amtds-esc", map="d", regime="release", seed=1, ticks=4000))
    trial = ccpp_env.run_trial("d", "amtds-esc", "release", 4000, seed=1)
    np.testing.assert_array_equal(score["D"], trial.D)
    np.testing.assert_array_equal(score["C"], trial.C)
