"""The ``ccpp`` command line: ``ccpp run`` against ``run_trial``, options, errors."""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import json
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

import ccpp_env
from ccpp_env.cli import command as cli
from ccpp_env.config import MODEL_OPTIONS, ModelConfig
from ccpp_env.controllers import registry
from ccpp_env.sweep import ResultStore
from ccpp_env.sweep.report import summarize

#: These tests start processes that load the compiled core.
pytestmark = pytest.mark.usefixtures("compiled_core")

TINY_MAP = "#####\n#.B.#\n#r.g#\n#####\n"


@pytest.fixture
def map_file(tmp_path):
    path = tmp_path / "tiny.txt"
    path.write_text(TINY_MAP, encoding="utf-8")
    return path


def run_json(capsys, *argv):
    assert cli.main(["run", "--no-progress", "--json", *argv]) == 0
    return json.loads(capsys.readouterr().out)


def run_parser():
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices["run"]


def field_docstrings():
    """Field -> docstring, read independently of the CLI from the source of ModelConfig and
    of every controller's options."""
    owners = [ModelConfig, *registry.OPTION_CLASSES]
    docs = {}
    for owner in owners:
        body = ast.parse(inspect.getsource(owner)).body[0].body
        docs.update({
            a.target.id: b.value.value
            for a, b in zip(body, body[1:], strict=False)
            if isinstance(a, ast.AnnAssign) and isinstance(b, ast.Expr)
        })  # fmt: skip
    return docs


def test_run_prints_the_summary(capsys):
    assert cli.main(["run", "--ticks", "500", "--no-progress", "--agents", "4"]) == 0
    out = capsys.readouterr().out
    assert "map b  strategy amtds-esc  regime usual  agents 4  ticks 500" in out
    assert "D mean" in out and "C mean" in out


def test_json_matches_run_trial_exactly(capsys):
    data = run_json(capsys, "--ticks", "500", "--seed", "3", "--strategy", "pgs", "--agents", "5")
    result = ccpp_env.run_trial("b", "pgs", "usual", 500, 3, 5, warmup=50)  # a tenth
    assert data["warmup"] == 50 and data["D_mean"] == result.D_mean
    assert data["C_mean"] == result.C_mean and data["met_share"] == result.met_share
    assert data["saving"] == result.saving and data["c_reference"] == 5 * 3 / 4
    assert data["dirt_arrived"] == result.dirt_arrived
    assert data["selections"] == dict(result.selections)
    assert data["config"] == json.loads(json.dumps(result.config.as_options()))
    assert (data["map"], data["ticks"], data["seed"], data["d_req"]) == ("b", 500, 3, 600.0)


def test_map_file_is_passed_as_map_str(capsys, map_file):
    data = run_json(capsys, "--map-file", str(map_file), "--ticks", "500", "--agents", "2")
    result = ccpp_env.run_trial(map_str=TINY_MAP, ticks=500, n_agents=2)
    assert data["D_mean"] == result.D_mean and data["dirt_arrived"] == result.dirt_arrived
    assert data["map"] == "custom" and data["d_req"] is None


def test_model_options_reach_the_config(capsys, map_file):
    argv = ["--map-file", str(map_file), "--ticks", "500", "--agents", "2", "--regime", "return"]
    argv += ["--d-req", "0.5", "--return-mode", "dock", "--rs-include-self", "--max-rest", "none"]
    data = run_json(capsys, *argv, "--option", "n_g=3", "--option", "k-return=0.5")
    config = data["config"]
    assert (config["regime"], config["d_req"], config["return_mode"]) == ("return", 0.5, "dock")
    assert config["rs_include_self"] is True and config["max_rest"] is None
    assert config["n_g"] == 3 and config["k_return"] == 0.5
    options = {"d_req": 0.5, "return_mode": "dock", "rs_include_self": True, "n_g": 3}
    result = ccpp_env.run_trial(
        map_str=TINY_MAP,
        regime="return",
        ticks=500,
        n_agents=2,
        k_return=0.5,
        warmup=50,
        **options,
    )
    assert data["D_mean"] == result.D_mean


def test_map_options_reach_the_layout(capsys):
    data = run_json(capsys, "--map", "a", "--map-option", "share=0.5", "--ticks", "300")
    result = ccpp_env.run_trial("a", ticks=300, map_options={"share": 0.5}, warmup=30)
    assert data["D_mean"] == result.D_mean


def test_every_model_field_has_an_option_with_its_docstring_and_default(capsys):
    actions = {a.dest: a for a in run_parser()._actions}
    docs = field_docstrings()
    owners = [ModelConfig, *registry.OPTION_CLASSES]
    fields = [f for owner in owners for f in dataclasses.fields(owner)]
    fields = [f for f in fields if f.name != "controller_options"]  # given by their names
    assert {f.name for f in fields} == set(MODEL_OPTIONS) and "tours_margin" in MODEL_OPTIONS
    for field in fields:
        action = actions[field.name]
        flag = "--" + field.name.replace("_", "-")
        assert flag in action.option_strings
        doc = " ".join(docs[field.name].replace("``", "").split())
        assert doc in " ".join(action.help.split()), field.name
        shown = "none" if field.default is None else str(field.default).lower()
        assert f"(default: {shown})" in action.help.lower(), field.name
    assert "--agents" in actions["n_agents"].option_strings
    assert "{" + ",".join(registry.STRATEGIES) + "}" == actions["strategy"].metavar  # every one
    assert "--no-update-on-forced" in actions["update_on_forced"].option_strings
    assert cli.main(["run", "--help"]) == 0
    out = capsys.readouterr().out
    assert all(f"--{f.name.replace('_', '-')}" in out for f in fields)


def test_options_are_typed_from_the_fields():
    args = run_parser().parse_args(
        ["--n-g", "7", "--epsilon", "0.5", "--d-req", "none", "--no-rs-include-self"]
    )
    assert args.option == []
    options = cli.model_options(args)
    assert options == {"n_g": 7, "epsilon": 0.5, "d_req": None, "rs_include_self": False}
    assert type(options["n_g"]) is int and type(options["epsilon"]) is float
    args = run_parser().parse_args(["--option", "update_on_forced=yes", "--option", "d_req=2"])
    assert cli.model_options(args) == {"update_on_forced": True, "d_req": 2.0}


@pytest.mark.parametrize(
    ("argv", "name"),
    [
        (["--map", "z"], "--map"),
        (["--strategy", "greedy"], "strategy"),
        (["--regime", "sleep"], "regime"),
        (["--ticks", "0"], "ticks"),
        (["--ticks", "many"], "--ticks"),
        (["--seed", "-1"], "seed"),
        (["--agents", "0"], "n_agents"),
        (["--n-g", "x"], "n_g"),
        (["--epsilon", "2"], "epsilon"),
        (["--rs-include-self", "yes"], "unrecognized"),
        (["--option", "n_g=-1"], "n_g"),
        (["--option", "n_g=x"], "n_g"),
        (["--option", "bogus=1"], "bogus"),
        (["--option", "n_g"], "--option"),
        (["--option", "n_g=2", "--n-g", "3"], "n_g"),
        (["--regime", "return", "--map-file", "{map}"], "d_req"),
        (["--map-file", "{map}", "--map", "b"], "--map"),
        (["--map-file", "{missing}"], "--map-file"),
        (["--map-option", "bogus=1"], "bogus"),
    ],
)
def test_bad_input_exits_2_with_a_message_naming_the_parameter(capsys, map_file, argv, name):
    argv = [a.format(map=map_file, missing=map_file.with_name("none.txt")) for a in argv]
    assert cli.main(["run", "--ticks", "10", "--no-progress", *argv]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert "error: " in captured.err and name in captured.err
    assert "Traceback" not in captured.err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["report", "--db", "{tmp}/typo/results.sqlite", "--out", "{tmp}/out"],
            "there is no such file",
        ),
        (
            ["report", "--db", "{tmp}/garbage.sqlite", "--out", "{tmp}/out"],
            "cannot be used as an SQLite results file",
        ),
        (
            [
                "sweep",
                "--maps",
                "d",
                "--db",
                "{tmp}/garbage.sqlite",
                "--seeds",
                "1",
                "--ticks",
                "10",
            ],
            "cannot be used as an SQLite results file",
        ),
        (["sweep", "--maps", "d", "--seeds", "-1", "--db", "{tmp}/r.sqlite"], "--seeds"),
        (
            ["sweep", "--maps", "d", "--option", "n_agents=3", "--db", "{tmp}/r.sqlite"],
            "the grid sets n_agents with --agents",
        ),
        (
            ["evaluate", "--policy", "pgs", "--seeds", "5-2"],
            "the first seed must not exceed the last",
        ),
        (["evaluate", "--policy", "pgs", "--seeds=-3"], "seeds are >= 0"),
    ],
)
def test_bad_files_and_seeds_exit_2_with_a_message_and_create_nothing(capsys, tmp_path, argv,
                                                                      message):  # fmt: skip
    (tmp_path / "garbage.sqlite").write_bytes(b"not a database at all")
    argv = [a.format(tmp=tmp_path) for a in argv]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "typo").exists() and not (tmp_path / "out").exists()
    assert (tmp_path / "garbage.sqlite").read_bytes() == b"not a database at all"


def test_a_bad_map_file_exits_2(capsys, tmp_path):
    path = tmp_path / "bad.txt"
    path.write_text("#####\n#...#\n#####\n", encoding="utf-8")
    assert cli.main(["run", "--ticks", "10", "--map-file", str(path)]) == 2
    assert "ccpp: error: no base" in capsys.readouterr().err


def test_progress_bar_on_stderr_from_100000_ticks(capsys, map_file):
    base = ["run", "--map-file", str(map_file), "--agents", "1"]
    assert cli.main([*base, "--ticks", "100000"]) == 0
    assert "ccpp run" in capsys.readouterr().err
    assert cli.main([*base, "--ticks", "100000", "--no-progress"]) == 0
    assert cli.main([*base, "--ticks", "99999"]) == 0
    assert capsys.readouterr().err == ""


def test_no_command_is_a_usage_error(capsys):
    assert cli.main([]) == 2
    assert "error:" in capsys.readouterr().err


def test_module_runs_as_a_script():
    done = subprocess.run(
        [sys.executable, "-m", "ccpp_env.cli", "run", "--ticks", "300", "--no-progress"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert "map b  strategy amtds-esc" in done.stdout and "D mean" in done.stdout


def test_the_library_never_imports_the_baselines():
    import subprocess
    import sys

    code = (
        "import importlib, pkgutil, sys\n"
        "import ccpp_env\n"
        "for module in pkgutil.walk_packages(ccpp_env.__path__, 'ccpp_env.'):\n"
        "    if not module.name.endswith('.__main__'):\n"
        "        importlib.import_module(module.name)\n"
        "print(sorted(name for name in sys.modules if name.split('.')[0] == 'baselines'))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


def test_the_baselines_contribute_train_and_evaluate_through_entry_points(capsys):
    names = [add.__name__ for add in cli.contributed_commands()]
    assert names == ["add_evaluate", "add_train"]  # by entry-point name: evaluate, train
    assert cli.main(["train", "--help"]) == 0
    assert "--obs-radius" in capsys.readouterr().out


def test_diagnose_prints_a_row_per_kind_of_test(capsys):
    argv = ["diagnose", "--map", "d", "--strategy", "pgs", "--regime", "both", "--ticks",
            "3000", "--seeds", "0-1", "--agents", "4"]  # fmt: skip
    assert cli.main(argv) == 0
    out = capsys.readouterr().out
    assert "tests after a burn-in of 300 ticks" in out
    assert [line.split()[0] for line in out.splitlines()[2:]] == ["wait", "dock", "return", "all"]


def test_the_default_burn_in_follows_the_window_the_user_set(capsys, tmp_path):
    # was default_warmup(ticks) of the default 100-tick window: 100 ticks, which a trial of
    # one 1000-tick window refuses (its means need a window after the burn-in), though the
    # user gave no --warmup; the report measured no window at all (NaN)
    trial = ccpp_env.run_trial("d", "pgs", ticks=1000, n_agents=3, window=1000)
    for option in (["--window", "1000"], ["--option", "window=1000"]):
        data = run_json(capsys, "--map", "d", "--strategy", "pgs", "--ticks", "1000",
                        "--agents", "3", *option)  # fmt: skip
        assert (data["warmup"], data["D_mean"]) == (0, trial.D_mean)
    assert run_json(capsys, "--map", "d", "--ticks", "1000", "--agents", "3")["warmup"] == 100
    argv = ["diagnose", "--map", "d", "--ticks", "1000", "--agents", "3", "--window", "1000"]
    assert cli.main(argv) == 0
    assert "tests after a burn-in of 0 ticks" in capsys.readouterr().out
    db = str(tmp_path / "results.sqlite")
    argv = ["sweep", "--maps", "d", "--strategies", "pgs", "--regimes", "usual", "--seeds",
            "0", "--ticks", "1000", "--agents", "3", "--option", "window=1000", "--db", db,
            "--workers", "1", "--no-progress"]  # fmt: skip
    assert cli.main(argv) == 0
    with ResultStore(db) as store:
        (row,) = summarize(store.rows())
    assert (row["warmup"], row["D_mean"]) == (0, trial.D_mean)


def test_ctrl_c_ends_in_one_line_and_exit_code_130(capsys, monkeypatch):
    import ccpp_env.cli.command as module

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(module, "run_trial", interrupted)
    assert cli.main(["run", "--map", "d", "--ticks", "10"]) == 130
    err = capsys.readouterr().err
    assert err.strip().endswith(
        "interrupted; everything finished is kept (the same command resumes)"
    )
    assert "Traceback" not in err


def _damaged_databases(folder: Path) -> dict[str, Path]:
    """Results files damaged in the ways a disk, a copy or another program damages them."""
    from ccpp_env.sweep import expand_grid, run_sweep

    good = folder / "good.sqlite"
    run_sweep(expand_grid("d", "pgs", "usual", seeds=2, ticks=300), good, workers=1)
    data = good.read_bytes()
    paths = {name: folder / f"{name}.sqlite" for name in
             ("truncated", "garbage", "pages", "foreign")}  # fmt: skip
    paths["truncated"].write_bytes(data[:3000])  # a copy cut short
    paths["garbage"].write_bytes(b"not a database at all")
    paths["pages"].write_bytes(data[:4096] + b"\xff" * (len(data) - 4096))  # damaged pages
    with sqlite3.connect(paths["foreign"]) as connection:  # another program's trials table
        connection.execute("CREATE TABLE trials (key TEXT PRIMARY KEY, x INTEGER)")
    paths["directory"] = folder / "folder.sqlite"
    paths["directory"].mkdir()
    paths["no folder"] = folder / "missing" / "results.sqlite"
    return paths


DAMAGED = ("truncated", "garbage", "pages", "foreign", "directory", "no folder")
COMMANDS = {
    "sweep": ["sweep", "--maps", "d", "--strategies", "pgs", "--regimes", "usual", "--seeds",
              "0-2", "--ticks", "300", "--no-progress", "--db"],
    "report": ["report", "--out", "{out}", "--db"],
    "evaluate": ["evaluate", "--policy", "pgs", "--map", "d", "--ticks", "300", "--store"],
}  # fmt: skip


@pytest.mark.parametrize("damage", DAMAGED)
@pytest.mark.parametrize("command", list(COMMANDS))
def test_a_damaged_database_exits_2_with_ccpp_error(capsys, tmp_path, damage, command):
    if command == "evaluate":
        pytest.importorskip("stable_baselines3")
    path = _damaged_databases(tmp_path)[damage]
    before = path.read_bytes() if path.is_file() else None
    argv = [a.format(out=tmp_path / "out") for a in COMMANDS[command]] + [str(path)]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("ccpp: error:") and "Traceback" not in err, err
    if damage in ("garbage", "truncated", "foreign"):
        assert path.read_bytes() == before  # refused before anything was written
