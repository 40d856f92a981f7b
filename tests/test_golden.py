"""Pinned metrics of every scripted baseline on fixed seeds (map b, 20,000 ticks, seed 0).

A change here means the simulation's behaviour or its use of random numbers changed: update
the table only with the reason in the commit message. BNPS, AMTDS and AMTDS/ESC changed when
BNPS's threshold was revised to learn from every target (issue 10); ``FALLBACK`` keeps the
earlier numbers under ``bnps_update="fallback"``. Regenerate with
``python tests/test_golden.py``.
"""

from __future__ import annotations

import pytest

import ccpp_env

TICKS = 20_000

#: (strategy, regime) -> (D mean, C mean, dirt arrived, trips)
GOLDEN = {
    ("r", "usual"): (3389.3903, 15.4065, 18553, 1510),
    ("r", "return"): (3672.6925, 15.9606, 18204, 1567),
    ("r", "wait"): (3759.6561, 11.9229, 18369, 1169),
    ("r", "both"): (3625.6077, 10.4643, 18118, 1034),
    ("pgs", "usual"): (933.86145, 15.4956, 18124, 4058),
    ("pgs", "return"): (897.38365, 15.4566, 18101, 2381),
    ("pgs", "wait"): (828.494, 15.5721, 18272, 3381),
    ("pgs", "both"): (992.8115, 15.4881, 18342, 2846),
    ("rs", "usual"): (924.5566, 15.5346, 18260, 1142),
    ("rs", "return"): (825.7464, 15.93, 18570, 1138),
    ("rs", "wait"): (871.7887, 15.5271, 18252, 1111),
    ("rs", "both"): (754.90555, 15.6849, 18365, 1096),
    ("bnps", "usual"): (1097.4522, 15.6201, 18340, 6663),
    ("bnps", "return"): (967.45415, 15.5013, 18295, 6275),
    ("bnps", "wait"): (1087.4005, 15.4872, 18231, 6315),
    ("bnps", "both"): (948.31305, 15.5637, 18326, 8351),
    ("amtds", "usual"): (941.6513, 15.4317, 18285, 2011),
    ("amtds", "return"): (690.05525, 16.0041, 18316, 2473),
    ("amtds", "wait"): (759.1206, 14.1126, 18112, 2195),
    ("amtds", "both"): (852.0208, 14.3718, 18172, 1908),
    ("amtds-esc", "usual"): (984.73525, 15.399, 18285, 2058),
    ("amtds-esc", "return"): (708.2803, 15.7011, 18233, 1949),
    ("amtds-esc", "wait"): (819.07095, 14.0526, 18201, 2134),
    ("amtds-esc", "both"): (903.16485, 14.7723, 18149, 2203),
}


#: The same cells under ``bnps_update="fallback"`` (theta learns only on a PGS fallback): the
#: numbers pinned before BNPS was revised, reproduced exactly by the old rule.
FALLBACK = {
    ("bnps", "usual"): (1223.87015, 15.5955, 18408, 10220),
    ("bnps", "return"): (718.04135, 15.7899, 18304, 11452),
    ("bnps", "wait"): (951.953, 15.465, 18465, 9523),
    ("bnps", "both"): (840.0862, 15.4863, 18398, 11404),
    ("amtds", "usual"): (842.75785, 15.4227, 18230, 3034),
    ("amtds", "return"): (781.1259, 15.8214, 18278, 2769),
    ("amtds", "wait"): (829.4239, 15.0888, 18243, 2476),
    ("amtds", "both"): (862.17375, 15.4398, 18490, 2469),
    ("amtds-esc", "usual"): (796.45685, 15.5562, 18397, 3514),
    ("amtds-esc", "return"): (768.0289, 15.9063, 18272, 2680),
    ("amtds-esc", "wait"): (786.4253, 15.3966, 18378, 2950),
    ("amtds-esc", "both"): (800.2167, 15.3888, 18336, 2726),
}


@pytest.mark.parametrize(
    ("strategy", "regime", "bnps_update"),
    [(*cell, "every") for cell in sorted(GOLDEN)] + [(*cell, "fallback") for cell in FALLBACK],
)
def test_scripted_baseline_metrics_are_pinned(strategy, regime, bnps_update):
    result = ccpp_env.run_trial("b", strategy, regime, ticks=TICKS, seed=0, bnps_update=bnps_update)
    table = GOLDEN if bnps_update == "every" else FALLBACK
    d_mean, c_mean, arrived, trips = table[strategy, regime]
    assert result.D_mean == pytest.approx(d_mean, abs=1e-6)
    assert result.C_mean == pytest.approx(c_mean, abs=1e-6)
    assert result.dirt_arrived == arrived
    assert result.actions["trips"] == trips


if __name__ == "__main__":
    for strategy, regime in GOLDEN:
        r = ccpp_env.run_trial("b", strategy, regime, ticks=TICKS, seed=0)
        values = (round(r.D_mean, 6), round(r.C_mean, 6), r.dirt_arrived, r.actions["trips"])
        print(f"    ({strategy!r}, {regime!r}): {values},")
