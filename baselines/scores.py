"""Policy scores in the results file: the ``evaluations`` table beside the sweeps' trials.

``baselines.evaluation`` writes one row per (policy, map, seed, ticks, warm-up) score, in one
transaction, keyed by the evaluation's spec; a rerun plays only what is missing.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ccpp_env.sweep.store import ResultStore

EVALUATIONS = """
CREATE TABLE IF NOT EXISTS evaluations (
    key TEXT PRIMARY KEY,
    policy TEXT NOT NULL,
    kind TEXT NOT NULL,
    map TEXT NOT NULL,
    seed INTEGER NOT NULL,
    ticks INTEGER NOT NULL,
    warmup INTEGER NOT NULL,
    n_agents INTEGER NOT NULL,
    spec TEXT NOT NULL,
    code_version TEXT NOT NULL,
    D_mean REAL NOT NULL,
    C_mean REAL NOT NULL,
    d_req REAL,
    met_share REAL,
    c_reference REAL,
    reward_per_tick REAL NOT NULL,
    dirt_arrived INTEGER NOT NULL,
    dirt_vacuumed INTEGER NOT NULL,
    dirt_remaining INTEGER NOT NULL,
    seconds REAL NOT NULL,
    D BLOB NOT NULL,
    C BLOB NOT NULL,
    finished_at REAL NOT NULL
)
"""
_EVALUATION_COLUMNS = (
    "key", "policy", "kind", "map", "seed", "ticks", "warmup", "n_agents", "spec",
    "code_version", "D_mean", "C_mean", "d_req", "met_share", "c_reference", "reward_per_tick",
    "dirt_arrived", "dirt_vacuumed", "dirt_remaining", "seconds", "D", "C", "finished_at",
)  # fmt: skip


class ScoreStore(ResultStore):
    """A results file with policy scores (``evaluations``) beside the trials.

    Args:
        path: the database file (created if missing).
        timeout: seconds to wait for another writer's lock.
    """

    def __init__(self, path: str | Path, timeout: float = 60.0) -> None:
        super().__init__(path, timeout)
        self._db.execute(EVALUATIONS)
        self._upgrade()

    def _upgrade(self) -> None:
        """Bring a store written before the met share was named and C_ref kept up to date.

        Its ``fraction_met`` column becomes ``met_share`` and ``c_reference`` is added (empty
        for the old rows: their summaries leave the saving out).
        """
        self._db.execute("BEGIN IMMEDIATE")  # one writer upgrades; the others then see it done
        try:
            columns = {row[1] for row in self._db.execute("PRAGMA table_info(evaluations)")}
            if "fraction_met" in columns:
                self._db.execute("ALTER TABLE evaluations RENAME COLUMN fraction_met TO met_share")
            if "c_reference" not in columns:
                self._db.execute("ALTER TABLE evaluations ADD COLUMN c_reference REAL")
            self._db.execute("COMMIT")
        except BaseException:
            self._db.execute("ROLLBACK")
            raise

    def __enter__(self) -> ScoreStore:
        return self

    def evaluation_keys(self) -> set[str]:
        """Keys of the scores already stored."""
        return {key for (key,) in self._db.execute("SELECT key FROM evaluations")}

    def add_evaluation(self, score: dict[str, Any]) -> bool:
        """Store one score of ``baselines.evaluation`` in one transaction; False if present."""
        values = {**score, "finished_at": time.time()}
        for name in ("D", "C"):
            values[name] = np.asarray(values[name], dtype="<f8").tobytes()
        row = tuple(values[name] for name in _EVALUATION_COLUMNS)
        return self.insert("evaluations", row, _EVALUATION_COLUMNS)

    def evaluations(self) -> Iterator[dict[str, Any]]:
        """Every stored score as a dict, with ``D`` and ``C`` as numpy arrays."""
        return self.select("SELECT * FROM evaluations ORDER BY map, policy, seed")
