"""The coverage baseline (strategy ``boustrophedon``): its order, its runs and its walks."""

from __future__ import annotations

import numpy as np
import pytest

import ccpp_env
from ccpp_env.config import ModelConfig
from ccpp_env.controllers.boustrophedon import boustrophedon_order
from ccpp_env.planning.codes import Mode, Stat
from ccpp_env.simulation import Simulation

#: A corridor: the base, then three dirty nodes x1 x2 x3 in a row (nodes 0, 1, 2, 3).
CORRIDOR = "######\n#Bxxx#\n######"


def corridor_run(ticks: int, **options: object) -> tuple[Simulation, list[int]]:
    grid = ccpp_env.parse_map(CORRIDOR, legend={"x": 0.125}, base_p=0.0)
    sim = Simulation(grid, ModelConfig(strategy="boustrophedon", n_agents=1, **options), 0, 100)
    positions = []
    for _ in range(ticks):
        sim.run(1)
        positions.append(int(sim.episode.world.agents["position"][0]))
    return sim, positions


def test_the_order_goes_row_by_row_turning_at_each_end():
    # B . .        nodes 0 1 2
    # . # .   ->   3 - 4 (row-major): row 0 left to right, row 1 right to left
    node_index = np.array([[0, 1, 2], [3, -1, 4]])
    assert boustrophedon_order(node_index).tolist() == [0, 1, 2, 4, 3]


def test_the_runs_cut_the_order_into_one_run_per_robot():
    grid = ccpp_env.parse_map("B..\n.#.", legend={}, base_p=0.1)
    for n, start in [(2, [0, 2, 5]), (3, [0, 1, 3, 5]), (7, [0, 0, 1, 2, 2, 3, 4, 5])]:
        sim = Simulation(grid, ModelConfig(strategy="boustrophedon", n_agents=n), 0, 1)
        strips = sim.static.controller
        assert strips.order.tolist() == [0, 1, 2, 4, 3]
        assert strips.start.tolist() == start
        assert sim.episode.controller.at.tolist() == start[:-1]


def test_a_robot_walks_its_run_back_and_forth():
    _, positions = corridor_run(12)
    assert positions == [1, 2, 3, 2, 1, 0, 1, 2, 3, 2, 1, 0]


def test_a_robot_goes_home_before_its_battery_runs_short_and_resumes_where_it_left():
    # B_max = 18, B_cons = 3: six moves. Out to x3 and back uses them all (b = 0 at the base
    # after tick 6); the step of tick 7 is refused, so it charges 1 a tick (k_charge = 1) for
    # 18 ticks (7-24), and at tick 25 it goes on towards x1, the next node of its run.
    sim, positions = corridor_run(27, b_max=18.0)
    assert positions == [1, 2, 3, 2, 1, 0] + [0] * 18 + [1, 2, 3]
    stats = sim.episode.fleet.stats[0]
    assert stats[Stat.CHARGES] == 1 and stats[Stat.FORCED_HOME] == 0


def test_a_robot_too_far_from_its_node_goes_home_first():
    # B_max = 12: four moves. At x2 (b = 6) the step to x3 would leave 3 < 3 d(x3, base) = 9,
    # so it turns home, a forced trip (x1 at tick 3, the base at 4), charges 12 ticks (5-16)
    # and walks out again towards x3.
    with pytest.warns(UserWarning, match="beyond half a battery"):  # x3, out of reach
        sim, positions = corridor_run(18, b_max=12.0)
    assert positions == [1, 2, 1, 0] + [0] * 12 + [1, 2]
    assert sim.episode.fleet.stats[0][Stat.FORCED_HOME] == 1
    assert sim.episode.fleet.planners[0]["mode"] == Mode.TRAVEL


def test_no_robot_strands_and_every_node_is_visited(walled_map):
    config = ModelConfig(strategy="boustrophedon", n_agents=3, b_max=120.0)
    sim = Simulation(walled_map, config, seed=2, capacity=100)
    sim.run(3_000)
    agents = sim.episode.world.agents
    assert (agents["battery"] >= 0).all()
    assert (sim.episode.world.t_visit > 0).all()  # every node cleaned at least once


@pytest.mark.parametrize(
    ("options", "match"),
    [({"regime": "wait"}, "regime='wait' is not valid with strategy='boustrophedon'")],
)
def test_a_regime_it_does_not_run_is_refused_naming_it(options, match):
    with pytest.raises(ValueError, match=match):
        ModelConfig(strategy="boustrophedon", **options)


def test_the_command_line_runs_it(capsys):
    from ccpp_env import cli

    assert cli.main(["run", "--map", "d", "--strategy", "boustrophedon", "--ticks", "300",
                     "--no-progress", "--json"]) == 0  # fmt: skip
    assert '"strategy": "boustrophedon"' in capsys.readouterr().out


def test_it_scores_through_the_evaluation_as_in_run_trial():
    from baselines.evaluation import EvalSpec, evaluate

    score = evaluate(EvalSpec("boustrophedon", map="d", seed=3, ticks=3_000, warmup=1_000))
    trial = ccpp_env.run_trial("d", "boustrophedon", ticks=3_000, seed=3)
    np.testing.assert_array_equal(score["D"], trial.D)
    np.testing.assert_array_equal(score["C"], trial.C)
