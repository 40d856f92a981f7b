"""Pinned metrics of every scripted baseline on fixed seeds (map b, 20,000 ticks, seed 0).

A change here means the simulation's behaviour or its use of random numbers changed: update
the table only with the reason in the commit message. Regenerate with
``python tests/test_golden.py``.
"""

from __future__ import annotations

import pytest

import ccpp_env

TICKS = 20_000

#: (strategy, regime) -> (D mean, C mean, dirt arrived, trips)
GOLDEN = {
    ("r", "usual"): (3389.390300, 15.406500, 18553, 1510),
    ("r", "return"): (3672.692500, 15.960600, 18204, 1567),
    ("r", "wait"): (3759.656100, 11.922900, 18369, 1169),
    ("r", "both"): (3625.607700, 10.464300, 18118, 1034),
    ("pgs", "usual"): (1066.606100, 15.468000, 18301, 3313),
    ("pgs", "return"): (898.148450, 15.400500, 18604, 2928),
    ("pgs", "wait"): (1037.258850, 15.668100, 18195, 4432),
    ("pgs", "both"): (998.031700, 15.432000, 18321, 5347),
    ("rs", "usual"): (924.556600, 15.534600, 18260, 1142),
    ("rs", "return"): (825.746400, 15.930000, 18570, 1138),
    ("rs", "wait"): (871.788700, 15.527100, 18252, 1111),
    ("rs", "both"): (754.905550, 15.684900, 18365, 1096),
    ("bnps", "usual"): (1103.939800, 15.611700, 18491, 7427),
    ("bnps", "return"): (731.878850, 15.660600, 18236, 11429),
    ("bnps", "wait"): (1197.892050, 15.723600, 18408, 11199),
    ("bnps", "both"): (960.233850, 15.396000, 18430, 7125),
    ("amtds", "usual"): (881.731150, 15.510600, 18402, 2067),
    ("amtds", "return"): (739.747400, 15.756600, 18360, 2330),
    ("amtds", "wait"): (693.897100, 15.448800, 18051, 2885),
    ("amtds", "both"): (775.558750, 15.446400, 18101, 2440),
    ("amtds-esc", "usual"): (873.794400, 15.517800, 18390, 2529),
    ("amtds-esc", "return"): (755.827700, 15.721500, 18199, 2420),
    ("amtds-esc", "wait"): (841.980700, 15.313800, 18000, 2624),
    ("amtds-esc", "both"): (731.522650, 15.735900, 18201, 2490),
}


@pytest.mark.parametrize(("strategy", "regime"), sorted(GOLDEN))
def test_scripted_baseline_metrics_are_pinned(strategy, regime):
    result = ccpp_env.run_trial("b", strategy, regime, ticks=TICKS, seed=0)
    d_mean, c_mean, arrived, trips = GOLDEN[strategy, regime]
    assert result.D_mean == pytest.approx(d_mean, abs=1e-6)
    assert result.C_mean == pytest.approx(c_mean, abs=1e-6)
    assert result.dirt_arrived == arrived
    assert result.actions["trips"] == trips


if __name__ == "__main__":
    for strategy, regime in GOLDEN:
        r = ccpp_env.run_trial("b", strategy, regime, ticks=TICKS, seed=0)
        values = (round(r.D_mean, 6), round(r.C_mean, 6), r.dirt_arrived, r.actions["trips"])
        print(f"    ({strategy!r}, {regime!r}): {values},")
