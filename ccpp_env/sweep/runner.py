"""Run a sweep: the missing trials of a grid, in worker processes, stored as they finish."""

from __future__ import annotations

import multiprocessing
import os
import threading
import time
import warnings
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

from ccpp_env.checks import check_choice, check_int
from ccpp_env.extras import require
from ccpp_env.runs import RunSpec
from ccpp_env.sweep.store import ResultStore, code_version
from ccpp_env.trial import TrialResult

BACKENDS = ("local", "ray")
T = TypeVar("T")
R = TypeVar("R")


@dataclass(frozen=True)
class SweepSummary:
    """What a sweep did: trials asked for, found stored already, run now, and left to others.

    ``claimed_elsewhere`` counts the trials another sweep on the same file was running when
    this one reached them.
    """

    requested: int
    already_stored: int
    ran: int
    claimed_elsewhere: int = 0


def run_spec(spec: RunSpec) -> TrialResult:
    """Run one trial (in a worker)."""
    return spec.run()


def run_sweep(
    specs: Sequence[RunSpec],
    db: str | Path,
    workers: int = 2,
    backend: str = "local",
    progress: bool = False,
    address: str | None = None,
) -> SweepSummary:
    """Run every trial of ``specs`` not yet in the database ``db``, storing each as it ends.

    Args:
        specs: the trials (duplicates are run once).
        db: the SQLite results file.
        workers: worker processes (1 runs in this process); with Ray, trials in flight per
            worker slot (a local cluster gets ``workers`` CPUs).
        backend: ``local`` (processes on this machine) or ``ray`` (tasks on the Ray cluster
            at ``address``, or on a local one started for the sweep).
        progress: show a progress bar with ETA on stderr.
        address: the Ray cluster (``ray://...`` or ``auto``); None starts a local one.

    Returns:
        The counts of the sweep. Interrupted, it keeps every finished trial; rerun the same
        sweep to run only what is missing. A trial's key is the trial itself, not the code
        that ran it: a stored trial of other code counts as done, with a warning. Sweeps on
        one file share their work: each claims a trial just before it runs it, and skips the
        trials another living sweep has claimed or stored.
    """
    check_choice("backend", backend, BACKENDS)
    check_int("workers", workers)
    unique = list({spec.key: spec for spec in specs}.values())
    with ResultStore(db) as store:
        done = store.done_keys()
        todo = [spec for spec in unique if spec.key not in done]
        stale = store.other_code({spec.key for spec in unique} & done)
        if stale:
            warnings.warn(
                f"{stale} of the trials already in {db} were run by other code (another "
                f"version or changed sources than {code_version()}); they count as done and are "
                "not run again: use a new db (or delete them) to rerun them",
                stacklevel=2,
            )
        bar = _progress(len(todo)) if progress else None
        skipped: list[RunSpec] = []

        def claimed() -> Iterator[RunSpec]:
            for spec in todo:
                if store.claim(spec.key):
                    yield spec
                else:
                    skipped.append(spec)
                    if bar is not None:
                        bar.total -= 1
                        bar.refresh()

        try:
            run_tasks(run_spec, claimed(), store.add, workers=workers, backend=backend, bar=bar,
                      address=address)  # fmt: skip
        finally:
            store.release_claims()
            if bar is not None:
                bar.close()
    ran = len(todo) - len(skipped)
    return SweepSummary(len(unique), len(unique) - len(todo), ran, len(skipped))


def run_tasks(
    function: Callable[[T], R],
    items: Iterable[T],
    on_result: Callable[[T, R], Any],
    *,
    workers: int = 2,
    backend: str = "local",
    bar: Any = None,
    address: str | None = None,
) -> None:
    """``function(item)`` for every item in workers; ``on_result(item, result)`` here, as each ends.

    ``items`` is read lazily, a few ahead of the workers (a generator may decide late).

    The executor of the sweeps, for any picklable top-level ``function``: ``local`` runs
    ``workers`` processes (1: this process), ``ray`` runs tasks on the cluster at ``address``
    (None: a local one with ``workers`` CPUs), retrying a task whose worker was lost. A
    caller that stores each result in ``on_result`` loses nothing finished when interrupted.
    """
    check_choice("backend", backend, BACKENDS)
    check_int("workers", workers)
    if backend == "ray":
        _run_on_ray(function, items, on_result, workers, bar, address)
    elif workers == 1:
        for item in items:
            on_result(item, function(item))
            if bar is not None:
                bar.update()
    else:
        _run_in_processes(function, items, on_result, workers, bar)


def watch_parent(parent: int, every: float = 1.0) -> None:
    """In a worker: end the process once ``parent`` is gone (killed, even with kill -9).

    A worker whose parent died would otherwise finish its queue for no one. A daemon thread
    checks every ``every`` seconds whether the process's parent is still ``parent``.
    """

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(every)
        os._exit(1)

    threading.Thread(target=watch, name="ccpp-watch-parent", daemon=True).start()


def _run_in_processes(
    function: Callable[[T], R], items: Iterable[T], on_result: Callable[[T, R], Any],
    workers: int, bar: Any,
) -> None:  # fmt: skip
    context = multiprocessing.get_context("spawn")
    parent = (os.getpid(),)  # each worker ends when this process is gone
    with ProcessPoolExecutor(workers, context, watch_parent, parent) as pool:
        pending: dict[Future[R], T] = {}
        queue = iter(items)
        try:
            for item in queue:  # keep twice as many tasks queued as there are workers
                pending[pool.submit(function, item)] = item
                if len(pending) >= 2 * workers:
                    break
            while pending:
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in finished:
                    on_result(pending.pop(future), future.result())
                    if bar is not None:
                        bar.update()
                    item_next = next(queue, None)
                    if item_next is not None:
                        pending[pool.submit(function, item_next)] = item_next
        except BaseException:
            for future in pending:
                future.cancel()
            raise


def _run_on_ray(
    function: Callable[[T], R], items: Iterable[T], on_result: Callable[[T, R], Any],
    workers: int, bar: Any, address: str | None,
) -> None:  # fmt: skip
    require("ray", "ray", "the ray backend")
    import ray

    started_here = not ray.is_initialized()
    if started_here:
        if address is None:
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=address, include_dashboard=False, log_to_driver=False)
    try:
        task = ray.remote(max_retries=3)(function)  # a lost worker's task runs again
        slots = 2 * max(workers, int(ray.cluster_resources().get("CPU", workers)))
        queue = iter(items)
        pending = {}
        for item in queue:
            pending[task.remote(item)] = item
            if len(pending) >= slots:
                break
        while pending:
            finished, _ = ray.wait(list(pending), num_returns=1)
            for ref in finished:
                on_result(pending.pop(ref), ray.get(ref))
                if bar is not None:
                    bar.update()
                item_next = next(queue, None)
                if item_next is not None:
                    pending[task.remote(item_next)] = item_next
    finally:
        if started_here:
            ray.shutdown()


def _progress(total: int) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, unit="trial", desc="ccpp sweep")
