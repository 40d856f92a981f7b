"""Robots that do not know P_v (``known_p=False``): the estimate and who reads it.

The rule (``ccpp_env.planning.rates``, docs/scenarios.md): F_v is the dirt the fleet found on
v, P_bar = sum F_v / sum t_visit^v, and P^_v = (F_v + kappa P_bar*) / (t_visit^v + kappa)
for a node cleaned since tick 0, P_bar* for one never cleaned, where P_bar* is P_bar as of
the table's last refresh, which comes whenever P_bar moves by more than 1 %.
"""

from __future__ import annotations

import numpy as np
import pytest
from grids import grid

import ccpp_env
from ccpp_env.config import ModelConfig
from ccpp_env.core.graph import distance
from ccpp_env.planning.rates import MEAN
from ccpp_env.simulation import Simulation, advance

SMALL = dict(n_range=6, t_check=10, t_wait=5, d_th=2)
CONTROLLERS = grid(ccpp_env.PAPER_STRATEGIES, ccpp_env.REGIMES)


def rule(found: np.ndarray, last: np.ndarray, mean: float, kappa: float) -> np.ndarray:
    """P^_v of every node given F_v, t_visit^v and the table's P_bar."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(last > 0, (found + kappa * mean) / (last + kappa), mean)


@pytest.mark.parametrize("kappa", [50.0, 0.0])
def test_the_estimate_follows_its_rule_at_every_tick(walled_map, kappa):
    config = ModelConfig(n_agents=3, regime="both", known_p=False, rate_prior_ticks=kappa,
                         b_max=120.0, b_cons=4.0, **SMALL)  # fmt: skip
    sim = Simulation(walled_map, config, seed=4, capacity=100)
    m = sim.static.graph.p.shape[0]
    found, last, table_mean = np.zeros(m), np.zeros(m, dtype=np.int64), 0.0
    before, saw_unseen, refreshes = sim.episode.rates.p.copy(), False, 0
    assert (before == 0).all()  # nothing found yet: every node reads 0
    for t in range(1, 2001):
        sim.run(1)
        world = sim.episode.world
        for agent in world.agents:  # the first robot on a node takes all of its dirt
            v = agent["position"]
            if world.t_visit[v] == t:
                last[v] = t
            found[v] += agent["vacuumed"]
        np.testing.assert_array_equal(last, world.t_visit)
        mean = found.sum() / last.sum()  # P_bar after tick t (the base is cleaned at tick 1)
        p, cleaned = sim.episode.rates.p, last == t
        if abs(mean - table_mean) > 0.01 * table_mean:  # refreshed: every node afresh
            table_mean, refreshes = mean, refreshes + 1
            np.testing.assert_array_equal(p, rule(found, last, mean, kappa))
        else:  # the cleaned nodes only, with the table's P_bar
            np.testing.assert_array_equal(p[cleaned], rule(found, last, table_mean, kappa)[cleaned])
            np.testing.assert_array_equal(p[~cleaned], before[~cleaned])
        assert sim.episode.rates.totals[MEAN] == table_mean
        before, saw_unseen = p.copy(), saw_unseen or (last == 0).any()
    assert saw_unseen and 1 < refreshes < 1000  # both branches were checked
    np.testing.assert_array_equal(sim.episode.rates.found, found)
    assert found.sum() == sim.episode.dirt.counters[1]  # every piece vacuumed is booked


def test_the_estimate_finds_each_class_rate():
    # Two classes on an open 6 x 8 room: 0.02 (x) and 0.002 (.). After 40,000 ticks each
    # class has about 0.02 * 40,000 * 12 = 9,600 and 0.002 * 40,000 * 35 = 2,800 pieces
    # behind it: the pooled rate F / t_visit has a relative standard error of 1-2 %; the
    # tolerance, 10 %, is over 5 of them. The mean estimate of a class is within 15 %.
    text = "\n".join(["Bxx.....", "xx......", "......xx", "...xx...", "xx......", "......xx"])
    grid = ccpp_env.parse_map(text, legend={"x": 0.02, ".": 0.002}, d_req=5.0, name="two")
    config = ModelConfig(n_agents=4, strategy="pgs", known_p=False, b_max=300.0, **SMALL)
    sim = Simulation(grid, config, seed=6, capacity=1000)
    sim.run(40_000)
    p, rates, t_visit = sim.static.graph.p, sim.episode.rates, sim.episode.world.t_visit
    for value in (0.02, 0.002):
        cls = (p == value) & (t_visit > 0)
        assert cls.sum() >= 10
        assert rates.found[cls].sum() / t_visit[cls].sum() == pytest.approx(value, rel=0.10)
        assert rates.p[cls].mean() == pytest.approx(value, rel=0.15)


def play_with_rates(known_p: bool, swap_graph: bool, swap_rates: bool) -> tuple[np.ndarray, ...]:
    """6,000 ticks of map (d) from one seed, the graph's P_v and/or the planners' replaced.

    The dirt keeps arriving by the true P either way (the dirt process holds its own).
    """
    config = ModelConfig(n_agents=5, regime="both", known_p=known_p)
    sim = Simulation(ccpp_env.get_map("d"), config, seed=7, capacity=100)
    graph, episode = sim.static.graph, sim.episode
    other = np.roll(graph.p, 1234)  # other rates, other rankings
    static = sim.static._replace(graph=graph._replace(p=other)) if swap_graph else sim.static
    if swap_rates:
        episode.rates.p[:] = other
    advance(static, episode, sim.rng, 6000)
    return episode.world.t_visit.copy(), episode.dirt.counters.copy()


def same_play(a: tuple[np.ndarray, ...], b: tuple[np.ndarray, ...]) -> bool:
    return all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


@pytest.mark.parametrize("known_p", [False, True])
def test_the_planners_read_p_only_through_their_rates(known_p):
    base = play_with_rates(known_p, swap_graph=False, swap_rates=False)
    assert same_play(base, play_with_rates(known_p, swap_graph=True, swap_rates=False))
    if known_p:  # the same swap in the rates they read changes their play
        assert not same_play(base, play_with_rates(known_p, swap_graph=False, swap_rates=True))


@pytest.mark.parametrize(("strategy", "regime"), CONTROLLERS)
def test_every_paper_agent_keeps_the_invariants_without_knowing_p(walled_map, strategy, regime):
    config = ModelConfig(strategy=strategy, regime=regime, n_agents=3, b_max=120.0,
                         b_cons=4.0, known_p=False, **SMALL)  # fmt: skip
    sim = Simulation(walled_map, config, seed=8, capacity=1000)
    graph = sim.static.graph
    for _ in range(1500):
        sim.run(1)
        agents = sim.episode.world.agents
        assert ((agents["battery"] >= 0) & (agents["battery"] <= 120.0)).all()
        for robot in agents:
            assert robot["battery"] >= 4.0 * distance(graph, robot["position"], robot["home"])
    arrived, vacuumed, remaining = sim.episode.dirt.counters
    assert arrived == vacuumed + remaining == vacuumed + sim.episode.dirt.amount.sum()
    assert vacuumed > 0 and np.isfinite(sim.episode.rates.p).all()


@pytest.mark.parametrize("action_mode", ["move", "strategy"])
def test_the_env_without_known_rates_passes_pettingzoos_tests(walled_map, action_mode):
    from pettingzoo.test import parallel_api_test, parallel_seed_test

    options = dict(map_name=walled_map, n_agents=3, action_mode=action_mode, max_cycles=150,
                   known_p=False)  # fmt: skip
    parallel_api_test(ccpp_env.parallel_env(**options), num_cycles=150)
    parallel_seed_test(lambda: ccpp_env.parallel_env(**options))


def test_the_envs_coarse_map_summed_afresh_equals_the_running_sums():
    # With P known the coarse map is kept by running sums; summed afresh (as it is for an
    # estimate, which moves) it must read the same.
    from ccpp_env.envs.copies import observe_copy

    env = ccpp_env.parallel_env(map_name="b", n_agents=6, action_mode="move")
    env.reset(seed=9)
    for _ in range(300):
        env.step({a: env.action_space(a).sample() for a in env.agents})
    static, copy = env._static, env._copy
    running = copy.observations.copy()
    fresh = static._replace(
        sim=static.sim._replace(params=static.sim.params._replace(known_p=False))
    )
    observe_copy(fresh, copy, False)
    np.testing.assert_allclose(copy.observations, running, rtol=1e-5, atol=1e-6)


def test_the_env_observes_the_estimate_not_the_truth(walled_map):
    # The EL window of every robot reads P^_v (t - t_visit^v), not P_v (t - t_visit^v).
    from ccpp_env.envs.observations import N_SCALARS

    radius = 1
    env = ccpp_env.parallel_env(map_name=walled_map, n_agents=3, action_mode="move",
                                known_p=False, obs_radius=radius)  # fmt: skip
    observations, _ = env.reset(seed=10)
    for _ in range(60):
        observations, *_ = env.step({a: env.action_space(a).sample() for a in env.agents})
    graph, world, rates = env.graph, env.world, env.episode.rates
    t = int(world.clock[0])

    def window(p: np.ndarray, robot: int) -> list[float]:
        r0, c0 = graph.rc[world.agents[robot]["position"]]
        values = []
        for r in range(r0 - radius, r0 + radius + 1):
            for c in range(c0 - radius, c0 + radius + 1):
                inside = 0 <= r < graph.node_index.shape[0] and 0 <= c < graph.node_index.shape[1]
                u = graph.node_index[r, c] if inside else -1
                el = p[u] * (t - world.t_visit[u]) if u >= 0 else 0.0
                values.append(el / (1 + el))
        return values

    cells = (2 * radius + 1) ** 2
    for robot, agent in enumerate(env.agents):
        seen = observations[agent]["observation"][N_SCALARS : N_SCALARS + cells]
        np.testing.assert_allclose(seen, window(rates.p, robot), rtol=1e-6)
        assert not np.allclose(seen, window(graph.p, robot), rtol=1e-3)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (dict(known_p="no"), "known_p='no' is not valid"),
        (dict(rate_prior_ticks=-1.0), "rate_prior_ticks=-1.0 is not valid"),
        (dict(rate_prior_ticks=float("nan")), "rate_prior_ticks=nan is not valid"),
    ],
)
def test_bad_rate_options_name_the_field(options, message):
    with pytest.raises(ValueError, match=message):
        ModelConfig(**options)


def test_tours_refuses_unknown_rates():
    with pytest.raises(ValueError, match="strategy='tours' is not valid with known_p=False"):
        ccpp_env.run_trial("b", "tours", "usual", 10, seed=0, known_p=False)
