"""Named tasks: PettingZoo's checks on each, the registry, overrides, sweeps and evaluation."""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
from typing import Any

import numpy as np
import pettingzoo
import pytest
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test

import ccpp_env
from ccpp_env import tasks
from ccpp_env.bounds import protocol_bound
from ccpp_env.cli import main
from ccpp_env.cli.tasks import add_tasks
from ccpp_env.envs import EnvConfig
from ccpp_env.maps import MapSpec, parse_map
from ccpp_env.sweep import ResultStore, RunSpec, expand_grid
from ccpp_env.sweep.report import summarize
from ccpp_env.sweep.runner import run_spec
from ccpp_env.sweep.spec import expand_tasks
from ccpp_env.tasks import TINY_MAP, Task, get_task, register_task, run_task, task_names

TASKS = task_names()
#: The tasks' fingerprints (their fields and the maps they resolve to). A change here means
#: the task gives other results: register it under a new version instead (docs/tasks.md).
FINGERPRINTS = {
    "paper-a-v0": "4754922a6512ddf2",
    "paper-b-v0": "2731120511b4eb64",
    "paper-c-v0": "7aa9ea99aced3aaa",
    "paper-d-v0": "a33cc4e891775bdf",
    "tiny-v0": "a2972886d5def5bf",
    "paper-d-mixed-v0": "8422367f3a83ffb9",
    "paper-d-corners-v0": "633001a49be9e520",
    "paper-d-blocks-v0": "cfdcb02a84ddef86",
    "paper-d-failures-v0": "78194469bba3cbee",
    "paper-d-unknown-p-v0": "d42bfdd67a9b295f",
    "tiny-fleet-v0": "e4555bf901a2b3e0",
    "tiny-unknown-p-v0": "6b4da7f4001f7fa1",
}
#: tiny-v0 spelled out: what the task must stay.
TINY: dict[str, Any] = dict(map_str=TINY_MAP, n_agents=4, b_max=300.0, n_range=20, t_check=20)


@pytest.fixture
def registry(monkeypatch):
    """A copy of the registry that the test may add to (PettingZoo's keeps what it gets)."""
    monkeypatch.setattr(tasks, "_TASKS", dict(tasks._TASKS))
    return tasks._TASKS


def short(name, **kwargs):
    return ccpp_env.parallel_env(task=name, max_cycles=40, **kwargs)


@pytest.mark.parametrize("name", TASKS)
def test_every_task_passes_pettingzoo_parallel_api_test(name):
    parallel_api_test(short(name), num_cycles=40)


@pytest.mark.parametrize("name", TASKS)
def test_every_task_passes_pettingzoo_parallel_seed_test(name):
    parallel_seed_test(lambda: short(name), num_cycles=30)


@pytest.mark.parametrize("name", TASKS)
def test_every_task_passes_pettingzoo_aec_api_test(name):
    api_test(ccpp_env.env(task=name, max_cycles=10), num_cycles=10)


@pytest.mark.skipif(not hasattr(pettingzoo, "register"), reason="registries exist from 1.27")
@pytest.mark.parametrize("name", TASKS)
def test_every_task_is_in_pettingzoo_registries(name):
    task = get_task(name)
    parallel = pettingzoo.make("parallel", f"ccpp/{name}", max_cycles=3)
    aec = pettingzoo.make("aec", f"ccpp/{name}", max_cycles=3)
    assert parallel.grid_map == task.grid_map() and parallel.max_num_agents == task.n_agents
    assert aec.possible_agents == parallel.possible_agents
    per_robot = [k for k, v in task.model_options.items() if isinstance(v, tuple) and v]
    if not per_robot:  # an override of the fleet size
        assert pettingzoo.make("parallel", f"ccpp/{name}", n_agents=2).max_num_agents == 2
    else:  # values given per robot or per robot number do not fit another fleet
        with pytest.raises(ValueError, match=r"(b_max|join_schedule)\S* .*is not valid"):
            pettingzoo.make("parallel", f"ccpp/{name}", n_agents=2)


def test_the_shipped_tasks_and_their_fingerprints():
    assert TASKS[:5] == ("paper-a-v0", "paper-b-v0", "paper-c-v0", "paper-d-v0", "tiny-v0")
    assert set(TASKS) == set(FINGERPRINTS)
    assert {name: get_task(name).fingerprint() for name in TASKS} == FINGERPRINTS
    tiny = get_task("tiny-v0").grid_map()
    assert (tiny.height, tiny.width, tiny.n_nodes, tiny.d_req) == (9, 15, 79, 9.3)
    assert not tiny.floor.all() and tiny.height != tiny.width  # walled, not square
    assert [get_task(f"paper-{m}-v0").grid_map() for m in "abcd"] == [
        ccpp_env.get_map(m) for m in "abcd"
    ]


def test_the_scenario_tasks_are_their_scenarios():
    corners = get_task("paper-d-corners-v0").grid_map()
    assert corners == ccpp_env.get_map("d", bases="corners") and len(corners.bases) == 4
    mixed = ccpp_env.ModelConfig(**get_task("paper-d-mixed-v0").model_arguments())
    assert mixed.heterogeneous and mixed.c_reference == pytest.approx(11.25)
    assert not get_task("paper-d-unknown-p-v0").model_options["known_p"]
    assert get_task("paper-d-failures-v0").model_options["repair_time"] == 5000


@pytest.mark.parametrize("action_mode", ["move", "strategy"])
def test_tiny_fleet_shrinks_and_grows_within_an_episode_and_passes_pettingzoos_tests(
    action_mode,
):
    make = lambda: ccpp_env.parallel_env(task="tiny-fleet-v0", action_mode=action_mode)  # noqa: E731
    parallel_api_test(make(), num_cycles=1000)
    parallel_seed_test(make, num_cycles=400)
    env = make()
    env.reset(seed=1)
    assert env.agents == ["robot_0", "robot_1", "robot_2", "robot_3"]  # robot_4 joins later
    sizes, repaired = [], False
    while env.agents:
        *_, infos = env.step({a: 0 for a in env.agents})
        sizes.append(len(env.agents))
        repaired = repaired or infos.get("robot_1", {}).get("in_repair", False)
    assert sizes[-1] == 0 and repaired  # the episode ends with every robot truncated
    assert 3 in sizes and 4 in sizes[sizes.index(3) :]  # robot_0 left, then robot_4 joined


def test_get_task_errors_name_task_and_what_exists():
    with pytest.raises(ValueError, match=r"task='nope-v0' is not valid; known tasks: paper-a-v0"):
        get_task("nope-v0")
    with pytest.raises(ValueError, match=r"task='tiny-v7' .* tiny has tiny-v0"):
        get_task("tiny-v7")
    with pytest.raises(ValueError, match=r"task='tiny' .* has no version: tiny has tiny-v0"):
        get_task("tiny")
    with pytest.raises(ValueError, match=r"did you mean 'tiny-v0'"):
        get_task("tiyn-v0")
    with pytest.raises(ValueError, match="task=3 is not valid"):
        get_task(3)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="task='nope-v0'"):
        ccpp_env.parallel_env(task="nope-v0")


@pytest.mark.parametrize(
    ("fields", "error", "match"),
    [
        ({}, TypeError, "map"),
        (dict(map=None), TypeError, "map=None is not valid; give a MapSpec"),
        (dict(map="z"), ValueError, "map='z' is not valid; choose one of a, b, c, d"),
        (dict(name="x-v1", map="b"), ValueError, "give the version as version="),
        (dict(name="9x", map="b"), ValueError, "name='9x'"),
        (dict(version=-1, map="b"), ValueError, "version=-1"),
        (dict(map="b", model_options={"regime": "both"}), ValueError, "regime"),
        (dict(map="b", model_options={"bogus": 1}), TypeError, "bogus"),
        (dict(map="b", model_options={"epsilon": 2}), ValueError, "epsilon=2"),
        (dict(map="b", env_options={"reward": "gold"}), ValueError, "reward='gold'"),
        (dict(map="b", env_options={"colour": 1}), TypeError, "colour"),
        (dict(map=MapSpec(text="####\n#B.#\n####")), ValueError, "no D_req"),
    ],
)
def test_a_bad_task_is_refused_naming_the_field(fields, error, match):
    with pytest.raises(error, match=match):
        Task(**{"name": "x", "version": 0, "description": "d", **fields})


def test_a_task_is_frozen_hashable_and_its_options_read_only():
    task = get_task("tiny-v0")
    with pytest.raises(dataclasses.FrozenInstanceError):
        task.n_agents = 3  # type: ignore[misc]
    with pytest.raises(TypeError):
        task.model_options["b_max"] = 1.0  # type: ignore[index]
    assert hash(task) == hash(Task(**{f.name: getattr(task, f.name)
                                      for f in dataclasses.fields(task)}))  # fmt: skip


def test_register_task_adds_an_env_and_refuses_a_second_definition(registry):
    walled = MapSpec(text="####\n#Bx#\n####", legend=(("x", 0.1),))
    task = register_task(Task("walled", 0, "a test", walled, n_agents=2, d_req=1.0))
    assert "walled-v0" in task_names() and get_task("walled-v0") is task
    env = ccpp_env.parallel_env(task="walled-v0", max_cycles=5)
    assert env.d_req == 1.0 and env.possible_agents == ["robot_0", "robot_1"]
    if hasattr(pettingzoo, "register"):
        assert pettingzoo.make("parallel", "ccpp/walled-v0").max_num_agents == 2
    with pytest.raises(ValueError, match=r"task='walled-v0' is registered already.*walled-v1"):
        register_task(dataclasses.replace(task, n_agents=3))
    register_task(dataclasses.replace(task, version=1, n_agents=3))
    with pytest.raises(ValueError, match="walled has walled-v0, walled-v1"):
        get_task("walled-v2")


def test_overrides_win_and_a_map_beside_a_task_is_an_error():
    env = short("tiny-v0", n_agents=2, b_max=150.0, reward="dirt")
    assert env.max_num_agents == 2 and env.config.b_max == 150.0
    assert env.config.n_range == 20 and env.env_config.reward == "dirt"
    assert env.env_config.max_cycles == 40
    plain = ccpp_env.parallel_env(task="tiny-v0")
    assert plain.env_config.max_cycles == 1000 and plain.env_config.reward == "paper"
    config = ccpp_env.parallel_env(task="tiny-v0", env_config=EnvConfig(obs_radius=2))
    assert config.env_config == EnvConfig(obs_radius=2)  # env_config: every env field
    assert config.env_config.max_cycles == 10_000  # not the task's 1000
    maps: list[tuple[str, Any]] = [
        ("map_name", "b"),
        ("map_str", TINY_MAP),
        ("legend", {"x": 0.1}),
        ("map_options", {"share": 0.5}),
    ]
    for name, value in maps:
        with pytest.raises(ValueError, match=rf"task='tiny-v0' and {name}=.* both given"):
            ccpp_env.parallel_env(task="tiny-v0", **{name: value})
        with pytest.raises(ValueError, match=rf"task='tiny-v0' and {name}="):
            run_task("tiny-v0", ticks=100, **{name: value})
    raw = ccpp_env.raw_env(task="tiny-v0", n_agents=3)
    assert raw.possible_agents == ["robot_0", "robot_1", "robot_2"]


def rollout(env, seed, steps):
    rng = np.random.default_rng(seed)
    observations, _ = env.reset(seed=seed)
    history = []
    for _ in range(steps):
        actions = {a: int(rng.choice(np.flatnonzero(o["action_mask"])))
                   for a, o in observations.items()}  # fmt: skip
        observations, rewards, _, _, infos = env.step(actions)
        history.append((rewards, infos["robot_0"]["D"], infos["robot_0"]["dirt"]))
    return history, env.state()


def test_a_task_env_is_the_env_of_its_arguments():
    ours = rollout(ccpp_env.parallel_env(task="tiny-v0"), 4, 300)
    spelled = ccpp_env.parallel_env(**TINY, max_cycles=1000)
    theirs = rollout(spelled, 4, 300)
    assert ours[0] == theirs[0] and np.array_equal(ours[1], theirs[1])


@pytest.mark.parametrize("regime", ["usual", "both"])
def test_run_task_is_run_trial_with_the_tasks_arguments_bit_for_bit(regime):
    ours = run_task("tiny-v0", "amtds-esc", regime, 6000, 3, warmup=600)
    assert ours == ccpp_env.run_trial(strategy="amtds-esc", regime=regime, ticks=6000, seed=3,
                                      warmup=600, **TINY)  # fmt: skip
    assert ours.d_req == 9.3 and ours.map_name == "tiny"
    paper = run_task("paper-d-v0", "pgs", regime, 2000, 1, n_agents=5)
    assert paper == ccpp_env.run_trial("d", "pgs", regime, 2000, 1, 5)


def test_task_trials_key_on_their_whole_configuration():
    paper = expand_tasks("paper-d-v0", "pgs,amtds-esc", "usual,return", 2, ticks=500,
                         return_modes="charge,dock")  # fmt: skip
    grid = expand_grid("d", "pgs,amtds-esc", "usual,return", 2, ticks=500,
                       return_modes="charge,dock")  # fmt: skip
    assert [s.key for s in paper] == [s.key for s in grid]
    old = {"map_name": "d", "strategy": "pgs", "regime": "usual", "seed": 0, "n_agents": 20,
           "ticks": 500, "options": {}}  # the keys of sweeps stored before tasks  # fmt: skip
    text = json.dumps(old, sort_keys=True, separators=(",", ":"))
    assert paper[0].key == hashlib.sha256(text.encode()).hexdigest()[:32]
    (tiny,) = expand_tasks("tiny-v0", "pgs", "usual", [0], ticks=500)
    assert tiny.map == MapSpec("tiny", TINY_MAP) and dict(tiny.options) == {
        "b_max": 300.0, "n_range": 20, "t_check": 20}  # fmt: skip
    other_map = dataclasses.replace(
        tiny, map=MapSpec(text=TINY_MAP.replace("d_req: 9.3", "d_req: 9.4"))
    )
    assert len({tiny.key, other_map.key, dataclasses.replace(tiny, n_agents=3).key}) == 3
    (more,) = expand_tasks("tiny-v0", "pgs", "usual", [0], [6], 500, options={"b_max": [90.0]})
    assert (more.n_agents, dict(more.options)["b_max"]) == (6, 90.0)  # the grid wins


def test_sweep_task_stores_exactly_run_task_and_refuses_maps_beside_it(tmp_path, capsys):
    db = str(tmp_path / "results.sqlite")
    argv = ["sweep", "--task", "tiny-v0,paper-d-v0", "--strategies", "pgs", "--regimes",
            "usual,both", "--seeds", "0", "--ticks", "1000", "--db", db, "--workers", "1",
            "--no-progress"]  # fmt: skip
    assert main(argv) == 0
    assert "4 trials of 1000 ticks (tasks tiny-v0,paper-d-v0" in capsys.readouterr().out
    with ResultStore(db) as store:
        rows = {(row["map"], row["regime"], row["n_agents"]): row for row in store.rows()}
    assert set(rows) == {("tiny", "usual", 4), ("tiny", "both", 4), ("d", "usual", 20),
                         ("d", "both", 20)}  # fmt: skip
    expected = run_task("tiny-v0", "pgs", "both", 1000, 0)
    np.testing.assert_array_equal(rows["tiny", "both", 4]["D"], expected.D)
    assert json.loads(rows["tiny", "both", 4]["config"])["map_str"] == TINY_MAP
    assert main(argv) == 0 and "4 already in" in capsys.readouterr().out
    assert main(["sweep", "--task", "tiny-v0", "--maps", "d", "--db", db]) == 2
    assert "give --task or --maps, not both" in capsys.readouterr().err
    assert main(["sweep", "--task", "nope-v0", "--db", db]) == 2
    assert "task='nope-v0' is not valid" in capsys.readouterr().err


def test_report_reads_a_paper_task_sweep(tmp_path):
    pytest.importorskip("matplotlib")
    db = str(tmp_path / "results.sqlite")
    assert main(["sweep", "--task", "paper-d-v0", "--strategies", "pgs", "--regimes", "usual",
                 "--seeds", "0-1", "--ticks", "1000", "--db", db, "--workers", "1",
                 "--no-progress"]) == 0  # fmt: skip
    assert main(["report", "--db", db, "--out", str(tmp_path / "out")]) == 0
    assert "| d | pgs | usual | charge | 2 |" in (tmp_path / "out" / "summary.md").read_text()


def test_report_reads_a_sweep_of_a_task_with_its_own_map(tmp_path):
    # was an error: the report took every map's energy bound by name, and 'tiny' is none
    pytest.importorskip("matplotlib")
    db = str(tmp_path / "results.sqlite")
    assert main(["sweep", "--task", "tiny-v0", "--strategies", "pgs", "--regimes", "usual",
                 "--seeds", "0", "--ticks", "1000", "--db", db, "--workers", "1",
                 "--no-progress"]) == 0  # fmt: skip
    assert main(["report", "--db", db, "--out", str(tmp_path / "out")]) == 0
    with ResultStore(db) as store:
        (row,) = summarize(store.rows())
    assert (row["map"], row["n_agents"], row["d_req"]) == ("tiny", 4, 9.3)
    assert row["c_min"] == protocol_bound(parse_map(TINY_MAP), 9.3, 4).c_min  # the task's map
    line = "| b_max=300.0, n_range=20, t_check=20 | tiny | pgs | usual | charge | 1 |"
    assert line in (tmp_path / "out" / "options.md").read_text()  # the task's own options


def test_report_bounds_the_map_each_trial_played_and_keeps_two_maps_of_one_name_apart(tmp_path):
    # was the bound of the packaged map a for both, and one row of the two trials
    specs = [RunSpec(MapSpec("a", options=(("half_size", 10), ("share", share))), "pgs",
                       "usual", 0, n_agents=4, ticks=500) for share in (0.3, 0.6)]  # fmt: skip
    with ResultStore(tmp_path / "variants.sqlite") as store:
        for spec in specs:
            store.add(spec, run_spec(spec))
        table = summarize(store.rows())
    bounds = [protocol_bound(ccpp_env.get_map("a", half_size=10, share=share), 45.0, 4).c_min
              for share in (0.3, 0.6)]  # fmt: skip
    assert [(row["map"], row["seeds"], row["c_min"]) for row in table] == [
        ("a", 1, bounds[0]), ("a", 1, bounds[1])
    ]  # fmt: skip
    assert len(set(bounds)) == 2 and protocol_bound("a", 45.0, 4).c_min not in bounds


def test_evaluate_task_scores_the_task_and_refuses_a_map_beside_it(capsys):
    from baselines.evaluation import EvalSpec, evaluate

    spec = EvalSpec("pgs", task="tiny-v0", seed=1, ticks=1500, warmup=100)
    assert (spec.map, spec.n_agents) == ("tiny-v0", 4)
    score = evaluate(spec)
    trial = run_task("tiny-v0", "pgs", "usual", 1500, 1)
    assert spec.run_spec() == get_task("tiny-v0").run_spec("pgs", "usual", 1500, 1)
    assert spec.run_spec().run() == trial
    np.testing.assert_array_equal(score["D"], trial.D)  # the scripted agents repeat run_trial
    assert score["map"] == "tiny-v0" and score["d_req"] == 9.3
    assert "task" not in EvalSpec("pgs", map="d").identity()  # the keys of older scores
    assert spec.identity()["task_definition"] == get_task("tiny-v0").as_dict()
    with pytest.raises(ValueError, match="task='tiny-v0' and map='d' were both given"):
        EvalSpec("pgs", task="tiny-v0", map="d")
    argv = ["evaluate", "--policy", "pgs", "--task", "tiny-v0,paper-d-v0", "--ticks", "1000"]
    assert main([*argv, "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [row["map"] for row in rows] == ["paper-d-v0", "tiny-v0"]
    assert rows[1]["c_min"] is not None or rows[1]["d_req"] == 9.3
    assert main([*argv, "--map", "d"]) == 2
    assert "give --task or --map, not both" in capsys.readouterr().err


def test_ccpp_tasks_lists_the_registry(capsys):
    parser = argparse.ArgumentParser()
    add_tasks(parser.add_subparsers())
    args = parser.parse_args(["tasks"])
    assert args.handler(args) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[:4] == ["task", "map", "robots", "d_req"]
    assert [line.split()[0] for line in lines[1:]] == list(TASKS)
    tiny = lines[1 + TASKS.index("tiny-v0")]
    assert tiny.split()[:4] == ["tiny-v0", "tiny", "4", "9.3"]
    args = parser.parse_args(["tasks", "--json"])
    assert args.handler(args) == 0
    listed = json.loads(capsys.readouterr().out)
    assert [f"{t['name']}-v{t['version']}" for t in listed] == list(TASKS)


def test_a_task_feeds_the_vector_env():
    from ccpp_env.vector import make_vec_env

    venv = make_vec_env(2, **get_task("tiny-v0").env_kwargs(max_cycles=5))
    assert venv.num_envs == 2 * 4
    venv.close()


def test_the_tasks_document_examples_run(registry):
    import re
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "docs" / "tasks.md"
    blocks = re.findall(r"```python\n(.*?)```", path.read_text(encoding="utf-8"), re.S)
    assert len(blocks) == 2
    for block in blocks:  # shorter trials than the document's
        short_block = block.replace("100_000", "5_000").replace("10_000", "500")
        exec(compile(short_block, str(path), "exec"), {})
    assert get_task("paper-b-mixed-v0").model_options["b_max"][-1] == 1350.0


def test_ccpp_tasks_lists_every_task(capsys):
    from ccpp_env.cli import main
    from ccpp_env.tasks import task_names

    assert main(["tasks"]) == 0
    listed = [line.split()[0] for line in capsys.readouterr().out.splitlines()[1:]]
    assert listed == list(task_names())
