"""The model's rules on whole runs: conservation, batteries, energy, determinism, errors."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest
from grids import grid

import ccpp_env
from ccpp_env.config import ModelConfig
from ccpp_env.controllers import registry
from ccpp_env.planning.codes import Stat
from ccpp_env.simulation import Simulation

STRATEGIES = list(ccpp_env.PAPER_STRATEGIES)
#: Every controller of run_trial (the registry's) under every regime it runs.
EVERY_CONTROLLER = [
    (name, regime)
    for unit in registry.CONTROLLERS
    for name in unit.names
    for regime in unit.regimes or ccpp_env.REGIMES
]
CONTROLLERS = [
    *grid(STRATEGIES, ccpp_env.REGIMES),
    *((s, r) for s, r in EVERY_CONTROLLER if s not in STRATEGIES),
]  # parametrize: the rest slow
# Small-map settings under which every regime acts within a few thousand ticks.
SMALL = dict(b_max=90.0, n_range=6, t_check=10, t_wait=5, d_th=2)


def small_sim(walled_map, strategy="amtds-esc", regime="usual", seed=0, **options):
    config = ModelConfig(strategy=strategy, regime=regime, n_agents=3, **{**SMALL, **options})
    return Simulation(walled_map, config, seed, capacity=1000)


@pytest.mark.filterwarnings("ignore:strategy='tours' needs about")  # a small fleet on purpose
@pytest.mark.parametrize(("strategy", "regime"), CONTROLLERS)
def test_every_tick_agents_move_one_edge_and_keep_battery_in_range(walled_map, strategy, regime):
    sim = small_sim(walled_map, strategy, regime, seed=1)
    neighbours = sim.static.graph.neighbours
    previous = sim.episode.world.agents["position"].copy()
    for _ in range(3000):
        sim.run(1)
        agents = sim.episode.world.agents
        for i, (before, after) in enumerate(zip(previous, agents["position"], strict=True)):
            assert after == before or after in neighbours[before], (i, before, after)
            row, col = sim.static.graph.rc[after]
            assert walled_map.floor[row, col] and walled_map.rows[row][col] != "#"
        assert (agents["battery"] >= 0).all() and (agents["battery"] <= SMALL["b_max"]).all()
        previous = agents["position"].copy()
    amounts = sim.episode.dirt.amount
    arrived, vacuumed, remaining = sim.episode.dirt.counters
    assert arrived == vacuumed + remaining and remaining == amounts.sum()
    assert (amounts[sim.static.graph.p == 0] == 0).all()


def test_d_is_the_mean_total_dirt_per_tick_and_c_the_mean_fleet_energy(walled_map):
    sim = small_sim(walled_map, "pgs", "wait", seed=2, window=7)
    dirt_per_tick, energy_per_tick = [], []
    for _ in range(70):
        sim.run(1)
        dirt_per_tick.append(sim.episode.dirt.amount.sum())
        energy_per_tick.append(sim.episode.world.agents["energy"].sum())
    expected_d = np.array(dirt_per_tick).reshape(10, 7).mean(axis=1)
    expected_c = np.array(energy_per_tick).reshape(10, 7).mean(axis=1)
    assert sim.episode.metrics.window[0]["n_closed"] == 10
    np.testing.assert_allclose(sim.episode.metrics.D[:10], expected_d, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sim.episode.metrics.C[:10], expected_c, rtol=0, atol=1e-12)


def _duty_cycle_energy(sim: Simulation, rest_ticks: np.ndarray) -> float:
    # Agent i moves M_i ticks, charges k (B_cons M_i - (B_max - b_i(T))) ticks and rests R_i
    # ticks, and does nothing else: M_i + charging + R_i = T, so
    # M_i = (T - R_i + k (B_max - b_i(T))) / (1 + k B_cons); the energy is B_cons sum_i M_i.
    cfg = sim.config
    battery_used = cfg.b_max - sim.episode.world.agents["battery"]
    moving = (sim.t - rest_ticks + cfg.k_charge * battery_used) / (1 + cfg.k_charge * cfg.b_cons)
    return float(cfg.b_cons * moving.sum())


@pytest.mark.parametrize(
    ("strategy", "regime", "return_mode"), grid(STRATEGIES, ccpp_env.REGIMES, ["charge", "dock"])
)
def test_energy_follows_the_duty_cycle_of_moving_charging_and_resting(
    walled_map, strategy, regime, return_mode
):
    sim = small_sim(walled_map, strategy, regime, seed=3, return_mode=return_mode)
    sim.run(5000)
    sim.close()
    result = ccpp_env.trial._result(sim, walled_map, 3, 0, 0.0)
    rest_ticks = sim.episode.fleet.stats[:, Stat.REST_TICKS]
    if regime == "usual" or (regime == "return" and return_mode == "charge"):
        assert rest_ticks.sum() == 0  # so C is 15-like: the duty cycle alone
    assert result.energy == pytest.approx(_duty_cycle_energy(sim, rest_ticks), abs=1e-9)


@pytest.mark.parametrize("regime", ["usual", "return"])
def test_fleet_energy_per_tick_is_15_on_map_b_over_a_long_run(regime):
    result = ccpp_env.run_trial("b", "amtds-esc", regime, ticks=300_000, seed=0)
    # 20 agents * 3 * 900 / 3600 = 15, plus at most 20 * 2700 * 3 / (4 * T) = 0.135 of
    # battery not yet recharged at the end.
    assert 15.0 <= result.C_mean <= 15.0 + 20 * 2700 * 3 / (4 * result.ticks)
    if regime == "return":
        assert result.actions["returns"] > 0


@pytest.mark.parametrize(
    ("regime", "options"),
    [("wait", {}), ("return", {"return_mode": "dock"}), ("both", {})],
)
def test_resting_at_the_base_lowers_energy_below_15(regime, options):
    result = ccpp_env.run_trial("b", "amtds-esc", regime, ticks=200_000, seed=0, **options)
    assert result.actions["rest_ticks"] > 0
    assert result.C_mean < 15.0
    assert result.dirt_arrived == result.dirt_vacuumed + result.dirt_remaining


def test_dirt_arrivals_match_sum_p_times_t_within_5_sigma():
    ticks = 200_000
    result = ccpp_env.run_trial("b", "r", "usual", ticks=ticks, seed=5)
    p = ccpp_env.get_map("b").p
    mean, sd = p.sum() * ticks, math.sqrt((p * (1 - p)).sum() * ticks)
    assert abs(result.dirt_arrived - mean) < 5 * sd


def test_same_seed_same_series_and_different_seeds_differ():
    first = ccpp_env.run_trial("c", "amtds-esc", "both", ticks=20_000, seed=7)
    again = ccpp_env.run_trial("c", "amtds-esc", "both", ticks=20_000, seed=7)
    other = ccpp_env.run_trial("c", "amtds-esc", "both", ticks=20_000, seed=8)
    np.testing.assert_array_equal(first.D, again.D)
    np.testing.assert_array_equal(first.C, again.C)
    assert first == again  # every measure, count and Q value
    assert not np.array_equal(first.D, other.D)


def test_amtds_selections_count_the_trips_and_single_strategies_use_one():
    result = ccpp_env.run_trial("d", "amtds-esc", "usual", ticks=20_000, seed=0)
    assert sum(result.selections.values()) == result.actions["trips"]
    assert all(count > 0 for count in result.selections.values())
    assert result.q.shape == (20, 4) and np.abs(result.q).sum() > 0
    single = ccpp_env.run_trial("d", "rs", "usual", ticks=5_000, seed=0)
    assert single.selections == {"r": 0, "pgs": 0, "rs": single.actions["trips"], "bnps": 0}


def test_windows_cover_the_trial_with_a_partial_last_window():
    result = ccpp_env.run_trial("a", "pgs", "usual", ticks=1_050, seed=0)
    assert len(result.D) == len(result.C) == 11
    assert result.energy == pytest.approx(result.C[:10].sum() * 100 + result.C[10] * 50)


def _small_results() -> dict[str, list[float]]:
    grid = ccpp_env.parse_map(
        "#######\n#xx.yy#\n#.#B#x#\n#y....#\n#######", legend={"x": 0.2, "y": 0.05}, d_req=2.0
    )
    out = {}
    for strategy, regime in EVERY_CONTROLLER:
        config = ModelConfig(strategy=strategy, regime=regime, n_agents=3, **SMALL)
        sim = Simulation(grid, config, seed=4, capacity=10)
        sim.run(400)
        out[f"{strategy}/{regime}"] = [
            *sim.episode.metrics.D.tolist(),
            *sim.episode.metrics.C.tolist(),
            *sim.episode.fleet.stats.sum(axis=0).tolist(),
        ]
    return out


@pytest.mark.filterwarnings("ignore:strategy='tours' needs about")  # a small fleet on purpose
@pytest.mark.slow  # 4-7 s: the fast tier leaves it to make test
def test_pure_python_path_gives_the_same_run_as_the_compiled_core():
    code = (
        "import json, sys\n"
        "sys.path.insert(0, 'tests')  # where pytest finds grids.py\n"
        "from tests.test_rules import _small_results\n"
        "print(json.dumps(_small_results()))\n"
    )
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True,
        cwd=os.path.dirname(os.path.dirname(__file__)),
    )  # fmt: skip
    import json

    assert json.loads(out.stdout) == _small_results()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"map_name": "z"}, "map"),
        ({"strategy": "greedy"}, "strategy='greedy'.*r, pgs, rs, bnps, amtds, amtds-esc"),
        ({"regime": "never"}, "regime='never'.*usual, return, wait, both"),
        ({"ticks": 0}, "ticks=0"),
        ({"ticks": -5}, "ticks=-5"),
        ({"n_agents": 0}, "n_agents=0"),
        ({"seed": -1}, "seed=-1"),
        ({"return_mode": "park"}, "return_mode='park'"),
        ({"epsilon": 1.5}, r"epsilon=1.5.*\[0, 1\]"),
        ({"b_cons": 0}, "b_cons=0"),
        ({"t_s": 60}, "t_s=60 must be smaller than t_l=50"),
        ({"map_str": "###\n#.#\n###"}, "base"),
        ({"map_str": "#B.#\n#..\n####"}, "row 2"),
        ({"map_str": "B.q"}, "column 3"),
        ({"map_str": "B..", "regime": "wait"}, "d_req"),
        ({"ticks": 10**12}, r"ticks=1,000,000,000,000 is not valid.*149.0 GiB"),
        ({"map_name": "d", "n_agents": 10**6}, r"n_agents=1,000,000 is not valid.*at most 39,211"),
        ({"b_cons": 3000.0}, "b_cons=3000.0 is not valid with b_max=2700.0"),
        ({"map_name": "d", "map_str": "B.."}, "map_name='d' and map_str were both given"),
        ({"return_mode": "dock"}, "return_mode='dock' is not valid with regime='usual'"),
        ({"map_str": "B.\f.."}, r"unknown symbol '\\x0c' at row 1, column 3"),
    ],
)
def test_bad_input_raises_value_error_naming_it(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ccpp_env.run_trial(**{"ticks": 10, **kwargs})


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"map_str": 5}, "map_str=5 is not valid; give the ASCII map as a str"),
        ({"map_str": b"B.."}, "map_str=b'B..' is not valid"),
        ({"map_options": "share=0.5"}, "map_options='share=0.5' is not valid"),
    ],
)
def test_input_of_the_wrong_type_raises_type_error_naming_it(kwargs, match):
    with pytest.raises(TypeError, match=match):
        ccpp_env.run_trial(**{"ticks": 10, **kwargs})


def test_floor_beyond_half_a_battery_is_warned_of():
    # b_max = 2 b_cons: a robot can go one node out and back, so 4 of the 5 nodes are lost
    with pytest.warns(UserWarning, match="4 dirty nodes lie beyond half a battery's range"):
        ccpp_env.run_trial(map_str="B.....", ticks=10, b_max=6.0)


def test_numpy_numbers_are_plain_numbers_in_the_config():
    config = ModelConfig(b_max=np.float32(2700), n_agents=np.int64(3), epsilon=np.float64(0.05))
    assert (type(config.b_max), type(config.n_agents), type(config.epsilon)) == (float, int, float)
    assert config == ModelConfig(b_max=2700.0, n_agents=3, epsilon=0.05)


def test_unknown_option_raises_type_error_listing_the_valid_ones():
    with pytest.raises(TypeError, match="unknown model option.*n_gg.*valid options:.*n_g"):
        ccpp_env.run_trial(ticks=10, n_gg=4)


def test_dirt_probability_outside_unit_interval_is_rejected():
    with pytest.raises(ValueError, match="legend"):
        ccpp_env.parse_map("B.x", legend={"x": 1.5})
