"""The committed reproduction: its summary can be checked by rerunning any cell."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

import ccpp_env

RESULTS = Path(__file__).resolve().parents[1] / "benchmarks" / "results"


def read_cells() -> list[dict[str, str]]:
    with (RESULTS / "paper_fig3.csv").open(encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def test_the_summary_covers_the_paper_grid_with_both_readings_of_return():
    cells = read_cells()
    keys = {(c["map"], c["strategy"], c["regime"], c["return_mode"]) for c in cells}
    assert len(cells) == len(keys) == 4 * 5 * 5
    assert {c["strategy"] for c in cells} == {"r", "pgs", "rs", "bnps", "amtds-esc"}
    assert {(c["regime"], c["return_mode"]) for c in cells} == {
        ("usual", "charge"), ("return", "charge"), ("return", "dock"), ("wait", "charge"),
        ("both", "charge"),
    }  # fmt: skip
    assert all(c["seeds"] == "5" and c["ticks"] == "500000" for c in cells)


@pytest.mark.parametrize(("map_name", "strategy", "regime", "return_mode"),
                         [("d", "amtds-esc", "return", "dock")])  # fmt: skip
def test_a_cell_reruns_to_the_committed_numbers(map_name, strategy, regime, return_mode):
    cell = next(
        c for c in read_cells()
        if (c["map"], c["strategy"], c["regime"], c["return_mode"])
        == (map_name, strategy, regime, return_mode)
    )  # fmt: skip
    runs = [
        ccpp_env.run_trial(map_name, strategy, regime, 500_000, seed, return_mode=return_mode)
        for seed in range(int(cell["seeds"]))
    ]
    assert np.mean([r.D_mean for r in runs]) == pytest.approx(float(cell["D_mean"]), abs=1e-3)
    assert np.mean([r.C_mean for r in runs]) == pytest.approx(float(cell["C_mean"]), abs=1e-3)
