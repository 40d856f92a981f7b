"""Scenarios beyond the paper's setting: robots with batteries of their own (docs/scenarios.md)."""

from __future__ import annotations

import numpy as np
import pytest
from grids import grid

import ccpp_env
from ccpp_env.bounds import cheapest_energy
from ccpp_env.config import ModelConfig
from ccpp_env.core.graph import distance
from ccpp_env.envs.observations import Scalar
from ccpp_env.simulation import Simulation

#: Three robots: a big slow battery, the paper's shape scaled down, and a small cheap one.
MIXED = dict(b_max=(120.0, 90.0, 40.0), b_cons=(4.0, 3.0, 1.0), k_charge=(0.5, 1.0, 2.0))
SMALL = dict(n_range=6, t_check=10, t_wait=5, d_th=2)
CONTROLLERS = grid(ccpp_env.PAPER_STRATEGIES, ccpp_env.REGIMES)


@pytest.mark.parametrize(("strategy", "regime"), CONTROLLERS)
def test_each_robot_keeps_its_own_battery_in_range_and_is_never_stranded(walled_map, strategy,
                                                                         regime):  # fmt: skip
    config = ModelConfig(strategy=strategy, regime=regime, n_agents=3, **MIXED, **SMALL)
    sim = Simulation(walled_map, config, seed=3, capacity=1000)
    graph, b_max, b_cons = sim.static.graph, np.array(MIXED["b_max"]), np.array(MIXED["b_cons"])
    before = sim.episode.world.agents.copy()
    for _ in range(2000):
        sim.run(1)
        agents = sim.episode.world.agents
        assert (agents["battery"] >= 0).all() and (agents["battery"] <= b_max).all()
        for i, robot in enumerate(agents):  # it can always still get home
            assert robot["battery"] >= b_cons[i] * distance(graph, robot["position"], robot["home"])
        moved = agents["position"] != before["position"]
        np.testing.assert_array_equal(agents["energy"], np.where(moved, b_cons, 0.0))  # eq. (5)
        charged = agents["battery"] > before["battery"]
        gain = np.minimum(before["battery"] + 1.0 / np.array(MIXED["k_charge"]), b_max)
        np.testing.assert_array_equal(agents["battery"][charged], gain[charged])  # eq. (4)
        before = agents.copy()
    arrived, vacuumed, remaining = sim.episode.dirt.counters
    assert arrived == vacuumed + remaining == vacuumed + sim.episode.dirt.amount.sum()


def test_a_fleet_of_one_battery_given_per_robot_plays_the_papers_trial_bit_for_bit():
    same = dict(b_max=(2700.0,) * 5, b_cons=[3.0] * 5, k_charge=np.ones(5))
    one = ccpp_env.run_trial("d", "amtds-esc", "both", 20_000, seed=1, n_agents=5)
    per_robot = ccpp_env.run_trial("d", "amtds-esc", "both", 20_000, seed=1, n_agents=5, **same)
    np.testing.assert_array_equal(one.D, per_robot.D)
    np.testing.assert_array_equal(one.C, per_robot.C)
    assert per_robot.config.b_max == (2700.0,) * 5 and not per_robot.config.heterogeneous


def test_c_ref_and_the_bound_use_each_robots_own_battery():
    config = ModelConfig(n_agents=3, **MIXED)
    # C_ref = sum_i B_cons^i / (1 + k^i B_cons^i) = 4/3 + 3/4 + 1/3
    assert config.c_reference == pytest.approx(4 / 3 + 3 / 4 + 1 / 3, rel=1e-15)
    # the cheapest moves first: robot 2 (B_cons 1) makes at most 1/3 move a tick, then robot 1
    assert cheapest_energy(config, 0.25) == pytest.approx(0.25)
    assert cheapest_energy(config, 0.5) == pytest.approx(1 / 3 + 3 * (0.5 - 1 / 3))
    assert cheapest_energy(ModelConfig(n_agents=3), 0.5) == 1.5  # one type: B_cons moves
    bound = ccpp_env.energy_lower_bound("d", n_agents=3, config=config)
    assert bound.c_min == pytest.approx(cheapest_energy(config, bound.visit_rates.sum()))
    with pytest.raises(ValueError, match="only kind='visit_rate' without standing"):
        ccpp_env.energy_lower_bound("d", n_agents=3, config=config, kind="base_trips")


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (dict(b_max=(100.0, 90.0)), r"b_max=\(100.0, 90.0\) is not valid: give one number, or "
                                    r"one per robot \(n_agents=3\), not 2"),
        (dict(b_cons=(3.0, 0.0, 3.0)), r"b_cons\[1\]=0.0 is not valid"),
        (dict(k_charge=(1.0, float("nan"), 1.0)), r"k_charge\[1\]=nan is not valid"),
        (dict(b_max=(90.0, 2.0, 90.0), b_cons=(3.0, 3.0, 3.0)),
         r"b_cons=3.0 is not valid with b_max=2.0 for robot 1"),
    ],
)  # fmt: skip
def test_bad_per_robot_batteries_name_the_field_and_the_robot(walled_map, options, message):
    with pytest.raises(ValueError, match=message):
        ccpp_env.run_trial(walled_map, "pgs", "usual", 100, seed=0, n_agents=3, **options)


def test_tours_refuses_a_fleet_of_different_batteries(walled_map):
    with pytest.raises(ValueError, match="strategy='tours' is not valid with robots of differ"):
        ccpp_env.run_trial(walled_map, "tours", "usual", 100, seed=0, n_agents=3, **MIXED)


def test_the_env_observes_each_robots_charge_against_its_own_b_max(walled_map):
    from pettingzoo.test import parallel_api_test

    parallel_api_test(ccpp_env.parallel_env(map_name=walled_map, n_agents=3, max_cycles=60,
                                            **MIXED), num_cycles=60)  # fmt: skip
    env = ccpp_env.parallel_env(map_name=walled_map, n_agents=3, flat_observation=True, **MIXED)
    env.reset(seed=0)
    for _ in range(5):
        observations, *_ = env.step({agent: 1 for agent in env.agents})  # north where it can
    agents = env.world.agents
    assert len(set(agents["battery"] / agents["b_max"])) > 1
    for i, agent in enumerate(env.agents):  # b / B_max^i, the robot's own capacity
        battery = observations[agent][Scalar.BATTERY]
        assert battery == pytest.approx(agents[i]["battery"] / MIXED["b_max"][i], rel=1e-6)


# ----------------------------------------------------------------- several charging bases
#: 5 rows x 9 columns, walls inside, two bases at opposite ends of the floor.
TWO_BASES = """
#########
#Bxx.yyy#
#.#..#x.#
#y....xB#
#########
"""


@pytest.fixture(scope="module")
def two_bases() -> ccpp_env.GridMap:
    return ccpp_env.parse_map(TWO_BASES, legend={"x": 0.2, "y": 0.05}, d_req=3.0, name="two")


@pytest.mark.parametrize("charge_at", ["home", "nearest"])
@pytest.mark.parametrize(("strategy", "regime"), CONTROLLERS)
def test_robots_charge_only_at_a_base_and_always_reach_theirs(two_bases, strategy, regime,
                                                              charge_at):  # fmt: skip
    config = ModelConfig(strategy=strategy, regime=regime, n_agents=3, b_max=60.0,
                         charge_at=charge_at, **SMALL)  # fmt: skip
    sim = Simulation(two_bases, config, seed=5, capacity=1000)
    graph = sim.static.graph
    bases = set(graph.bases.tolist())
    homes = sim.episode.world.agents["home"].copy()
    assert homes.tolist() == [graph.bases[0], graph.bases[1], graph.bases[0]]  # round robin
    assert (sim.episode.world.agents["position"] == homes).all()  # each starts at its home
    before = sim.episode.world.agents.copy()
    charged_at = set()
    for _ in range(2000):
        sim.run(1)
        agents = sim.episode.world.agents
        assert set(agents["home"].tolist()) <= bases
        if charge_at == "home":
            np.testing.assert_array_equal(agents["home"], homes)
        for robot in agents:
            assert robot["battery"] >= 3.0 * distance(graph, robot["position"], robot["home"])
        charging = agents["battery"] > before["battery"]
        assert set(agents["position"][charging].tolist()) <= bases
        if charge_at == "home":
            assert (agents["position"][charging] == homes[charging]).all()
        charged_at |= set(agents["position"][charging].tolist())
        before = agents.copy()
    assert charged_at == bases  # both bases are used
    arrived, vacuumed, remaining = sim.episode.dirt.counters
    assert arrived == vacuumed + remaining


def test_home_bases_can_be_given_per_robot_and_are_checked(two_bases):
    config = ModelConfig(n_agents=3, home_bases=(1, 1, 0))
    sim = Simulation(two_bases, config, seed=0, capacity=10)
    bases = sim.static.graph.bases
    assert sim.episode.world.agents["home"].tolist() == [bases[1], bases[1], bases[0]]
    first = Simulation(two_bases, ModelConfig(n_agents=3, home_bases="first"), 0, 10)
    assert (first.episode.world.agents["home"] == bases[0]).all()
    with pytest.raises(ValueError, match=r"home_bases=\(0, 2, 0\) is not valid: the map has 2"):
        Simulation(two_bases, ModelConfig(n_agents=3, home_bases=(0, 2, 0)), 0, 10)
    with pytest.raises(ValueError, match=r"home_bases\[1\]=-1 is not valid"):
        ModelConfig(n_agents=3, home_bases=(0, -1, 0))
    with pytest.raises(ValueError, match="home_bases="):
        ModelConfig(n_agents=3, home_bases="nearest")
    with pytest.raises(ValueError, match="strategy='tours' is not valid on a map of 2 bases"):
        ccpp_env.run_trial(two_bases, "tours", "usual", 100, seed=0, n_agents=3)


def test_the_nearest_base_of_every_node_follows_the_walls(two_bases):
    sim = Simulation(two_bases, ModelConfig(n_agents=2), seed=0, capacity=10)
    graph = sim.static.graph
    for v in range(len(graph.p)):
        to = [distance(graph, v, int(b)) for b in graph.bases]
        assert graph.nearest_base[v] == graph.bases[int(np.argmin(to))]


@pytest.mark.parametrize("bases", ["corners", "blocks"])
def test_the_paper_maps_have_variants_with_four_bases(bases):
    grid = ccpp_env.get_map("d", bases=bases)
    assert len(grid.bases) == 4 and grid.name == f"d-{bases}"
    assert grid.rows[50][50] != "B" and grid.n_nodes == ccpp_env.get_map("d").n_nodes
    result = ccpp_env.run_trial(grid, "amtds-esc", "both", 5000, seed=0)
    assert result.dirt_arrived == result.dirt_vacuumed + result.dirt_remaining
    with pytest.raises(ValueError, match="bases='edges' is not valid"):
        ccpp_env.get_map("d", bases="edges")


@pytest.mark.parametrize("action_mode", ["move", "strategy"])
def test_the_env_passes_pettingzoos_tests_on_two_bases(two_bases, action_mode):
    from pettingzoo.test import parallel_api_test, parallel_seed_test

    options = dict(map_name=two_bases, n_agents=3, action_mode=action_mode, max_cycles=80,
                   charge_at="nearest")  # fmt: skip
    parallel_api_test(ccpp_env.parallel_env(**options), num_cycles=80)
    parallel_seed_test(lambda: ccpp_env.parallel_env(**options))
    env = ccpp_env.parallel_env(**options, render_mode="ansi")
    env.reset(seed=0)
    header, *grid = env.render().splitlines()
    assert header.endswith("at base 3/3")  # robots on either base count as at base
    assert grid[1][1] == "2" and grid[3][7] == "1"  # two robots on base 0, one on base 1


# ------------------------------------------------------------ robots that fail and join
EVENTS = dict(failure_schedule=((0, 300), (1, 500, 400)), join_schedule=((2, 700),),
              failure_rate=1e-3, repair_time=150)  # fmt: skip


@pytest.mark.parametrize(("strategy", "regime"), CONTROLLERS)
def test_a_failed_robot_never_moves_and_a_joining_robot_starts_at_home(walled_map, strategy,
                                                                        regime):  # fmt: skip
    from ccpp_env.planning.presence import Presence

    config = ModelConfig(strategy=strategy, regime=regime, n_agents=4, b_max=90.0, **EVENTS,
                         **SMALL)  # fmt: skip
    sim = Simulation(walled_map, config, seed=2, capacity=1000)
    graph = sim.static.graph
    agents = sim.episode.world.agents
    assert agents["status"].tolist() == [0, 0, Presence.ABSENT, 0]
    before = agents.copy()
    failures = 0
    for t in range(1, 3001):
        sim.run(1)
        agents = sim.episode.world.agents
        down = agents["status"] != Presence.ACTIVE
        failures += int(((agents["status"] == Presence.FAILED) & ~(before["status"] != 0)).sum())
        for name in ("position", "battery"):  # a robot down this tick did nothing
            np.testing.assert_array_equal(agents[name][down], before[name][down])
        assert (agents["energy"][down] == 0).all() and (agents["vacuumed"][down] == 0).all()
        if t >= 300:  # failed for good at 300, whatever happened before
            assert agents[0]["status"] == Presence.FAILED
        assert (agents[2]["status"] == Presence.ABSENT) == (t < 700)
        if t == 700:  # joined at its home, full, at the start of the tick; then played it
            assert distance(graph, agents[2]["position"], agents[2]["home"]) <= 1
            assert agents[2]["battery"] >= 90.0 - 3.0 and before[2]["battery"] == 90.0
        for robot in agents[~down]:
            assert robot["battery"] >= 3.0 * distance(graph, robot["position"], robot["home"])
        before = agents.copy()
    assert failures >= 3  # the two scheduled and at least one at random
    arrived, vacuumed, remaining = sim.episode.dirt.counters
    assert arrived == vacuumed + remaining


def test_a_join_schedule_alone_lets_its_robots_join(walled_map):
    # was never: without a failure Events.any was False, so update_presence never ran
    from ccpp_env.planning.presence import Presence

    config = ModelConfig(n_agents=2, join_schedule=((1, 50),), **SMALL)
    sim = Simulation(walled_map, config, seed=0, capacity=100)
    assert sim.static.events.any
    agents = sim.episode.world.agents
    sim.run(49)
    assert agents["status"].tolist() == [Presence.ACTIVE, Presence.ABSENT]
    sim.run(1)
    assert agents["status"].tolist() == [Presence.ACTIVE, Presence.ACTIVE]
    assert agents[1]["resume_at"] == 0
    env = ccpp_env.parallel_env(map_name=walled_map, n_agents=2, join_schedule=((1, 50),))
    env.reset(seed=0)
    while len(env.agents) == 1:
        env.step({})
    assert env.tick == 50 and env.agents == ["robot_0", "robot_1"]


def test_a_robot_failed_for_good_stays_failed_and_out_of_agents(walled_map):
    # was back at tick 25: a later scheduled failure with a repair replaced its FOREVER, and
    # the env put the terminated robot_0 back into agents, against PettingZoo's rules
    from pettingzoo.test import parallel_api_test

    from ccpp_env.planning.presence import FOREVER, Presence

    schedule = ((0, 10), (0, 20, 5))
    sim = Simulation(walled_map, ModelConfig(n_agents=2, failure_schedule=schedule, **SMALL),
                     seed=0, capacity=100)  # fmt: skip
    sim.run(40)
    agents = sim.episode.world.agents
    assert (agents[0]["status"], agents[0]["resume_at"]) == (Presence.FAILED, FOREVER)
    options = dict(map_name=walled_map, n_agents=2, max_cycles=40, failure_schedule=schedule)
    parallel_api_test(ccpp_env.parallel_env(**options), num_cycles=40)
    env = ccpp_env.parallel_env(**options)
    env.reset(seed=0)
    seen = []
    while env.agents:
        env.step({})
        seen.append((env.tick, env.agents))
    assert seen[8:10] == [(9, ["robot_0", "robot_1"]), (10, ["robot_1"])]
    assert all(agents == ["robot_1"] for tick, agents in seen[9:-1])


LATE = ((0, 50), (1, 80))  # every robot of two joins after tick 0
NO_ROBOT = ("is not valid for the env: no robot would be in the episode when it starts "
            "({when}), and PettingZoo ends an episode whose agents is empty; at least one "
            "robot must be present then: {fix}")  # fmt: skip


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (dict(join_schedule=LATE), "join_schedule=((0, 50), (1, 80)) " + NO_ROBOT.format(
            when="tick 0", fix="leave a robot out of join_schedule")),
        (dict(join_schedule=LATE, action_mode="strategy"),
         "join_schedule=((0, 50), (1, 80)) " + NO_ROBOT.format(
             when="tick 1, its first decisions",
             fix="leave a robot out of join_schedule or let one join by tick 1")),
        (dict(join_schedule=LATE, start="warm", warm_ticks=40),
         "join_schedule=((0, 50), (1, 80)) " + NO_ROBOT.format(
             when="tick 40", fix="leave a robot out of join_schedule or let one join by tick 40")),
        (dict(join_schedule=((1, 50),), failure_schedule=((0, 20),), start="warm",
              warm_ticks=40),
         "join_schedule=((1, 50),) with failure_schedule=((0, 20),) " + NO_ROBOT.format(
             when="tick 40", fix="leave a robot out of join_schedule or let one join by tick "
                                 "40, and keep it from failing for good by then")),
    ],
)  # fmt: skip
def test_the_env_refuses_a_schedule_with_no_robot_at_the_start(walled_map, options, message):
    # was an episode whose agents was empty after reset: over, by PettingZoo's rules, before
    # anyone joined
    with pytest.raises(ValueError) as error:
        ccpp_env.parallel_env(map_name=walled_map, n_agents=2, **options)
    assert str(error.value) == message
    schedules = {k: v for k, v in options.items() if k.endswith("_schedule")}
    result = ccpp_env.run_trial(walled_map, "pgs", "usual", 100, seed=0, n_agents=2, **schedules)
    assert result.ticks == 100  # run_trial plays it: no robot on the floor until one joins


@pytest.mark.parametrize(
    "options",
    [
        dict(join_schedule=((0, 1), (1, 1)), action_mode="strategy", max_ticks=300),
        dict(join_schedule=LATE, start="warm", warm_ticks=50, max_cycles=60),
        dict(join_schedule=((1, 30),), failure_schedule=((0, 20, 30),), start="warm",
             warm_ticks=40, max_cycles=60),  # robot_0 under repair at the start: in agents
    ],
)  # fmt: skip
def test_a_schedule_with_a_robot_at_the_start_passes_pettingzoos_tests(walled_map, options):
    from pettingzoo.test import parallel_api_test

    parallel_api_test(ccpp_env.parallel_env(map_name=walled_map, n_agents=2, **options),
                      num_cycles=100)  # fmt: skip
    env = ccpp_env.parallel_env(map_name=walled_map, n_agents=2, **options)
    env.reset(seed=0)
    assert env.agents[0] == "robot_0"  # present at the start: the episode is open


def test_the_papers_agents_carry_on_with_the_smaller_fleet():
    whole = ccpp_env.run_trial("d", "amtds-esc", "usual", 60_000, seed=4, n_agents=8)
    smaller = ccpp_env.run_trial("d", "amtds-esc", "usual", 60_000, seed=4, n_agents=8,
                                 failure_schedule=tuple((i, 20_000) for i in range(4)))  # fmt: skip
    late = slice(400, 600)  # windows after the failures: four robots clean for eight
    assert smaller.D[late].mean() > 1.3 * whole.D[late].mean()
    assert smaller.C[late].mean() < 0.7 * whole.C[late].mean()
    assert smaller.D[late].mean() < 3 * smaller.d_req  # still patrolled, not abandoned
    same = ccpp_env.run_trial("d", "amtds-esc", "usual", 60_000, seed=4, n_agents=8,
                              failure_rate=0.0, repair_time=10)  # fmt: skip
    np.testing.assert_array_equal(same.D, whole.D)  # no events: no draws, the paper's run


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (dict(failure_schedule=((3, 10),)), r"failure_schedule\[0\] robot=3 is not valid"),
        (dict(failure_schedule=((0, 0),)), r"failure_schedule\[0\] tick=0 is not valid"),
        (dict(failure_schedule=((0, 5, 0),)), r"failure_schedule\[0\] ticks=0 is not valid"),
        (dict(failure_schedule=((0,),)), r"failure_schedule\[0\]=\(0,\) is not valid"),
        (dict(failure_schedule=5), r"failure_schedule=5 is not valid"),
        (dict(join_schedule=((1, 5), (1, 9))), "a robot joins once"),
        (dict(failure_rate=1.0), r"failure_rate=1.0 is not valid; it must be < 1"),
        (dict(repair_time=0), r"repair_time=0 is not valid"),
    ],
)  # fmt: skip
def test_bad_failure_options_name_the_field(options, message):
    with pytest.raises(ValueError, match=message):
        ModelConfig(n_agents=3, **options)


def test_tours_refuses_failures(walled_map):
    with pytest.raises(ValueError, match="strategy='tours' is not valid with failures"):
        ccpp_env.run_trial(walled_map, "tours", "usual", 100, seed=0, n_agents=3,
                           failure_schedule=((0, 5),))  # fmt: skip


@pytest.mark.parametrize("action_mode", ["move", "strategy"])
def test_the_agents_list_shrinks_and_grows_and_passes_pettingzoos_tests(walled_map,
                                                                        action_mode):  # fmt: skip
    from pettingzoo.test import parallel_api_test, parallel_seed_test

    options = dict(map_name=walled_map, n_agents=4, action_mode=action_mode, max_cycles=400,
                   failure_schedule=((0, 40), (1, 60, 30)), join_schedule=((3, 90),))  # fmt: skip
    parallel_api_test(ccpp_env.parallel_env(**options), num_cycles=400)
    parallel_seed_test(lambda: ccpp_env.parallel_env(**options))
    env = ccpp_env.parallel_env(**options)
    env.reset(seed=0)
    assert env.agents == ["robot_0", "robot_1", "robot_2"]  # robot_3 joins later
    seen = {}
    while env.agents:
        before = list(env.agents)
        _, _, terminations, _, infos = env.step(dict.fromkeys(env.agents, 0))
        for agent, done in terminations.items():
            if done:
                seen.setdefault("terminated", (agent, env.tick, agent in env.agents))
        if "robot_3" in env.agents and "robot_3" not in before:
            seen["joined"] = env.tick
        if infos.get("robot_1", {}).get("in_repair"):
            seen.setdefault("repair", infos["robot_1"]["action_mask"].tolist())
    assert seen["terminated"][0] == "robot_0" and 39 <= seen["terminated"][1] <= 40
    assert not seen["terminated"][2]  # it left agents
    assert 89 <= seen["joined"] <= 90
    assert seen["repair"] == [1] + [0] * (env.n_actions - 1)  # only the no-op while down


def test_the_python_block_of_docs_scenarios_runs_as_written(capsys):
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "scenarios.md").read_text()
    (block,) = [part.split("```", 1)[0] for part in text.split("```python\n")[1:]]
    exec(compile(block, "docs/scenarios.md", "exec"), {})
    assert capsys.readouterr().out.strip() == "11.25"
