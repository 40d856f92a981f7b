"""``benchmarks/speed.py`` runs; the fast dirt core and the reference agree in distribution."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import ccpp_env
from ccpp_env.core.dirt import ARRIVED, REMAINING, VACUUMED, arrive_dirt, init_dirt, vacuum
from ccpp_env.reference import BernoulliDirt

#: These tests start processes that load the compiled core.
pytestmark = pytest.mark.usefixtures("compiled_core")

SPEED = Path(__file__).resolve().parents[1] / "benchmarks" / "speed.py"

# 24 nodes in four classes, P in {0.3, 0.05, 0.001, 0} (the base is clean: base_p 0).
STAT_MAP = """\
legend: x=0.3 y=0.05 z=0.001
base_p: 0
---
##########
#xxyyzzzo#
#xyyzoBzx#
#zzzyyzzz#
##########
"""
P = ccpp_env.parse_map(STAT_MAP).p
CLASSES = [float(p) for p in np.unique(P)]
TICKS = 4000
SEEDS = range(5)
# Tolerance: counts within 5 standard deviations of their expectation (a false alarm has
# probability below 1e-6 per check under the normal approximation; the seeds are fixed, so
# the tests are deterministic). P = 0 must give exactly 0.
K_SD = 5.0


class FastDirt:
    """The fast core (``ccpp_env.core.dirt``) behind the interface of ``BernoulliDirt``."""

    def __init__(self, p: np.ndarray, rng: np.random.Generator) -> None:
        self.rng = rng
        self.state = init_dirt(p, rng)
        self.t = 0

    @property
    def amount(self) -> np.ndarray:
        return self.state.amount

    def step(self) -> int:
        self.t += 1
        return arrive_dirt(self.state, self.t, self.rng)

    def clean(self, nodes) -> int:
        return sum(vacuum(self.state.amount, self.state.counters, v) for v in nodes)

    def totals(self) -> dict[str, int]:
        counters = self.state.counters
        names = {"arrived": ARRIVED, "vacuumed": VACUUMED, "remaining": REMAINING}
        return {name: int(counters[i]) for name, i in names.items()}


IMPLEMENTATIONS = {"fast": FastDirt, "reference": BernoulliDirt}


def run_speed(*argv):
    return subprocess.run(
        [sys.executable, str(SPEED), *argv], capture_output=True, text=True, timeout=600
    )


def test_speed_benchmark_prints_its_tables():
    strategies, regimes = ("r", "amtds-esc"), ("usual", "return")
    done = run_speed(
        "--ticks", "1000", "--repeats", "1", "--strategies", ",".join(strategies),
        "--regimes", ",".join(regimes), "--reference-ticks", "100",
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    out = done.stdout
    assert re.search(r"^first call .*: \d+\.\d+ s$", out, re.M)
    for strategy in strategies:
        for regime in regimes:
            row = rf"^{strategy} +{regime} +[\d.]+ +[\d.e+]+ +[\d.e+]+ +(yes|NO)$"
            assert re.search(row, out, re.M), (strategy, regime, out)
    assert not re.search(r"^(pgs|rs|bnps|amtds) ", out, re.M)
    for method in ("fast core (numba)", "BernoulliDirt numpy", "BernoulliDirt python"):
        assert re.search(rf"^{re.escape(method)} +\d+ +[\d.e+]+ ", out, re.M), method
    assert re.search(r"^BernoulliDirt python +100 ", out, re.M)


def test_speed_benchmark_rejects_an_unknown_strategy():
    done = run_speed("--ticks", "100", "--strategies", "r,greedy")
    assert done.returncode == 2 and "greedy" in done.stderr


def within(count: float, expected: float, variance: float) -> bool:
    return abs(count - expected) <= K_SD * np.sqrt(variance)


def play(kind, seed):
    """The dirt after TICKS ticks without cleaning, and the arrivals of each tick."""
    dirt = IMPLEMENTATIONS[kind](P, np.random.default_rng(seed))
    per_tick = [dirt.step() for _ in range(TICKS)]
    return dirt, per_tick


@pytest.mark.parametrize("kind", IMPLEMENTATIONS)
def test_arrivals_per_class_and_node_match_sum_p_t(kind):
    per_tick = []
    per_node = np.zeros(len(P), dtype=np.int64)
    for seed in SEEDS:
        dirt, ticks = play(kind, seed)
        arrived = sum(ticks)
        assert dirt.totals() == {"arrived": arrived, "vacuumed": 0, "remaining": arrived}
        assert dirt.amount.sum() == arrived
        for p in CLASSES:
            count, n = dirt.amount[P == p].sum(), (P == p).sum()
            if p == 0:
                assert count == 0
            else:
                assert within(count, n * p * TICKS, n * p * (1 - p) * TICKS), (seed, p, count)
        per_tick += ticks
        per_node += dirt.amount
    runs = len(SEEDS) * TICKS
    for v, p in enumerate(P):  # pooled over seeds: each node of a class gets its share
        assert within(per_node[v], p * runs, p * (1 - p) * runs), (v, p, per_node[v])
    # Per-tick totals are a sum of independent Binomial(n, p): mean sum P and variance
    # sum P (1 - P). Over 20,000 ticks the sample variance has a relative standard error
    # near 1%, so a 10% tolerance is about 10 standard errors.
    assert np.mean(per_tick) == pytest.approx(P.sum(), rel=0.05)
    assert np.var(per_tick) == pytest.approx(np.sum(P * (1 - P)), rel=0.10)


def test_fast_core_and_reference_agree_per_class():
    totals = {kind: dict.fromkeys(CLASSES, 0) for kind in IMPLEMENTATIONS}
    for kind in IMPLEMENTATIONS:
        for seed in SEEDS:
            dirt, _ = play(kind, seed)
            for p in CLASSES:
                totals[kind][p] += int(dirt.amount[P == p].sum())
    for p in CLASSES:
        variance = len(SEEDS) * (P == p).sum() * p * (1 - p) * TICKS
        # Two independent samples: their difference has twice the variance of each.
        difference = totals["fast"][p] - totals["reference"][p]
        assert within(difference, 0.0, 2 * variance), (p, totals)


@pytest.mark.parametrize("kind", IMPLEMENTATIONS)
def test_cleaning_every_k_ticks_vacuums_the_expected_dirt(kind):
    # Node v is cleaned at the ticks t with t % k_v == phase_v, after that tick's arrivals
    # (docs/model.md tick order), so all dirt that arrived up to its last cleaning L_v <= T is
    # vacuumed: E[vacuumed] = sum_v P_v L_v and E[remaining] = sum_v P_v (T - L_v).
    m = len(P)
    period = 1 + np.arange(m) % 7  # 1..7 ticks
    phase = np.arange(m) % period
    last = TICKS - (TICKS - phase) % period
    expected = float(np.sum(P * last))
    variance = float(np.sum(P * (1 - P) * last))
    vacuumed = 0
    for seed in SEEDS:
        dirt = IMPLEMENTATIONS[kind](P, np.random.default_rng(seed))
        picked = 0
        for t in range(1, TICKS + 1):
            dirt.step()
            picked += dirt.clean(np.flatnonzero(t % period == phase))
        totals = dirt.totals()
        assert totals["vacuumed"] == picked
        assert totals["arrived"] == totals["vacuumed"] + totals["remaining"]
        assert totals["remaining"] == dirt.amount.sum()
        assert (dirt.amount[period == 1] == 0).all()  # cleaned every tick
        assert within(totals["vacuumed"], expected, variance), (seed, totals)
        rest = (float(np.sum(P * (TICKS - last))), float(np.sum(P * (1 - P) * (TICKS - last))))
        assert within(totals["remaining"], *rest), (seed, totals)
        vacuumed += totals["vacuumed"]
    runs = len(SEEDS)
    assert within(vacuumed, runs * expected, runs * variance)


def test_env_speed_benchmark_runs_and_prints_both_modes():
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    done = subprocess.run(
        [sys.executable, "benchmarks/env_speed.py", "--steps", "30", "--repeats", "1",
         "--agents", "3", "--map", "d"],
        cwd=root, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    import re

    lines = done.stdout.splitlines()[1:]
    assert [line.split()[0] for line in lines] == ["move", "strategy"]
    for line in lines:  # ours, the do-nothing env and the minimal env, each a positive rate
        rates = re.findall(r"(?:ccpp_v0|do-nothing|minimal)\s+(\d+)", line)
        assert len(rates) == 3 and all(float(rate) > 0 for rate in rates), line


def test_train_speed_benchmark_runs():
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    done = subprocess.run(
        [sys.executable, "benchmarks/train_speed.py", "--map", "d", "--agents", "3",
         "--copies", "2", "--steps", "20", "--ppo-steps", "256"],
        cwd=root, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    out = done.stdout
    assert out.count("ccpp_env.vector") == 2 and out.count("ratio") == 2  # both modes
    assert "default move recipe" in out and "default strategy recipe" in out


def test_scaling_benchmark_prints_its_tables():
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    done = subprocess.run(
        [sys.executable, "benchmarks/scaling.py", "--quick", "true",
         "--strategies", "amtds-esc/both,tours/usual"],
        cwd=root, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    import re

    out = done.stdout
    rows = re.findall(r"^\| (nodes|robots|largest|walled) \| (\d+) \| [\d,]+ \| (\d+) \| (\S+) \| "
                      r"[\d,]+ \| ([\d.e+]+) \|", out, re.M)  # fmt: skip
    points = {(sweep, int(side), int(n), pair) for sweep, side, n, pair, _ in rows}
    # 2 sides, 2 fleets, the largest, 1 walled side
    assert len(rows) == len(points) == 2 * (2 + 2 + 1 + 1), out
    assert {pair for *_, pair in points} == {"amtds-esc/both", "tours/usual"}
    assert all(float(rate) > 0 for *_, rate in rows)
    assert "failed" not in out
    for pair in ("amtds-esc/both", "tours/usual"):  # both exponents fitted
        assert re.search(rf"^\| {pair} \| -?\d+\.\d\d \| -?\d+\.\d\d \| ", out, re.M), pair
    assert re.search(r"^\| 21 \| 441 \| 2 \| \d+ \| [\d.e+]+ \|", out, re.M)  # the env
    assert re.search(r"^\| 501 x 501 open \| 251,001 \| 1594 \| refused: ", out, re.M)
    assert re.search(r"^\| walled \| 61 \| 3,[\d,]+ \| 3 \| .* \| table 3,[\d,]+\^2 \|", out, re.M)
    fields = r"accepted: .*; distance fields: 1001 rows of 0.47 MB"  # two a robot
    assert re.search(rf"^\| 501 x 501 with a wall border \| 249,001 \| 500 \| {fields}", out, re.M)
    serpentine = r"refused: map has walls, .* no node may lie more than 16,383 moves"
    assert re.search(rf"^\| 501 x 501 serpentine .* \| {serpentine}", out, re.M)


def test_tasks_benchmark_prints_a_row_per_task_and_regime():
    import importlib.util
    import subprocess
    import sys
    from pathlib import Path

    from ccpp_env.tasks import task_names

    root = Path(__file__).resolve().parents[1]
    argv = ["--quick", "true", "--workers", "1"]
    learns = importlib.util.find_spec("stable_baselines3") is not None  # the train extra
    if learns:  # a learner of two rollouts, scored on one seed
        argv += ["--learn", "true", "--learn-steps", "2048", "--eval-seeds", "1000"]
    done = subprocess.run(
        [sys.executable, "benchmarks/tasks.py", *argv],
        cwd=root, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    import re

    rows = re.findall(r"^\| (\S+) \| \S+ \| \d+ \| [\d.]+ \| [\d.]+ \| (amtds-esc/\w+) \| "
                      r"[\d.]+ \+- [\d.]+ \| [\d.]+ \+- [\d.]+ \| [\d.]+ \+- [\d.]+ \| "
                      r"-?[\d.]+% \+- [\d.]+% \|$", done.stdout, re.M)  # fmt: skip
    assert rows == [(task, f"amtds-esc/{regime}") for task in task_names()
                    for regime in ("usual", "both")], done.stdout  # fmt: skip
    if learns:
        assert "learner: the default move recipe (ppo) on tiny-v0" in done.stdout
        scores = re.findall(r"^\| (uniformly random|the network) .* \| -?[\d.]+ \+- \S+ \| "
                            r"[\d.]+ \| [\d.]+ \|$", done.stdout, re.M)  # fmt: skip
        assert len(scores) == 5, done.stdout
