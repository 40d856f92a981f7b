"""Why the savings are what they are: the energy-saving tests of trials, summarised.

``run_trial(..., record_checks=True)`` keeps one record per Return, Wait and docking test
(``ccpp_env.planning.fleet.CHECK_DTYPE``). ``summarize_checks`` turns them into what the
reproduction reports per map and regime: the estimator's bias |V| EV / D_t, how often the
estimate says "met" against the truth, the share of tests with U_l = 0 (Imp = 0, P_act = 1),
the P_act distribution, how often the agent acted, and tests per charging cycle.
``ccpp diagnose`` (``ccpp_env.cli.diagnose``) prints them.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ccpp_env.planning.codes import Check
from ccpp_env.trial import TrialResult

#: The kinds of test, as ``summarize_checks`` names them.
KINDS = {"wait": Check.WAIT, "dock": Check.DOCK, "return": Check.RETURN}


def summarize_checks(
    checks: np.ndarray, d_req: float, charges: int, after: int = 0
) -> dict[str, dict[str, float]]:
    """Per kind of test (and ``all``), the diagnostics of the tests at ticks after ``after``.

    Args:
        checks: ``CHECK_DTYPE`` records (``TrialResult.checks``).
        d_req: the requirement D_req in force.
        charges: full charges in the same span (the charging cycles).
        after: only tests at later ticks count (the burn-in).

    Returns:
        {kind: {"tests", "per_cycle", "bias_mean", "bias_q25", "bias_median", "bias_q75",
        "met", "truly_met", "agree", "u_l_zero", "p_act_q25", "p_act_median", "p_act_q75",
        "acted"}}; shares are fractions of the kind's tests, NaN where there are none.
    """
    checks = checks[checks["tick"] > after]
    out = {}
    for name, code in (*KINDS.items(), ("all", -1)):
        rows = checks if code < 0 else checks[checks["kind"] == code]
        out[name] = _summary(rows, d_req, charges)
    return out


def _summary(rows: np.ndarray, d_req: float, charges: int) -> dict[str, float]:
    nan = float("nan")
    if len(rows) == 0:
        return {"tests": 0.0, "per_cycle": 0.0}
    seen = rows["truth"] > 0
    bias = rows["estimate"][seen] / rows["truth"][seen]
    q25, median, q75 = np.quantile(bias, [0.25, 0.5, 0.75]) if len(bias) else (nan,) * 3
    p25, p50, p75 = np.quantile(rows["p_act"], [0.25, 0.5, 0.75])
    truly_met = rows["truth"] <= d_req
    return {
        "tests": float(len(rows)),
        "per_cycle": len(rows) / charges if charges else nan,
        "bias_mean": float(bias.mean()) if len(bias) else nan,
        "bias_q25": float(q25),
        "bias_median": float(median),
        "bias_q75": float(q75),
        "met": float(rows["met"].mean()),
        "truly_met": float(truly_met.mean()),
        "agree": float((rows["met"] == truly_met).mean()),
        "u_l_zero": float((rows["u_l"] == 0).mean()),
        "p_act_q25": float(p25),
        "p_act_median": float(p50),
        "p_act_q75": float(p75),
        "acted": float(rows["acted"].mean()),
    }


def diagnose(results: Sequence[TrialResult]) -> dict[str, dict[str, float]]:
    """``summarize_checks`` over several trials of one cell (their tests pooled)."""
    first = results[0]
    if first.d_req is None or any(r.checks is None for r in results):
        raise ValueError("diagnose needs trials run with record_checks=True and a D_req")
    pooled = np.concatenate([r.checks for r in results if r.checks is not None])
    charges = sum(r.actions["charges"] for r in results)
    return summarize_checks(pooled, first.d_req, charges, first.warmup)
