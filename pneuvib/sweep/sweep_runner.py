"""Running a sweep on dask.distributed, writing rows as they finish."""

from __future__ import annotations

import contextlib
import logging
import math
import signal
import time as clock
from dataclasses import dataclass
from typing import Optional

from pneuvib.exceptions import InputError
from pneuvib.interruption import Interrupted
from pneuvib.progress import Progress, ProgressCallback
from pneuvib.sweep.design_evaluation import evaluate_designs
from pneuvib.sweep.result_store import ResultStore
from pneuvib.sweep.sweep_definition import SweepDefinition

LARGEST_CHUNK = 256  # designs per Dask task; designs of one geometry in a task share their models
LARGEST_LINEAR_CHUNK = 4096  # the linear method's: one batch of compiled linearisations a task
# The workers' environment, set before they start (their C libraries read it as they load): one BLAS thread
# each (the designs' small dense algebra only loses to BLAS threads fighting over the cores the other workers
# use), and glibc's heap kept for the batches' arrays. Dask's nanny sets
# MALLOC_TRIM_THRESHOLD_=65536, which also fixes malloc's mmap threshold at 128 KiB: every array above it is
# then mapped and unmapped anew, and a hexapod linear batch ran 1.4x slower for it (168 against 120 us a
# design in one process). These keep arrays up to 64 MiB in the heap and give its free top back above 256 MiB.
WORKER_ENVIRONMENT = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "MALLOC_MMAP_THRESHOLD_": str(64 << 20),
    "MALLOC_TRIM_THRESHOLD_": str(256 << 20),
}


@dataclass(frozen=True)
class SweepSummary:
    """What a sweep run did.

    Attributes:
        total: Designs in this run's definition.
        skipped: Of those, designs already stored before this run (resumed).
        evaluated: Designs evaluated in this run.
        failed: Evaluated designs whose row carries an error.
        workers: Dask workers used.
        stored: Designs the dataset holds after the run (all its runs' definitions).
        wall_s: Wall time of this run, cluster start included [s].
        evaluation_s: Wall time from the first submitted design to the last row [s].
    """

    total: int
    skipped: int
    evaluated: int
    failed: int
    workers: int
    stored: int
    wall_s: float
    evaluation_s: float


def run_sweep(
    definition: SweepDefinition,
    store: ResultStore,
    *,
    scheduler: Optional[str] = None,
    workers: int = 2,
    flush_every: float = 1.0,
    progress: Optional[ProgressCallback] = None,
) -> SweepSummary:
    """Evaluate every design of ``definition`` that ``store`` does not hold yet, on Dask.

    Rows are written as they finish, at most every ``flush_every`` seconds.
    On Ctrl-C (KeyboardInterrupt, which the CLI also raises for SIGTERM) the
    rows already finished are written, the cluster is shut down and
    :class:`~pneuvib.interruption.Interrupted` says how many of the definition's designs
    are stored.

    Args:
        definition: What to evaluate.
        store: Where rows go; its manifest must admit ``definition``.
        scheduler: Address of an existing dask scheduler; None starts a LocalCluster.
        workers: Worker processes of the LocalCluster (one thread each).
        flush_every: Seconds between writes of finished rows.
        progress: Called each time rows are written with the definition's designs stored so
            far, out of all of them.

    Raises:
        InputError: The dataset holds another sweep (nothing is written).
        Interrupted: Interrupted; what was finished is stored.
    """
    if scheduler is None and not (isinstance(workers, int) and workers >= 1):
        raise InputError("workers", workers, "an integer >= 1")
    try:
        import dask
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise InputError.not_installed("dask.distributed", "pip install 'dask[distributed]'") from None
    start = clock.perf_counter()
    store.prepare(definition)
    done = store.done_keys()
    designs = {}
    for overrides in definition.designs():
        designs.setdefault(definition.key(overrides), overrides)
    todo = [(key, overrides) for key, overrides in designs.items() if key not in done]
    skipped = len(designs) - len(todo)
    stored, failed, used = skipped, 0, 0
    evaluation = 0.0
    if progress is not None:
        progress(Progress(stored, len(designs), "designs stored"))
    client = cluster = None
    buffer: list = []
    try:
        if todo:
            if scheduler is None:
                with _workers_ignore_interrupts(), dask.config.set({"distributed.nanny.pre-spawn-environ": WORKER_ENVIRONMENT}):
                    cluster = LocalCluster(
                        n_workers=workers,
                        threads_per_worker=1,
                        processes=True,
                        dashboard_address=None,
                        host="127.0.0.1",
                        silence_logs=logging.CRITICAL,
                    )
                client = Client(cluster)
            else:
                client = Client(scheduler)
            used = len(client.scheduler_info()["workers"])
            client.run(_warm_up)  # import the heavy modules on every worker before the clock of the designs starts
            evaluation_start = clock.perf_counter()
            size = chunk_size(len(todo), used, definition.method)
            chunks = [todo[i : i + size] for i in range(0, len(todo), size)]
            # on this machine's cluster each task writes its part beside the dataset and this process only renames it in
            # (no rows through the scheduler); on another scheduler's workers the rows come back and are written here
            folder = str(store.path) if scheduler is None else None
            futures = [
                client.submit(
                    _evaluate_chunk, _Opaque(chunk), definition.machine, definition.method, definition.options, folder, pure=False
                )
                for chunk in chunks
            ]
            last_flush = clock.perf_counter()
            for future in as_completed(futures):
                result = future.result()
                failed += result.failed
                if result.pending is not None:
                    store.commit(result.pending)
                    stored += result.rows
                    if progress is not None:
                        progress(Progress(stored, len(designs), "designs stored"))
                    continue
                buffer.append(result.table)
                if clock.perf_counter() - last_flush >= flush_every:
                    stored += _flush(store, buffer, progress, stored, len(designs))
                    buffer, last_flush = [], clock.perf_counter()
            stored += _flush(store, buffer, progress, stored, len(designs))
            buffer = []
            evaluation = clock.perf_counter() - evaluation_start
    except KeyboardInterrupt as interrupt:
        stored += _flush(store, buffer, None, stored, len(designs))
        number = getattr(interrupt, "signal_number", signal.SIGINT)
        raise Interrupted(int(number), stored, len(designs)) from None
    finally:
        _shut_down(client, cluster)
    return SweepSummary(
        total=len(designs),
        skipped=skipped,
        evaluated=len(todo),
        failed=failed,
        workers=used,
        stored=len(store.done_keys()),
        wall_s=clock.perf_counter() - start,
        evaluation_s=evaluation,
    )


class _Opaque:
    """A task argument that Dask passes as it is: it walks lists, tuples and dicts for futures, which
    cost 23 µs a design for a chunk's points."""

    __slots__ = ("value",)

    def __init__(self, value):
        self.value = value


@dataclass(frozen=True)
class _ChunkResult:
    """A task's rows: written to a pending part (``pending``, its path) or carried (``table``)."""

    rows: int
    failed: int
    pending: Optional[str] = None
    table: object = None


def _evaluate_chunk(chunk: _Opaque, machine: dict, method: str, options: dict, folder: Optional[str]) -> _ChunkResult:
    """Evaluate a chunk (on a worker); with ``folder``, write its rows there as a pending part."""
    table = evaluate_designs(chunk.value, machine, method, options)
    failed = sum(1 for error in table.column("error").to_pylist() if error)
    if folder is None:
        return _ChunkResult(table.num_rows, failed, table=table)
    return _ChunkResult(table.num_rows, failed, pending=str(ResultStore(folder).write_pending(table)))


def _flush(store: ResultStore, tables: list, progress: Optional[ProgressCallback], stored: int, total: int) -> int:
    """Write the chunks' tables as one part; report the new count; return how many rows were written."""
    rows = sum(table.num_rows for table in tables)
    store.append(tables)
    if progress is not None and rows:
        progress(Progress(stored + rows, total, "designs stored"))
    return rows


@contextlib.contextmanager
def _workers_ignore_interrupts():
    """Start worker processes with SIGINT ignored (inherited across exec), so that a Ctrl-C in
    the terminal reaches only the sweep, which shuts them down, and not each worker too."""
    try:
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _shut_down(client, cluster) -> None:
    """Close the client and the cluster without the shutdown noise of running tasks."""
    loggers = [logging.getLogger(name) for name in ("distributed", "tornado", "asyncio")]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.setLevel(logging.CRITICAL)
    try:
        with contextlib.suppress(Exception):
            if client is not None:
                client.close(timeout=5)
        with contextlib.suppress(Exception):
            if cluster is not None:
                cluster.close(timeout=5)
    finally:
        for logger, level in zip(loggers, levels):
            logger.setLevel(level)


def chunk_size(designs: int, workers: int, method: str) -> int:
    """Designs per task. The linear and periodic methods share a geometry's model within a
    worker, and the linear method solves a task's designs as one batch (tens of microseconds a
    design, against a few milliseconds a task), so they go in at least two tasks per worker, at
    most ``LARGEST_CHUNK`` designs each (``LARGEST_LINEAR_CHUNK`` for the linear method); the time
    simulation shares nothing and goes one by one."""
    if method == "time":
        return 1
    largest = LARGEST_LINEAR_CHUNK if method == "linear" else LARGEST_CHUNK
    return max(1, min(largest, math.ceil(designs / (2 * max(workers, 1)))))


def _warm_up() -> None:
    import pneuvib.steady_state.periodic_orbit  # noqa: F401  (pinocchio, casadi)
    import pneuvib.linear.linear_batch  # noqa: F401
    import pneuvib.linear.linear_model  # noqa: F401
    import pneuvib.steady_state.time_domain  # noqa: F401
