"""Results in SQLite: one row per finished trial, written whole or not at all.

WAL journal and a busy timeout let several sweeps write to one file; a row is inserted in one
transaction, keyed by the trial's spec, so a sweep killed at any moment leaves finished trials
and nothing half-written, and a rerun inserts only what is missing. Sweeps sharing a file
claim each trial before running it (``claims``), so none runs a trial another is running.
"""

from __future__ import annotations

import json
import os
import socket
import sqlite3
import time
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ccpp_env import __version__
from ccpp_env.core.jit import source_digest
from ccpp_env.runs import RunSpec
from ccpp_env.trial import TrialResult

SCHEMA = """
CREATE TABLE IF NOT EXISTS trials (
    key TEXT PRIMARY KEY,
    map TEXT NOT NULL,
    strategy TEXT NOT NULL,
    regime TEXT NOT NULL,
    return_mode TEXT NOT NULL,
    seed INTEGER NOT NULL,
    n_agents INTEGER NOT NULL,
    ticks INTEGER NOT NULL,
    config TEXT NOT NULL,
    code_version TEXT NOT NULL,
    D_mean REAL NOT NULL,
    C_mean REAL NOT NULL,
    d_req REAL,
    dirt_arrived INTEGER NOT NULL,
    dirt_vacuumed INTEGER NOT NULL,
    dirt_remaining INTEGER NOT NULL,
    energy REAL NOT NULL,
    selections TEXT NOT NULL,
    actions TEXT NOT NULL,
    seconds REAL NOT NULL,
    window INTEGER NOT NULL,
    D BLOB NOT NULL,
    C BLOB NOT NULL,
    finished_at REAL NOT NULL
)
"""


CLAIMS = """
CREATE TABLE IF NOT EXISTS claims (
    key TEXT PRIMARY KEY,
    owner TEXT NOT NULL,
    host TEXT NOT NULL,
    pid INTEGER NOT NULL,
    claimed_at REAL NOT NULL
)
"""

#: A claim made on another host is honoured this long (seconds); on this host, while its
#: process lives.
CLAIM_LIFETIME = 6 * 3600.0


def code_version() -> str:
    """The package's version and a hash of its sources (the numba cache's): what ran a trial."""
    return f"{__version__}+{source_digest()}"


class ResultStore:
    """A SQLite file of trial results (``trials``).

    Other tables may share the file: a subclass creates its own in ``__init__`` and uses
    ``insert`` and ``select`` (``baselines.scores.ScoreStore`` keeps policy scores there).

    Args:
        path: the database file (created if missing, unless ``create`` is False).
        timeout: seconds to wait for another writer's lock.
        create: whether a missing file is created (False: a ``ValueError``, for readers).

    Raises:
        ValueError: for a file that is not an SQLite database (or cannot be opened).
    """

    def __init__(self, path: str | Path, timeout: float = 60.0, *, create: bool = True) -> None:
        self.path = Path(path)
        if not create and not self.path.is_file():
            raise ValueError(f"db={str(self.path)!r} is not valid: there is no such file")
        try:
            self._db = sqlite3.connect(self.path, timeout=timeout, isolation_level=None)
            damage = self._db.execute("PRAGMA quick_check(3)").fetchone()[
                0
            ]  # reads, writes nothing
            missing = _missing_columns(self._db, "trials", SCHEMA)
            if damage == "ok" and not missing:
                self._db.execute("PRAGMA journal_mode=WAL")
                self._db.execute("PRAGMA synchronous=NORMAL")
                self._db.execute(SCHEMA)
        except sqlite3.DatabaseError as error:  # not a database, truncated, locked, read-only
            raise ValueError(
                f"db={str(self.path)!r} is not valid: it cannot be used as an SQLite results "
                f"file ({error})"
            ) from None
        if damage != "ok":
            self._db.close()
            raise ValueError(
                f"db={str(self.path)!r} is not valid: the file is damaged (SQLite's check: "
                f"{damage}); restore it from a copy or start a new one"
            )
        if missing:
            self._db.close()
            raise ValueError(
                f"db={str(self.path)!r} is not valid: its trials table is not a ccpp results "
                f"table (it lacks {', '.join(missing)})"
            )
        self.owner = f"{socket.gethostname()}:{os.getpid()}:{uuid.uuid4().hex[:8]}"
        self._claiming = False  # the claims table is made by the first claim (readers need none)

    def close(self) -> None:
        """Release this store's claims and close the connection."""
        self.release_claims()
        self._db.close()

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def done_keys(self) -> set[str]:
        """Keys of the trials already stored."""
        return {key for (key,) in self._db.execute("SELECT key FROM trials")}

    def other_code(self, keys: set[str]) -> int:
        """How many of the stored trials ``keys`` were run by other code than this one."""
        rows = self._db.execute("SELECT key, code_version FROM trials").fetchall()
        return sum(1 for key, version in rows if key in keys and version != code_version())

    def claim(self, key: str) -> bool:
        """Claim the trial ``key`` for this store's sweep; False if stored or claimed elsewhere.

        A claim of another sweep stands while its process lives (same host) or for
        ``CLAIM_LIFETIME`` (another host); a dead sweep's claims are taken over. The check and
        the claim are one transaction, so two sweeps never both claim one trial.
        """
        host = socket.gethostname()
        if not self._claiming:
            self._db.execute(CLAIMS)
            self._claiming = True
        self._db.execute("BEGIN IMMEDIATE")
        try:
            if self._db.execute("SELECT 1 FROM trials WHERE key = ?", (key,)).fetchone():
                return False
            held = self._db.execute(
                "SELECT owner, host, pid, claimed_at FROM claims WHERE key = ?", (key,)
            ).fetchone()
            if (
                held is not None
                and held[0] != self.owner
                and _claim_stands(held[1], held[2], held[3], host)
            ):
                return False
            self._db.execute(
                "INSERT OR REPLACE INTO claims VALUES (?, ?, ?, ?, ?)",
                (key, self.owner, host, os.getpid(), time.time()),
            )
            return True
        finally:
            self._db.execute("COMMIT")

    def release_claims(self) -> None:
        """Give up this store's claims on trials it has not stored (at the end of a sweep)."""
        if self._claiming:
            self._db.execute("DELETE FROM claims WHERE owner = ?", (self.owner,))

    def add(self, spec: RunSpec, result: TrialResult) -> bool:
        """Store one finished trial in one transaction; False if it was there already."""
        row = (
            spec.key, spec.map_name, spec.strategy, spec.regime, spec.return_mode, spec.seed,
            spec.n_agents, spec.ticks, json.dumps(spec.as_dict(), sort_keys=True),
            code_version(), result.D_mean, result.C_mean, result.d_req,
            result.dirt_arrived, result.dirt_vacuumed, result.dirt_remaining, result.energy,
            json.dumps(dict(result.selections)), json.dumps(dict(result.actions)),
            result.seconds, result.config.window,
            np.asarray(result.D, dtype="<f8").tobytes(),
            np.asarray(result.C, dtype="<f8").tobytes(), time.time(),
        )  # fmt: skip
        self._db.execute("BEGIN IMMEDIATE")
        try:
            stored = self.insert("trials", row)
            if self._claiming:
                self._db.execute("DELETE FROM claims WHERE key = ?", (spec.key,))
        except BaseException:
            self._db.execute("ROLLBACK")
            raise
        self._db.execute("COMMIT")
        return stored

    def insert(self, table: str, row: tuple[Any, ...], columns: tuple[str, ...] = ()) -> bool:
        """Insert ``row`` into ``table`` in one transaction; False if its key was there.

        ``columns`` names the row's values (needed where an upgrade appended a column, so the
        table's order is not the schema's); without it they are in the table's order.
        """
        names = f" ({','.join(columns)})" if columns else ""
        marks = ",".join("?" * len(row))
        query = f"INSERT OR IGNORE INTO {table}{names} VALUES ({marks})"
        return self._db.execute(query, row).rowcount == 1

    def rows(self) -> Iterator[dict[str, Any]]:
        """Every stored trial as a dict, with ``D`` and ``C`` as numpy arrays."""
        return self.select("SELECT * FROM trials ORDER BY map, strategy, regime, seed")

    def select(self, query: str) -> Iterator[dict[str, Any]]:
        """The rows of ``query`` as dicts, the ``D`` and ``C`` blobs as numpy arrays."""
        cursor = self._db.execute(query)
        names = [column[0] for column in cursor.description]
        for values in cursor:
            row = dict(zip(names, values, strict=True))
            row["D"] = np.frombuffer(row["D"], dtype="<f8")
            row["C"] = np.frombuffer(row["C"], dtype="<f8")
            yield row

    def count(self) -> int:
        """Number of stored trials."""
        return int(self._db.execute("SELECT COUNT(*) FROM trials").fetchone()[0])


def _claim_stands(host: str, pid: int, claimed_at: float, this_host: str) -> bool:
    """Whether a claim made by process ``pid`` on ``host`` at ``claimed_at`` still holds."""
    if host != this_host:
        return time.time() - claimed_at < CLAIM_LIFETIME
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, another user's
        return True
    return True


def _missing_columns(db: sqlite3.Connection, table: str, schema: str) -> list[str]:
    """The columns of ``schema``'s table that ``table`` in ``db`` lacks (another program's)."""
    wanted = [line.split()[0] for line in schema.strip().splitlines()[1:-1]]
    have = {row[1] for row in db.execute(f"PRAGMA table_info({table})")}
    return [name for name in wanted if name not in have] if have else []
