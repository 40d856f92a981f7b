"""Examples and the demo run as scripts with tiny budgets (CleanRL style)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import ccpp_env

#: These tests start processes that load the compiled core.
pytestmark = pytest.mark.usefixtures("compiled_core")

ROOT = Path(__file__).resolve().parents[1]


def run(*args: str) -> str:
    done = subprocess.run(
        [sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_demo_prints_a_d_c_row_per_strategy_and_regime():
    out = run("-m", "baselines.benchmark", "--ticks", "3000", "--warmup", "0", "--seeds", "1")
    rows = [line.split() for line in out.splitlines() if line.split()[:1] and line.split()[0]
            in {"r", "pgs", "rs", "bnps", "amtds-esc"}]  # fmt: skip
    assert [(r[0], r[1]) for r in rows] == [
        (s, g) for s in ("r", "pgs", "rs", "bnps", "amtds-esc") for g in ("usual", "return")
    ]
    # strategy, regime, D, D's se (nan: one seed), D/D_req, met share, C, C's se, saving
    assert all(float(r[2]) > 0 and 0 <= float(r[5]) <= 1 and float(r[6]) > 0 for r in rows)
    assert "burn-in of 0 ticks" in out


def test_own_map_example_runs_every_regime():
    out = run("examples/own_map.py", "--ticks", "1000")
    assert "49 nodes" in out
    assert [line.split()[0] for line in out.splitlines()[1:]] == list(ccpp_env.REGIMES)


def test_run_trial_takes_a_grid_map_or_an_ascii_map_with_its_legend():
    text = "#####\n#kBh#\n#####"
    grid = ccpp_env.parse_map(text, legend={"k": 0.3, "h": 0.1})
    by_map = ccpp_env.run_trial(grid, "pgs", ticks=500, seed=1, n_agents=2)
    by_text = ccpp_env.run_trial(
        None, "pgs", ticks=500, seed=1, n_agents=2, map_str=text, legend={"k": 0.3, "h": 0.1}
    )
    assert by_map == by_text and by_map.dirt_arrived > 0
    with pytest.raises(ValueError, match="legend applies to map_str"):
        ccpp_env.run_trial("b", ticks=10, legend={"k": 0.3})
    with pytest.raises(ValueError, match="map_options apply to the paper maps"):
        ccpp_env.run_trial(grid, ticks=10, map_options={"share": 0.5})
