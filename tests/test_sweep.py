"""Sweeps: grids, resumable SQLite storage, worker processes, interruption."""

from __future__ import annotations

import multiprocessing
import os
import re
import signal
import socket
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import ccpp_env
from ccpp_env.sweep import ResultStore, RunSpec, expand_grid, run_sweep
from ccpp_env.sweep.runner import run_spec

#: These tests start processes that load the compiled core.
pytestmark = pytest.mark.usefixtures("compiled_core")

ROOT = Path(__file__).resolve().parents[1]


def test_grid_spells_out_every_combination_once():
    specs = expand_grid("b,d", "pgs,amtds-esc", "usual,return", seeds=2, ticks=100,
                        return_modes="charge,dock")  # fmt: skip
    # 2 maps x 2 strategies x (usual + return with charge and with dock) x 2 seeds
    assert len(specs) == 24 and len({s.key for s in specs}) == 24
    assert {s.return_mode for s in specs if s.regime == "return"} == {"charge", "dock"}
    full = expand_grid("all", "all", "all", seeds=5, ticks=500_000)
    assert len(full) == 4 * 6 * 4 * 5  # all: the paper's strategies and regimes
    planner = expand_grid("d", "tours,pgs", "usual,wait", seeds=1, ticks=100)
    assert [(s.strategy, s.regime) for s in planner] == [
        ("tours", "usual"),
        ("pgs", "usual"),
        ("pgs", "wait"),
    ]
    with pytest.raises(ValueError, match="strategies='greedy'"):
        expand_grid(strategies="greedy")
    with pytest.raises(ValueError, match="epsilon=2"):
        RunSpec("b", "pgs", "usual", 0, options=(("epsilon", 2),))


def test_small_sweep_on_two_workers_stores_exactly_run_trial(tmp_path):
    db = tmp_path / "results.sqlite"
    specs = expand_grid("d", "pgs,rs", "usual,wait", seeds=2, ticks=2000)
    summary = run_sweep(specs, db, workers=2)
    assert (summary.requested, summary.already_stored, summary.ran) == (8, 0, 8)
    with ResultStore(db) as store:
        rows = {row["key"]: row for row in store.rows()}
    assert set(rows) == {s.key for s in specs}
    for spec in specs[:3]:
        expected = ccpp_env.run_trial(**spec.run_kwargs())
        np.testing.assert_array_equal(rows[spec.key]["D"], expected.D)
        np.testing.assert_array_equal(rows[spec.key]["C"], expected.C)
        assert rows[spec.key]["dirt_arrived"] == expected.dirt_arrived
    again = run_sweep(specs, db, workers=2)
    assert (again.already_stored, again.ran) == (8, 0)


def _sweep_command(
    db: Path, seeds: int, strategies: str = "r,pgs,rs", ticks: int = 20000
) -> list[str]:
    return [
        sys.executable, "-m", "ccpp_env.cli", "sweep", "--maps", "d", "--strategies",
        strategies, "--regimes", "usual", "--seeds", f"0-{seeds - 1}", "--ticks", str(ticks),
        "--workers", "2", "--db", str(db), "--no-progress",
    ]  # fmt: skip


def _count(db: Path) -> int:
    try:
        with sqlite3.connect(db, timeout=30) as connection:
            return int(connection.execute("SELECT COUNT(*) FROM trials").fetchone()[0])
    except sqlite3.OperationalError:
        return 0


def test_a_sweep_killed_mid_run_resumes_to_exactly_the_expected_rows(tmp_path):
    db = tmp_path / "results.sqlite"
    command = _sweep_command(db, seeds=20, ticks=150_000)  # 60 trials, seconds of work
    process = subprocess.Popen(command, cwd=ROOT, start_new_session=True)
    deadline = time.time() + 240
    while _count(db) < 3 and time.time() < deadline and process.poll() is None:
        time.sleep(0.05)
    os.killpg(process.pid, signal.SIGKILL)  # the sweep and its workers, at once
    process.wait()
    kept = _count(db)
    assert 3 <= kept < 60  # finished trials survived, the sweep had not ended
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert f"{kept} already in" in done.stdout
    with sqlite3.connect(db) as connection:
        keys = [key for (key,) in connection.execute("SELECT key FROM trials")]
        assert connection.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    expected = {s.key for s in expand_grid("d", "r,pgs,rs", "usual", seeds=20, ticks=150_000)}
    assert len(keys) == len(set(keys)) == 60 and set(keys) == expected


def test_two_sweeps_on_one_database_share_the_work_and_run_each_trial_once(tmp_path):
    db = tmp_path / "results.sqlite"
    runs = [
        subprocess.Popen(
            _sweep_command(db, 4, strategies, ticks=100_000),
            cwd=ROOT,
            stdout=subprocess.PIPE,
            text=True,
        )  # fmt: skip
        for strategies in ("r,pgs,rs", "rs,pgs,r")
    ]
    outputs = [run.communicate(timeout=600)[0] for run in runs]
    assert [run.returncode for run in runs] == [0, 0]
    with sqlite3.connect(db) as connection:
        keys = [key for (key,) in connection.execute("SELECT key FROM trials")]
        assert connection.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        assert connection.execute("SELECT COUNT(*) FROM claims").fetchone()[0] == 0
    assert len(keys) == len(set(keys)) == 12  # r, pgs, rs x 4 seeds
    ran = [int(re.search(r"(\d+) run now", out).group(1)) for out in outputs]
    assert sum(ran) == 12, outputs  # no trial was run by both


def test_a_trial_claimed_by_a_living_sweep_is_skipped_and_a_dead_sweeps_claim_is_taken(tmp_path):
    db = tmp_path / "results.sqlite"
    spec = expand_grid("d", "pgs", "usual", seeds=1, ticks=200)[0]
    with ResultStore(db) as first, ResultStore(db) as second:
        assert first.claim(spec.key) and first.claim(spec.key)  # a claim is the owner's
        assert not second.claim(spec.key)
        first.release_claims()
        assert second.claim(spec.key)
        second.add(spec, run_spec(spec))
        assert not first.claim(spec.key)  # stored: nobody runs it again
    other = expand_grid("d", "rs", "usual", seeds=1, ticks=200)[0]
    ended = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                           capture_output=True, text=True, check=True)  # fmt: skip
    with sqlite3.connect(db) as connection:
        row = (other.key, socket.gethostname(), int(ended.stdout), time.time())
        connection.execute("INSERT INTO claims VALUES (?, 'gone', ?, ?, ?)", row)
    summary = run_sweep([other], db, workers=1)  # the claim's process has ended: taken over
    assert (summary.ran, summary.claimed_elsewhere) == (1, 0)
    third = expand_grid("d", "r", "usual", seeds=1, ticks=200)[0]
    with ResultStore(db) as holder:
        assert holder.claim(third.key)  # a living sweep (this process) holds it
        summary = run_sweep([third], db, workers=1)
    assert (summary.ran, summary.claimed_elsewhere) == (0, 1)


def test_report_renders_figures_and_tables_from_a_small_database(tmp_path):
    pytest.importorskip("matplotlib")
    from ccpp_env.cli import main

    db = tmp_path / "results.sqlite"
    specs = expand_grid("d", "pgs,amtds-esc", "usual,return", seeds=2, ticks=3000,
                        return_modes="charge,dock")  # fmt: skip
    run_sweep(specs, db, workers=1)
    assert main(["report", "--db", str(db), "--out", str(tmp_path / "out")]) == 0
    out = tmp_path / "out"
    assert (out / "fig3_map_d.png").stat().st_size > 10_000
    with (out / "paper_fig3.csv").open() as handle:
        lines = handle.read().splitlines()
    assert lines[0] == (
        "map,strategy,regime,return_mode,seeds,ticks,warmup,D_mean,D_se,met_share,met_se,"
        "C_mean,C_se,c_reference,saving,saving_se,c_min,bound_fraction,bound_fraction_se,"
        "D_tail,C_tail"
    )
    assert len(lines) == 1 + 2 * 3  # 2 strategies x (usual, return-charge, return-dock)
    first = ccpp_env.run_trial("d", "amtds-esc", "return", 3000, seed=0, warmup=300)
    second = ccpp_env.run_trial("d", "amtds-esc", "return", 3000, seed=1, warmup=300)
    row = next(line for line in lines if line.startswith("d,amtds-esc,return,charge")).split(",")
    assert row[6] == "300"  # the burn-in: a tenth of the trial
    assert float(row[7]) == pytest.approx((first.D_mean + second.D_mean) / 2, 1e-3)
    assert float(row[9]) == pytest.approx((first.met_share + second.met_share) / 2, 1e-3)
    assert float(row[14]) == pytest.approx((first.saving + second.saving) / 2, abs=1e-3)
    bound = ccpp_env.bounds.protocol_bound("d")
    assert float(row[16]) == pytest.approx(bound.c_min, abs=1e-4)
    assert float(row[17]) == pytest.approx(float(row[14]) / bound.max_saving, abs=1e-3)
    summary = (out / "summary.md").read_text()
    assert "| d | pgs | usual | charge | 2 |" in summary
    assert summary.startswith("Means over seeds (+- standard error) after a burn-in of 300 ticks")
    from ccpp_env.sweep.report import report

    ResultStore(tmp_path / "empty.sqlite").close()  # a results file with no trials yet
    with pytest.raises(ValueError, match="holds no trials"):
        report(tmp_path / "empty.sqlite", out)
    with pytest.raises(ValueError, match="there is no such file"):
        report(tmp_path / "missing.sqlite", out)
    assert not (tmp_path / "missing.sqlite").exists()


def test_ray_backend_gives_the_numbers_of_the_local_backend(tmp_path):
    pytest.importorskip("ray")
    specs = expand_grid("d", "pgs,amtds-esc", "usual,return", seeds=2, ticks=5000)
    run_sweep(specs, tmp_path / "local.sqlite", workers=2, backend="local")
    run_sweep(specs, tmp_path / "ray.sqlite", workers=2, backend="ray")
    with (
        ResultStore(tmp_path / "local.sqlite") as local,
        ResultStore(tmp_path / "ray.sqlite") as ray,
    ):
        ours = {row["key"]: row for row in local.rows()}
        theirs = {row["key"]: row for row in ray.rows()}
    assert ours.keys() == theirs.keys() and len(ours) == 8
    for key, row in ours.items():
        np.testing.assert_array_equal(row["D"], theirs[key]["D"])
        np.testing.assert_array_equal(row["C"], theirs[key]["C"])
        assert row["energy"] == theirs[key]["energy"]


def test_sweep_command_reads_option_values_as_their_types(tmp_path, capsys):
    import json

    from ccpp_env.cli import main

    db = tmp_path / "results.sqlite"
    argv = ["sweep", "--maps", "d", "--strategies", "pgs", "--regimes", "wait", "--seeds", "1",
            "--ticks", "500", "--workers", "1", "--db", str(db), "--no-progress",
            "--option", "wait_at_start=true,false", "--option", "epsilon=0.1"]  # fmt: skip
    assert main(argv) == 0
    with ResultStore(db) as store:
        options = sorted(
            (json.loads(r["config"])["options"]["wait_at_start"], r["config"]) for r in store.rows()
        )
    assert [flag for flag, _ in options] == [False, True]
    assert all('"epsilon": 0.1' in config for _, config in options)
    assert main(["sweep", "--option", "bogus=1", "--db", str(db)]) == 2
    assert "unknown model option" in capsys.readouterr().err


def test_the_report_labels_both_as_docking_and_states_c_ref_for_the_fleet(tmp_path):
    from ccpp_env.sweep.report import summarize

    db = tmp_path / "both.sqlite"
    run_sweep(expand_grid("d", "pgs", "both", seeds=1, ticks=1000, n_agents=(5,)), db, workers=1)
    with ResultStore(db) as store:
        (row,) = summarize(store.rows())
    assert (row["regime"], row["return_mode"]) == ("both", "dock")
    assert row["c_reference"] == 5 * 3 / 4 and row["warmup"] == 100


def _watched_child(parent: int) -> None:
    from ccpp_env.sweep.runner import watch_parent

    watch_parent(parent, every=0.05)
    time.sleep(30)  # the watchdog ends it long before


def test_a_worker_ends_once_its_parent_is_gone():
    # The watchdog of the sweep's workers: a process told that its parent is another pid
    # (as after the parent was killed and the worker re-parented) ends within moments.
    context = multiprocessing.get_context("spawn")
    child = context.Process(target=_watched_child, args=(os.getpid() + 10**6,))
    started = time.monotonic()
    child.start()
    child.join(20)
    assert child.exitcode == 1 and time.monotonic() - started < 15
    # And with its real parent alive it keeps running.
    alive = context.Process(target=_watched_child, args=(os.getpid(),))
    alive.start()
    time.sleep(1.5)
    assert alive.is_alive()
    alive.terminate()
    alive.join()


def test_stored_trials_of_other_code_count_as_done_with_a_warning(tmp_path):
    db = tmp_path / "results.sqlite"
    specs = expand_grid("d", "pgs", "usual", seeds=2, ticks=200)
    run_sweep(specs, db, workers=1)
    with sqlite3.connect(db) as connection:
        connection.execute("UPDATE trials SET code_version = '0.0.1+old' WHERE seed = 0")
    with pytest.warns(UserWarning, match="1 of the trials already in .* were run by other code"):
        summary = run_sweep(specs, db, workers=1)
    assert (summary.already_stored, summary.ran) == (2, 0)


def test_sweep_seeds_are_read_as_in_every_command_a_bare_number_is_one_seed(tmp_path):
    from ccpp_env.cli import main

    base = ["sweep", "--maps", "d", "--strategies", "pgs", "--regimes", "usual", "--ticks",
            "200", "--no-progress"]  # fmt: skip
    assert main([*base, "--seeds", "2", "--db", str(tmp_path / "one.sqlite")]) == 0
    assert main([*base, "--seeds", "3-4", "--db", str(tmp_path / "range.sqlite")]) == 0
    assert main([*base, "--seeds", "7,9", "--db", str(tmp_path / "list.sqlite")]) == 0
    for name, seeds in (("one", {2}), ("range", {3, 4}), ("list", {7, 9})):
        with ResultStore(tmp_path / f"{name}.sqlite") as store:
            assert {row["seed"] for row in store.rows()} == seeds, name


def test_a_run_spec_is_one_run_as_data_and_run_is_run_trial_of_it():
    from ccpp_env.maps import MapSpec
    from ccpp_env.runs import RunSpec

    spec = RunSpec("b", "pgs", "return", 2, n_agents=3, ticks=400,
                   options=(("return_mode", "dock"), ("epsilon", 0.2)))  # fmt: skip
    assert spec.map == MapSpec("b") and spec.options == (("epsilon", 0.2), ("return_mode", "dock"))
    assert spec.return_mode == "dock" and spec.map_name == "b"
    expected = ccpp_env.run_trial("b", "pgs", "return", 400, 2, 3, return_mode="dock",
                                  epsilon=0.2, warmup=100)  # fmt: skip
    assert spec.run(warmup=100) == expected
    with pytest.raises(TypeError, match="seed is not valid here; a RunSpec holds what runs"):
        spec.run(seed=3)
    with pytest.raises(ValueError, match="map='tiny' is not valid"):
        RunSpec("tiny", "pgs", "usual", 0)  # a map's text is a MapSpec
    with pytest.raises(ValueError, match="seed=-1"):
        RunSpec("b", "pgs", "usual", -1)
