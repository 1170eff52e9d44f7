"""The scheduler side of a sweep (dask.distributed): the client, the tasks, their outcomes.

:func:`sweep_client` opens a LocalCluster of worker processes (one thread each; by default one
per core this process may run on) or connects to an existing scheduler. :func:`run_sweep`
submits one task per grid point with ``Client.map`` (and, for the rigid-body plot, one per
built-in insect) and collects them with ``as_completed``: a task that fails is an
:class:`Outcome` with its key and reason, and the others go on.

No ROS here or in the tasks (:mod:`insect_sim.sweep.task`); the workers import only the two
libraries and :mod:`insect_sim.dynamics`.
"""

from __future__ import annotations

import contextlib
import logging
import os
import uuid
from dataclasses import dataclass
from typing import Callable, Iterator

from insect_stability.sweep import BaseInsect, SweepPoint, SweepPointError

from .task import reference_point, run_point, run_reference

#: how long to wait for an existing scheduler to answer
CONNECT_TIMEOUT_S = 5.0


@dataclass(frozen=True)
class Outcome:
    """One finished task: ``result`` (run_point's dict) if it worked, else ``error``."""

    point: SweepPoint
    result: dict | None
    error: str | None

    @property
    def ok(self) -> bool:
        return self.error is None


def default_workers() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:          # not on Linux
        return os.cpu_count() or 1


@contextlib.contextmanager
def sweep_client(scheduler: str | None = None, workers: int | None = None) -> Iterator[tuple]:
    """``(client, description)``: a client of an existing scheduler (``scheduler`` = its
    address), or of a new LocalCluster of ``workers`` processes x 1 thread, closed on exit.

    Connecting to an unreachable scheduler raises ``OSError`` (a timeout included).
    """
    from distributed import Client, LocalCluster
    if scheduler is not None:
        client = Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S}s")
        try:
            n = len(client.scheduler_info(n_workers=-1).get("workers", {}))
            yield client, f"scheduler {scheduler} ({n} workers)"
        finally:
            client.close()
        return
    n = workers if workers is not None else default_workers()
    # processes, one thread each: the analysis holds the GIL, and a worker that dies takes
    # only its own task; the scheduler's HTTP server (no dashboard: bokeh is not installed)
    # on a free port, not on 8787 where another run may be;
    # the workers' logs silenced: a failed point is reported once, by run_sweep's caller
    with _local_worker_environment():
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.CRITICAL)
    with cluster, Client(cluster) as client:
        yield client, f"LocalCluster of {n} worker process{'es' if n != 1 else ''} x 1 thread"


#: distributed's default MALLOC_TRIM_THRESHOLD_=65536 for its workers (it returns freed memory
#: to the system early) makes the many small numpy arrays of a point's analysis cost about 1.5x
#: (measured here: 0.08 s -> 0.12 s a point in one process); the workers keep glibc's default
_WORKER_ENVIRONMENT = {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}


@contextlib.contextmanager
def _local_worker_environment():
    """The workers' environment as above; and this process's environment as it was (the nanny
    writes its pre-spawn variables, e.g. OMP_NUM_THREADS=1, into os.environ, where every later
    child of this process would inherit them)."""
    import dask
    before = dict(os.environ)
    try:
        with dask.config.set(_WORKER_ENVIRONMENT):
            yield
    finally:
        for key in set(os.environ) - set(before):
            del os.environ[key]
        os.environ.update(before)


def _reason(point: SweepPoint, future) -> str:
    """One line: why the task of ``point`` failed."""
    if future.status == "cancelled":
        return SweepPointError.at(point, "cancelled (the scheduler lost the task)").args[0]
    error = future.exception()
    if isinstance(error, SweepPointError):
        return str(error)
    return SweepPointError.at(point, f"{type(error).__name__}: {error}").args[0]


def run_sweep(client, base: BaseInsect, points: list[SweepPoint], identify: bool = False,
              references: tuple[str, ...] = (),
              on_done: Callable[[Outcome, int, int], None] | None = None
              ) -> tuple[list[Outcome], list[Outcome]]:
    """Run every point (and each reference insect, with the identification) on ``client``.

    ``on_done(outcome, done, total)`` is called as each task finishes, in completion order.
    Returns (outcomes of ``points`` in grid order, outcomes of ``references`` in their order).
    """
    from distributed import as_completed
    run_id = uuid.uuid4().hex[:12]      # task keys unique on a shared scheduler
    futures = client.map(run_point, points, base=base, identify=identify,
                         key=[f"insect-hover-sweep-{run_id}-{p.key}" for p in points])
    by_key = {future.key: point for point, future in zip(points, futures)}
    ref_points = [reference_point(name) for name in references]
    if references:
        ref_futures = client.map(run_reference, list(references),
                                 key=[f"insect-hover-sweep-{run_id}-{p.key}" for p in ref_points])
        by_key.update({future.key: point for point, future in zip(ref_points, ref_futures)})
        futures = futures + ref_futures
    total = len(futures)
    outcomes: dict[str, Outcome] = {}
    for done, future in enumerate(as_completed(futures), start=1):
        point = by_key[future.key]
        if future.status == "finished":
            outcome = Outcome(point, future.result(), None)
        else:
            outcome = Outcome(point, None, _reason(point, future))
        outcomes[point.key] = outcome
        future.release()
        if on_done is not None:
            on_done(outcome, done, total)
    return [outcomes[p.key] for p in points], [outcomes[p.key] for p in ref_points]
