"""Running a sweep on dask.distributed, writing rows as they finish."""

from __future__ import annotations

import math
import time as clock
from dataclasses import dataclass
from typing import Callable, Optional

from pneuvib.exceptions import BackendNotInstalledError, InvalidParameterError
from pneuvib.machine.parameters import Machine
from pneuvib.sweep.design_evaluation import METHODS, evaluate_designs
from pneuvib.sweep.result_store import ResultStore

ProgressCallback = Callable[[int, int], None]
# One thread per worker process: the designs' small dense algebra only loses to
# BLAS threads fighting over the cores the other workers use.
LARGEST_CHUNK = 256  # designs per Dask task; designs of one geometry in a task share their models
SINGLE_THREADED = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


@dataclass(frozen=True)
class SweepSummary:
    """What a sweep run did.

    Attributes:
        total: Design points in the sweep.
        skipped: Points already stored before this run (resumed).
        evaluated: Points evaluated in this run.
        failed: Evaluated points whose row carries an error.
        workers: Dask workers used.
        wall_s: Wall time of this run, cluster start included [s].
        evaluation_s: Wall time from the first submitted design to the last row [s].
    """

    total: int
    skipped: int
    evaluated: int
    failed: int
    workers: int
    wall_s: float
    evaluation_s: float


def run_sweep(
    machine: Machine,
    points: list[dict],
    store: ResultStore,
    *,
    method: str = "linear",
    scheduler: Optional[str] = None,
    workers: int = 2,
    flush_every: float = 1.0,
    progress: Optional[ProgressCallback] = None,
) -> SweepSummary:
    """Evaluate every point not yet in ``store`` on Dask; rows are written as they finish.

    Args:
        machine: The base machine; each point overrides some of its values.
        points: Overrides per design point, in row-id order.
        store: Where rows go.
        method: "linear", "periodic" or "time".
        scheduler: Address of an existing dask scheduler; None starts a LocalCluster.
        workers: Worker processes of the LocalCluster (one thread each).
        flush_every: Seconds between writes of finished rows.
        progress: Called as progress(done, total) after each finished chunk of rows.
    """
    if method not in METHODS:
        raise InvalidParameterError("method", method, "one of " + ", ".join(METHODS))
    if scheduler is None and not (isinstance(workers, int) and workers >= 1):
        raise InvalidParameterError("workers", workers, "an integer >= 1")
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise BackendNotInstalledError("dask.distributed", "pip install 'dask[distributed]'") from None
    start = clock.perf_counter()
    done = store.done_ids()
    todo = [(i, p) for i, p in enumerate(points) if i not in done]
    machine_data = machine.to_dict()
    cluster = None
    if scheduler is None:
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            host="127.0.0.1",
            env=SINGLE_THREADED,
        )
        client = Client(cluster)
    else:
        client = Client(scheduler)
    failed = 0
    try:
        used = len(client.scheduler_info()["workers"])
        client.run(_warm_up)  # import the heavy modules on every worker before the clock of the designs starts
        evaluation_start = clock.perf_counter()
        size = chunk_size(len(todo), used, method)
        chunks = [todo[i : i + size] for i in range(0, len(todo), size)]
        futures = [client.submit(evaluate_designs, chunk, machine_data, method, pure=False) for chunk in chunks]
        buffer, last_flush = [], clock.perf_counter()
        finished = len(done)
        for future in as_completed(futures):
            rows = future.result()
            failed += sum(bool(row["error"]) for row in rows)
            buffer.extend(rows)
            finished += len(rows)
            if progress is not None:
                progress(finished, len(points))
            if clock.perf_counter() - last_flush >= flush_every:
                store.append(buffer)
                buffer, last_flush = [], clock.perf_counter()
        store.append(buffer)
        evaluation = clock.perf_counter() - evaluation_start
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return SweepSummary(
        total=len(points),
        skipped=len(done),
        evaluated=len(todo),
        failed=failed,
        workers=used,
        wall_s=clock.perf_counter() - start,
        evaluation_s=evaluation,
    )


def chunk_size(designs: int, workers: int, method: str) -> int:
    """Designs per task. The linear and periodic methods build their model once per task
    (about 60 ms, against 0.3 ms and 8 ms per design), so they go in two tasks per worker, at
    most ``LARGEST_CHUNK`` designs each; the time simulation shares nothing and goes one by one."""
    if method == "time":
        return 1
    return max(1, min(LARGEST_CHUNK, math.ceil(designs / (2 * max(workers, 1)))))


def _warm_up() -> None:
    import pneuvib.differentiable.periodic_orbit  # noqa: F401  (pinocchio, casadi)
    import pneuvib.linear.linear_model  # noqa: F401
    import pneuvib.steady_state.time_domain  # noqa: F401
