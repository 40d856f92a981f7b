"""The scripted baselines acting through parallel_env(action_mode="strategy")."""

from __future__ import annotations

import numpy as np
import pytest

import ccpp_env
from baselines.policies import ScriptedPolicy

CELLS = [
    (strategy, regime, mode)
    for strategy in ccpp_env.PAPER_STRATEGIES
    for regime, mode in [("usual", "charge"), ("return", "charge"), ("return", "dock"),
                         ("wait", "charge"), ("both", "charge")]
]  # fmt: skip


def play(strategy, regime, return_mode, seed, ticks, sequential, map_name="b", policy_seed=None):
    env = ccpp_env.parallel_env(
        map_name=map_name, action_mode="strategy", max_ticks=ticks, max_cycles=10**9,
        sequential_decisions=sequential, return_mode=return_mode, info_windows=True,
    )  # fmt: skip
    policy = ScriptedPolicy(strategy, regime, return_mode, seed=policy_seed)
    observations, infos = env.reset(seed=seed)
    policy.reset(env)
    windows, ticks_reported = [], 0
    while env.agents:
        observations, _, _, _, infos = env.step(policy.act(observations, infos))
        windows += infos["robot_0"]["windows"]
        ticks_reported += infos["robot_0"]["ticks"]
    assert ticks_reported == env.tick == ticks
    d, c = np.array(windows).T
    return d, c, env


@pytest.mark.parametrize(("strategy", "regime", "return_mode"), CELLS)
def test_sequential_decisions_reproduce_run_trial_exactly(strategy, regime, return_mode):
    d, c, env = play(strategy, regime, return_mode, seed=5, ticks=3000, sequential=True)
    trial = ccpp_env.run_trial("b", strategy, regime, 3000, seed=5, return_mode=return_mode)
    np.testing.assert_array_equal(d, trial.D)
    np.testing.assert_array_equal(c, trial.C)
    assert int(env.episode.dirt.counters[0]) == trial.dirt_arrived


@pytest.mark.slow
@pytest.mark.parametrize(
    ("strategy", "regime", "return_mode"),
    [("amtds-esc", "usual", "charge"), ("amtds-esc", "return", "dock"), ("pgs", "wait", "charge")],
)
def test_batched_decisions_match_run_trial_over_8_seeds_within_3_standard_errors(
    strategy, regime, return_mode
):
    # The default asks every robot that must decide at a tick in one step, so the draws come
    # in another order: equal in distribution, not draw for draw.
    ticks, seeds = 20_000, range(8)
    env_d, env_c, trial_d, trial_c = [], [], [], []
    for seed in seeds:
        d, c, _ = play(strategy, regime, return_mode, seed, ticks, sequential=False, map_name="d")
        env_d.append(d.mean())
        env_c.append(c.mean())
        trial = ccpp_env.run_trial(
            "d", strategy, regime, ticks, seed + 100, return_mode=return_mode
        )
        trial_d.append(trial.D_mean)
        trial_c.append(trial.C_mean)
    for ours, theirs in ((env_d, trial_d), (env_c, trial_c)):
        se = np.sqrt(np.var(ours, ddof=1) / len(ours) + np.var(theirs, ddof=1) / len(theirs))
        assert abs(np.mean(ours) - np.mean(theirs)) < 3 * se + 1e-9


def test_policy_rejects_unknown_names():
    with pytest.raises(ValueError, match="strategy='best'"):
        ScriptedPolicy("best")
    with pytest.raises(ValueError, match="regime='always'"):
        ScriptedPolicy("pgs", "always")
