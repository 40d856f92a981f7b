"""Sweeps over maps, strategies, regimes, seeds and options, stored in SQLite.

``expand_grid`` spells out a grid as ``RunSpec`` objects, ``run_sweep`` runs the missing ones
in worker processes and ``ResultStore`` keeps one row per finished trial.
"""

from ccpp_env.runs import RunSpec
from ccpp_env.sweep.runner import SweepSummary, run_spec, run_sweep
from ccpp_env.sweep.spec import expand_grid
from ccpp_env.sweep.store import ResultStore

__all__ = ["ResultStore", "SweepSummary", "RunSpec", "expand_grid", "run_spec", "run_sweep"]
