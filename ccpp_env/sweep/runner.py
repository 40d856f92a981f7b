"""Run a sweep: the missing trials of a grid, in worker processes, stored as they finish."""

from __future__ import annotations

import multiprocessing
from collections.abc import Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import ccpp_env
from ccpp_env.checks import check_choice, check_int
from ccpp_env.sweep.spec import TrialSpec
from ccpp_env.sweep.store import ResultStore
from ccpp_env.trial import TrialResult

BACKENDS = ("local", "ray")


@dataclass(frozen=True)
class SweepSummary:
    """What a sweep did: trials asked for, found stored already, and run now."""

    requested: int
    already_stored: int
    ran: int


def run_spec(spec: TrialSpec) -> TrialResult:
    """Run one trial (in a worker)."""
    return ccpp_env.run_trial(**spec.run_kwargs())


def run_sweep(
    specs: Sequence[TrialSpec],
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
        sweep to run only what is missing.
    """
    check_choice("backend", backend, BACKENDS)
    check_int("workers", workers)
    unique = list({spec.key: spec for spec in specs}.values())
    with ResultStore(db) as store:
        done = store.done_keys()
        todo = [spec for spec in unique if spec.key not in done]
        bar = _progress(len(todo)) if progress else None
        try:
            if backend == "ray":
                _run_on_ray(todo, store, workers, bar, address)
            elif workers == 1:
                for spec in todo:
                    store.add(spec, run_spec(spec))
                    if bar is not None:
                        bar.update()
            else:
                _run_in_processes(todo, store, workers, bar)
        finally:
            if bar is not None:
                bar.close()
    return SweepSummary(len(unique), len(unique) - len(todo), len(todo))


def _run_in_processes(todo: list[TrialSpec], store: ResultStore, workers: int, bar: Any) -> None:
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        pending: dict[Future[TrialResult], TrialSpec] = {}
        queue = iter(todo)
        try:
            for spec in queue:  # keep twice as many trials queued as there are workers
                pending[pool.submit(run_spec, spec)] = spec
                if len(pending) >= 2 * workers:
                    break
            while pending:
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in finished:
                    store.add(pending.pop(future), future.result())
                    if bar is not None:
                        bar.update()
                    spec_next = next(queue, None)
                    if spec_next is not None:
                        pending[pool.submit(run_spec, spec_next)] = spec_next
        except BaseException:
            for future in pending:
                future.cancel()
            raise


def _run_on_ray(
    todo: list[TrialSpec], store: ResultStore, workers: int, bar: Any, address: str | None
) -> None:
    import ray

    started_here = not ray.is_initialized()
    if started_here:
        if address is None:
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=address, include_dashboard=False, log_to_driver=False)
    try:
        task = ray.remote(max_retries=3)(run_spec)  # a lost worker's trial runs again
        slots = 2 * max(workers, int(ray.cluster_resources().get("CPU", workers)))
        queue = iter(todo)
        pending = {}
        for spec in queue:
            pending[task.remote(spec)] = spec
            if len(pending) >= slots:
                break
        while pending:
            finished, _ = ray.wait(list(pending), num_returns=1)
            for ref in finished:
                store.add(pending.pop(ref), ray.get(ref))
                if bar is not None:
                    bar.update()
                spec_next = next(queue, None)
                if spec_next is not None:
                    pending[task.remote(spec_next)] = spec_next
    finally:
        if started_here:
            ray.shutdown()


def _progress(total: int) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, unit="trial", desc="ccpp sweep")
