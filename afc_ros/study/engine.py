"""The engine: Dask distributed, an embedded LocalCluster on this machine's cores, or the
scheduler of a cluster (``dask scheduler`` / ``dask worker``) at ``--scheduler``.

Runs go out in batches (one task each, about a second of work): at a tenth of a second per
run, one task per run would spend a noticeable share of two cores in the scheduler.  Every
batch's rows are written the moment it comes back; a worker that dies takes its batch with
it, and Dask runs that batch again on another worker.  Each worker process prepares the
compiled kernels once, when it joins (:class:`PrepareKernels`), not per run.
"""

from __future__ import annotations

import logging
import os
import sys
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Iterable, Iterator, List, Optional, Sequence, TextIO

from distributed import Client, LocalCluster, as_completed
from distributed.diagnostics.plugin import WorkerPlugin

from ..errors import StudyError
from .runs import execute, metric_columns
from .spec import RunKey, Study, base_scenario
from .store import ResultStore


def batches(keys: Sequence[RunKey], workers: int, largest: int = 8) -> List[List[RunKey]]:
    """``keys`` cut into batches of at most ``largest``, and at least four per worker, so that
    the last batches do not leave workers idle."""
    size = max(1, min(largest, len(keys) // max(4 * workers, 1)))
    return [list(keys[i:i + size]) for i in range(0, len(keys), size)]


class PrepareKernels(WorkerPlugin):
    """Dask worker plugin: compile or load the numba kernels when the worker joins, once, not
    at its first run. (One run per single-threaded worker process is the parallelism; the
    nanny keeps numpy's own thread pools at one thread.)"""

    name = "afc_ros-prepare-kernels"

    def setup(self, worker: object) -> None:
        from ..core import compiled

        compiled.ready()


@contextmanager
def connect(workers: Optional[int], scheduler: Optional[str]) -> Iterator[Client]:
    """A Dask client: of the cluster at ``scheduler``, or of a LocalCluster of ``workers``
    single-threaded worker processes (default: one per core), closed with the client."""
    logging.getLogger("distributed").setLevel(logging.WARNING)
    cluster = None
    if scheduler:
        client = Client(scheduler, timeout="30s")
    else:
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.WARNING)
        client = Client(cluster)
    try:
        client.register_plugin(PrepareKernels())
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_batches(client: Client, study: Study, work: Sequence[List[RunKey]],
                on_rows: Callable[[list], None]) -> List[str]:
    """Submit every batch, hand each batch's rows to ``on_rows`` as it finishes (in the order
    they finish); the errors of batches that failed (a worker lost too often), by message."""
    futures = [client.submit(execute, study, batch, pure=False, key=f"afc-runs-{batch[0].run_id}-{len(batch)}")
               for batch in work]
    errors: List[str] = []
    try:
        for future in as_completed(futures):
            try:
                on_rows(future.result())
            except Exception as exc:  # a batch the cluster gave up on (KilledWorker, a bug): report, go on
                errors.append(f"{future.key}: {type(exc).__name__}: {exc}")
    finally:
        client.cancel([f for f in futures if not f.done()])
    return errors


class Progress:
    """A progress bar on stderr: done / total, runs per second, ETA, diverged so far; redrawn
    in place on a terminal, one line every ``every`` s otherwise (a log)."""

    def __init__(self, total: int, already: int, every: float = 10.0, stream: Optional[TextIO] = None) -> None:
        self.total, self.done, self.diverged, self.failed = total, already, 0, 0
        self._start, self._already = time.monotonic(), already
        self._last, self._every, self._stream = 0.0, every, stream or sys.stderr
        self._tty = self._stream.isatty()

    def update(self, rows: Iterable[dict]) -> None:
        for row in rows:
            self.done += 1
            self.diverged += bool(row.get("diverged"))
            self.failed += bool(row.get("error"))
        now = time.monotonic()
        if self._tty or now - self._last >= self._every or self.done == self.total:
            self._last = now
            self._stream.write(("\r" if self._tty else "") + self.line() + ("" if self._tty else "\n"))
            self._stream.flush()

    def line(self) -> str:
        elapsed = time.monotonic() - self._start
        new = self.done - self._already
        rate = new / elapsed if elapsed > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else float("nan")
        width = 30
        filled = int(width * self.done / self.total) if self.total else width
        eta = _duration(left) if left == left else "?"
        extra = f", {self.failed} refused" if self.failed else ""
        return (f"[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} runs, {rate:.1f} runs/s, "
                f"ETA {eta}, {self.diverged} diverged{extra}  ")

    def close(self) -> None:
        if self._tty:
            self._stream.write("\n")


def _duration(seconds: float) -> str:
    seconds = int(round(seconds))
    if seconds >= 3600:
        return f"{seconds // 3600} h {seconds % 3600 // 60:02d} min"
    return f"{seconds // 60} min {seconds % 60:02d} s" if seconds >= 60 else f"{seconds} s"


def run_study(study: Study, out: Path, *, runs: Optional[int] = None, workers: Optional[int] = None,
              scheduler: Optional[str] = None, batch: int = 8) -> int:
    """Every run of ``study`` (its first ``runs`` draws) that ``out/results.sqlite`` lacks, on
    the embedded cluster (``workers`` processes, default one per core) or at ``scheduler``;
    each batch's rows stored as it finishes, progress on stderr.  0: every run stored; 1: some
    batches failed (run again for them); 130: interrupted (what finished is stored).  A
    scheduler that cannot be reached raises StudyError."""
    joints = base_scenario(study).plant.joint_names
    store = ResultStore(out, study, metric_columns(joints))
    keys = study.keys(runs)
    done = store.done()
    todo = [k for k in keys if k.run_id not in done]
    print(f"{study.name}: {len(keys)} runs ({', '.join(study.laws)} x {len(study.grid_points)} grid point(s) x "
          f"{len(keys) // (len(study.laws) * len(study.grid_points))} draws), {len(keys) - len(todo)} stored, "
          f"{len(todo)} to run; results in {store.path}", file=sys.stderr)
    if not todo:
        store.close()
        return 0
    progress = Progress(len(keys), len(keys) - len(todo))

    def on_rows(rows: list) -> None:
        store.write(rows)
        progress.update(rows)

    try:
        with connect(workers, scheduler) as client:
            joined = max(len(client.scheduler_info()["workers"]), 1)
            errors = run_batches(client, study, batches(todo, joined, batch), on_rows)
    except (OSError, TimeoutError) as exc:  # the scheduler cannot be reached
        raise StudyError(f"--scheduler {scheduler}: cannot connect: {exc}" if scheduler else
                         f"cannot start the local cluster: {exc}") from None
    except KeyboardInterrupt:
        progress.close()
        print(f"interrupted: {progress.done} of {len(keys)} runs stored in {store.path}; run the same command "
              "again for the rest", file=sys.stderr)
        return 130
    finally:
        store.close()
    progress.close()
    for error in errors:
        print(f"error: {error}", file=sys.stderr)
    if errors:
        print(f"{len(errors)} batch(es) failed; run again for their runs", file=sys.stderr)
        return 1
    return 0
