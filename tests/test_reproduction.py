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
        ("both", "dock"),
    }  # fmt: skip
    assert all(c["seeds"] == "5" and c["ticks"] == "500000" for c in cells)
    assert all(c["warmup"] == "50000" and c["c_reference"] == "15.0" for c in cells)


@pytest.mark.parametrize(("map_name", "strategy", "regime", "return_mode"),
                         [("d", "amtds-esc", "return", "dock")])  # fmt: skip
def test_a_cell_reruns_to_the_committed_numbers(map_name, strategy, regime, return_mode):
    cell = next(
        c for c in read_cells()
        if (c["map"], c["strategy"], c["regime"], c["return_mode"])
        == (map_name, strategy, regime, return_mode)
    )  # fmt: skip
    runs = [
        ccpp_env.run_trial(
            map_name,
            strategy,
            regime,
            500_000,
            seed,
            return_mode=return_mode,
            warmup=50_000,
        )
        for seed in range(int(cell["seeds"]))
    ]
    assert np.mean([r.D_mean for r in runs]) == pytest.approx(float(cell["D_mean"]), abs=1e-3)
    assert np.mean([r.C_mean for r in runs]) == pytest.approx(float(cell["C_mean"]), abs=1e-3)
    met = np.mean([r.met_share for r in runs])
    assert met == pytest.approx(float(cell["met_share"]), abs=1e-3)


def read_learned() -> list[dict[str, str]]:
    with (RESULTS / "learned.csv").open(encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def test_the_learned_table_sets_ppo_beside_the_paper_agents_on_maps_b_and_d():
    rows = read_learned()
    regimes = ("usual", "return", "return-dock", "wait", "both")  # every regime of AMTDS/ESC
    policies = {"r/usual", "pgs/usual", "ppo-move", "maskable-ppo-strategy",
                "lagrangian-ppo-strategy",
                *(f"amtds-esc/{regime}" for regime in regimes)}  # fmt: skip
    assert {(r["policy"], r["map"]) for r in rows} == {(p, m) for p in policies for m in "bd"}
    for map_name in "bd":
        reward = {r["policy"]: float(r["reward_per_tick"]) for r in rows if r["map"] == map_name}
        assert reward["maskable-ppo-strategy"] > reward["r/usual"]  # the bar
    assert all(r["train_seconds"] for r in rows if "ppo" in r["policy"])


def test_the_learned_scores_are_after_the_burn_in_on_seeds_the_recipes_were_not_chosen_on():
    rows = read_learned()
    assert {(r["seeds"], r["ticks"], r["warmup"]) for r in rows} == {("5", "500000", "50000")}
    with (RESULTS / "learned_seeds.csv").open(encoding="utf-8") as handle:
        seeds = {int(row["seed"]) for row in csv.DictReader(handle)}
    assert seeds == {3, 4, 5, 6, 7}  # docs/learning.md: the recipes were chosen on seeds 0-2
    for row in rows:
        assert 0.0 <= float(row["met_share"]) <= 1.0 and float(row["c_reference"]) == 15.0
        assert row["start"] == "paper"  # every policy from the same start, whatever its recipe


@pytest.mark.slow
def test_the_learned_strategy_policy_reruns_to_its_committed_score():
    pytest.importorskip("sb3_contrib")
    from baselines.evaluation import EvalSpec, evaluate

    with (RESULTS / "learned_seeds.csv").open(encoding="utf-8") as handle:
        row = next(r for r in csv.DictReader(handle)
                   if (r["policy"], r["map"]) == ("maskable-ppo-strategy", "d"))  # fmt: skip
    model = RESULTS / "models" / "strategy_d.zip"
    score = evaluate(EvalSpec(str(model), map="d", seed=int(row["seed"]), ticks=int(row["ticks"]),
                              warmup=int(row["warmup"])))  # fmt: skip
    for column in ("D_mean", "met_share", "C_mean", "reward_per_tick"):
        assert score[column] == pytest.approx(float(row[column]), abs=1e-3), column
