"""The centralised planner (strategy ``tours``): its routes, its schedule and its guarantees."""

from __future__ import annotations

import numpy as np
import pytest

import ccpp_env
from ccpp_env.config import ModelConfig
from ccpp_env.controllers.tours.crews import cursor_node, predicted_battery
from ccpp_env.controllers.tours.routes import MAX_PERIOD, Role, closed_walk, plan_tours
from ccpp_env.core.dirt import REMAINING
from ccpp_env.simulation import Simulation

#: A corridor: the base, then three dirty nodes x1 x2 x3 (P = 1/8) in a row.
CORRIDOR = "######\n#Bxxx#\n######"


def corridor(d_req: float = 1.3125) -> ccpp_env.GridMap:
    return ccpp_env.parse_map(CORRIDOR, legend={"x": 0.125}, base_p=0.0, d_req=d_req)


def test_a_closed_walk_visits_every_member_by_single_edges(walled_map):
    graph = Simulation(walled_map, ModelConfig(n_agents=1), 0, capacity=1).static.graph
    member = graph.p > 0.1  # the x nodes, two of them apart from the others
    walk = closed_walk(graph.neighbours, member, int(np.flatnonzero(member)[0]))
    assert set(np.flatnonzero(member)) <= set(walk.tolist())
    for u, v in zip(walk, np.roll(walk, -1), strict=True):
        assert v in graph.neighbours[u]


def test_the_corridor_plan_is_the_hand_computed_one():
    # x1 is nearest the base, so the walk is x1 x2 x3 x2 (L = 4, back to x1 from x2).
    # W = 3 P / 2 = 0.1875, and one walk takes all the dirt: W (T - 1) = D_target, so
    # T = 1 + 1.3125 / 0.1875 = 8 ticks, the cursor moves L / T = 0.5 nodes per tick.
    config = ModelConfig.from_options(strategy="tours", n_agents=3, tours_margin=0.0)
    sim = Simulation(corridor(), config, 0, capacity=10)
    plan = plan_tours(sim.static.graph, 1.3125, 0.0)
    x1, x2, x3 = 1, 2, 3
    assert plan.tiers == ((0.125,),) and plan.lengths == (4,) and plan.slots == (1,)
    assert plan.routes.walk.tolist() == [x1, x2, x3, x2]
    assert plan.periods[0] == pytest.approx(8.0) and plan.weights[0] == pytest.approx(0.1875)
    assert plan.moves_per_tick == pytest.approx(0.5)
    assert plan.planned_dirt == pytest.approx(1.3125)


def test_a_huge_requirement_plans_the_longest_period():
    # D_req = 1e308 gave T = inf: a cursor of speed 0, and robots_needed divided by it
    sim = Simulation(
        corridor(1e308), ModelConfig.from_options(strategy="tours", n_agents=1), 0, capacity=1
    )
    plan = plan_tours(sim.static.graph, 1e308, 0.0)
    assert MAX_PERIOD == 2.0**61
    assert plan.periods == (MAX_PERIOD,) and plan.slots == (1,) and plan.robots_needed == 1
    assert plan.routes.walk_speed.tolist() == [4 / MAX_PERIOD]
    assert plan.planned_dirt == 0.1875 * (MAX_PERIOD - 1.0)


@pytest.mark.filterwarnings("ignore:strategy='tours' needs about")  # 3 robots: enough here
def test_the_corridor_schedule_tick_by_tick():
    # The cursor is at walk[floor(t / 2) mod 4]: x1 x1 | x2 x2 | x3 x3 | x2 x2 | x1 ...
    # At tick 1 the slot has no crew: robot 0 (the fullest, lowest index) is sent to the
    # first cursor node it reaches in time, x2 at tick 3 (2 moves in ticks 1-3), waits
    # there, takes the slot at tick 4 and follows the cursor. The others stay at the base.
    config = ModelConfig.from_options(strategy="tours", n_agents=3, tours_margin=0.0, b_max=300.0)
    sim = Simulation(corridor(), config, seed=0, capacity=10)
    routes = sim.static.controller._replace(walk_speed=np.array([0.5]))  # exactly 8 ticks
    sim.static = sim.static._replace(controller=routes)
    positions, energy = [], []
    for _ in range(12):
        sim.run(1)
        positions.append(sim.episode.world.agents["position"].tolist())
        energy.append(sim.episode.world.agents["energy"].tolist())
    x1, x2, x3 = 1, 2, 3
    assert [p[0] for p in positions] == [x1, x2, x2, x3, x3, x2, x2, x1, x1, x2, x2, x3]
    assert all(p[1:] == [0, 0] for p in positions)
    assert [e[0] for e in energy] == [3, 3, 0, 3, 0, 3, 0, 3, 0, 3, 0, 3]
    assert sim.episode.controller.crew.tolist() == [0]
    assert sim.episode.controller.role.tolist() == [Role.CREW, Role.AT_BASE, Role.AT_BASE]


def test_a_crew_is_relieved_before_its_battery_runs_out(walled_map):
    # Batteries of 30 moves on the walled map: crews change often. Every tick each robot
    # can still reach the base, a crew stands on its cursor, and slots are crewed nearly
    # always once the fleet is out (16 robots: the plan asks for 11, see robots_needed).
    config = ModelConfig.from_options(strategy="tours", n_agents=16, b_max=90.0, tours_reserve=2.0)
    sim = Simulation(walled_map, config, seed=2, capacity=1000)
    graph, routes, crews = sim.static.graph, sim.static.controller, sim.episode.controller
    crewed, handovers, previous = 0, 0, crews.crew.copy()
    for t in range(1, 6001):
        sim.run(1)
        agents = sim.episode.world.agents
        home = graph.dist[agents["position"], graph.base]  # the walled map has the table
        assert (agents["battery"] >= config.b_cons * home).all()  # nobody can strand
        for k, robot in enumerate(crews.crew):
            if robot >= 0:
                crewed += t > 200
                if crews.role[robot] == Role.CREW and previous[k] == robot:
                    assert agents["position"][robot] == cursor_node(routes, k, t)
        handovers += int((crews.crew != previous).sum())
        previous = crews.crew.copy()
    assert handovers > 20
    assert crewed >= 0.9 * 5800 * len(crews.crew)


@pytest.mark.filterwarnings("ignore:strategy='tours' needs about")  # a small fleet on purpose
def test_the_planner_reads_no_dirt(walled_map):
    # The routes and the crews use the map, P_v and the batteries: a floor the robots never
    # see (no dirt at all, or far too much) changes nothing they do.
    def run(tamper: bool) -> np.ndarray:
        config = ModelConfig.from_options(strategy="tours", n_agents=4, b_max=90.0)
        sim = Simulation(walled_map, config, seed=5, capacity=100)
        sim.run(1500)
        if tamper:
            sim.episode.dirt.amount[:] = 0
            sim.episode.dirt.counters[REMAINING] = 10**9
        sim.run(3000)
        return sim.episode.world.agents["position"].copy()

    np.testing.assert_array_equal(run(False), run(True))


def test_the_periods_minimise_the_moves_for_the_planned_dirt():
    # Other periods with the same planned dirt cost more moves per tick.
    grid = ccpp_env.parse_map("#########\n#rrr.ggg#\n#...B...#\n#########",
                              legend={"r": 0.01, "g": 0.001}, d_req=5.0)  # fmt: skip
    graph = Simulation(grid, ModelConfig(n_agents=1), 0, capacity=1).static.graph
    plan = plan_tours(graph, 5.0, 0.1)
    lengths, weights, periods = map(np.array, (plan.lengths, plan.weights, plan.periods))
    target = float(weights @ (periods - 1))
    assert target == pytest.approx(4.5)
    best = float((lengths / periods).sum())
    assert best == pytest.approx(plan.moves_per_tick)
    assert len(lengths) >= 2  # several tiers, so there is an allocation to get wrong
    dirt = weights * (periods - 1)  # each tier's planned dirt
    for other in range(1, len(lengths)):  # move dirt between tier 0 and each other tier
        for shift in (-0.3, -0.1, 0.1, 0.3):
            delta = shift * min(dirt[0], dirt[other])
            moved = periods.copy()
            moved[0] = 1 + (dirt[0] + delta) / weights[0]
            moved[other] = 1 + (dirt[other] - delta) / weights[other]
            assert float(weights @ (moved - 1)) == pytest.approx(target)
            assert float((lengths / moved).sum()) > best, (other, shift)


def test_the_mean_dirt_stays_below_the_plan_on_a_small_map(walled_map):
    # The plan counts only the sweeps; the robots' trips to and from the base clean more, so
    # the measured mean D is at most the planned dirt (1 - margin) D_req, up to the noise of
    # 20 seeds of 20,000 ticks (the plan reads in D_req = 2.0 of the walled map).
    graph = Simulation(walled_map, ModelConfig(n_agents=1), 0, capacity=1).static.graph
    plan = plan_tours(graph, 2.0, 0.1, battery=(900.0, 3.0, 1.0))
    means = []
    for seed in range(20):
        config = ModelConfig.from_options(
            strategy="tours", n_agents=plan.robots_needed + 1, b_max=900.0
        )
        sim = Simulation(walled_map, config, seed=seed, capacity=1000)
        sim.run(20_000)
        means.append(sim.episode.metrics.D[20:200].mean())  # after a burn-in of 2,000 ticks
    planned = plan.planned_dirt
    assert np.mean(means) <= planned * 1.05
    assert np.mean(means) >= 0.3 * planned  # and it is the sweeps that keep it there


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"regime": "wait"}, "regime='wait' is not valid with strategy='tours'"),
        ({"tours_margin": 1.0}, "tours_margin=1.0 is not valid"),
        ({"tours_margin": -0.1}, "tours_margin"),
        ({"tours_reserve": -1}, "tours_reserve"),
    ],
)
def test_bad_planner_options_name_the_parameter(options, match):
    with pytest.raises(ValueError, match=match):
        ModelConfig.from_options(strategy="tours", **options)


def test_the_planner_needs_a_requirement():
    with pytest.raises(ValueError, match="strategy='tours' needs a requirement"):
        ccpp_env.run_trial(map_str="Brr", strategy="tours", ticks=10)


def _crewed_run(walled_map, tamper: bool) -> tuple[np.ndarray, int]:
    config = ModelConfig.from_options(strategy="tours", n_agents=16, b_max=90.0, tours_reserve=2.0)
    sim = Simulation(walled_map, config, seed=3, capacity=1000)
    routes, crews, agents = sim.static.controller, sim.episode.controller, sim.episode.world.agents
    checked, extra, raised = 0, 1000.0, np.zeros(config.n_agents, dtype=bool)
    for t in range(1, 4001):
        sim.run(1)
        on_slot = [(k, r) for k, r in enumerate(crews.crew)
                   if r >= 0 and crews.role[r] == Role.CREW and crews.slot[r] == k]  # fmt: skip
        crewing = {robot for _, robot in on_slot}
        for robot in np.flatnonzero(raised):  # off its slot: the true battery is back
            if robot not in crewing:
                agents["battery"][robot] -= extra
                raised[robot] = False
        for k, robot in on_slot:
            truth = agents["battery"][robot] - (extra if raised[robot] else 0.0)
            assert predicted_battery(routes, crews, sim.static.params, k, t) == truth, (t, k)
            checked += 1
            if tamper and not raised[robot]:  # a crew fuller than the planner could know
                agents["battery"][robot] += extra
                raised[robot] = True
    return agents["position"].copy(), checked


def test_the_dispatch_needs_only_what_the_base_knows(walled_map):
    # A crew's battery is predicted exactly from its battery when it left the base, its way out
    # and its cursor's steps. The dispatch reads that prediction: a crew whose true battery is
    # raised while it is on its slot is relieved as before, and every robot moves as before.
    positions, checked = _crewed_run(walled_map, tamper=False)
    assert checked > 5000
    tampered, _ = _crewed_run(walled_map, tamper=True)
    np.testing.assert_array_equal(positions, tampered)


def test_the_planner_scores_through_evaluate_as_in_run_trial():
    from baselines.evaluation import EvalSpec, evaluate

    score = evaluate(EvalSpec("tours", map="d", seed=3, ticks=20_000, warmup=2_000))
    trial = ccpp_env.run_trial("d", "tours", ticks=20_000, seed=3)
    np.testing.assert_array_equal(score["D"], trial.D)
    np.testing.assert_array_equal(score["C"], trial.C)
    # The env's paper reward summed over the robots: 1 per piece of dirt vacuumed, 0.01 per
    # unit of energy, and each robot 1 per unit of D_t / D_req - 1 above the requirement, over
    # the ticks after the warm-up.
    sim = Simulation(
        ccpp_env.get_map("d"), ModelConfig.from_options(strategy="tours"), 3, capacity=300
    )
    sim.run(2_000)
    vacuumed, excess = sim.episode.dirt.counters[1], 0.0
    for _ in range(18_000):
        sim.run(1)
        excess += max(0.0, sim.episode.dirt.counters[REMAINING] / 110.0 - 1.0)
    dirt = sim.episode.dirt.counters[1] - vacuumed
    energy = trial.C[20:].sum() * 100
    expected = (dirt - 0.01 * energy - 20 * excess) / 18_000
    assert score["reward_per_tick"] == pytest.approx(expected, rel=1e-9)
    warm = evaluate(EvalSpec("tours", map="d", seed=3, ticks=20_000, warmup=2_000,
                             start="warm", warm_ticks=5_000))  # fmt: skip
    assert warm["dirt_arrived"] == warm["dirt_vacuumed"] + warm["dirt_remaining"]
    with pytest.raises(ValueError, match="regime='both' is not valid with strategy='tours'"):
        EvalSpec("tours", regime="both")
