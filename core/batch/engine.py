"""Running a batch's jobs on Dask: a LocalCluster of worker processes (one thread each, so memory
holds one take per worker), or the workers of a running scheduler."""

import importlib.util
import logging
import os
from pathlib import Path

from .inputs import BatchError

CONNECT_SECONDS = 30
"""How long to wait for a scheduler to answer and to have a worker."""

_INSTALL = "pip install 'dask[distributed]' (the README's make test sets it up in .venv/core)"


def cores():
    """The cores this process may use.

    Parameters
    ----------
    None

    Returns
    -------
    int
    """
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def execute(call, jobs, *, workers=None, scheduler=None):
    """Run ``call(job)`` for every job, yielding each job with its result as it finishes.

    Parameters
    ----------
    call : callable(Job) -> object
        Importable by the workers (a module-level function, partially applied).
    jobs : list of Job
    workers : int or None
        Worker processes of the local cluster; default :func:`cores`.
    scheduler : str or None
        A running scheduler's address: its workers run the jobs.

    Yields
    ------
    (Job, object, BaseException or None)
        The result, or None and the exception a worker raised (a bug, or a worker that died).

    Raises
    ------
    BatchError
        Without dask.distributed, an unreachable scheduler or one without workers, or workers that
        cannot import ``core``.
    """
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise BatchError(f"batch runs on Dask, which is not installed here: {_INSTALL}") from None
    with _client(Client, LocalCluster, workers, scheduler) as client:
        _check_workers(client, scheduler)
        futures = {client.submit(call, job, pure=False): job for job in jobs}
        for future in as_completed(futures):
            job = futures.pop(future)
            error = future.exception()
            yield job, (None if error else future.result()), error
            future.release()


class _client:
    """The Dask client, and the local cluster it owns, closed on leaving."""

    def __init__(self, Client, LocalCluster, workers, scheduler):
        if scheduler and workers is not None:
            raise BatchError("batch: --workers sizes the local cluster; with --scheduler the cluster's own "
                             "workers run the takes")
        if workers is not None and workers < 1:
            raise BatchError(f"batch: --workers takes a count of 1 or more, got {workers}")
        self.cluster = None
        try:
            if scheduler:
                self.client = Client(scheduler, timeout=CONNECT_SECONDS)
            else:
                self.cluster = LocalCluster(n_workers=workers or cores(), threads_per_worker=1, processes=True,
                                            dashboard_address=None, silence_logs=logging.ERROR)
                self.client = Client(self.cluster)
        except (OSError, TimeoutError) as exc:
            if self.cluster is not None:
                self.cluster.close()
            where = f"the Dask scheduler at {scheduler}" if scheduler else "a local Dask cluster"
            raise BatchError(f"batch: cannot reach {where}: {exc}") from None

    def __enter__(self):
        return self.client

    def __exit__(self, *exc):
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def _check_workers(client, scheduler):
    try:
        client.wait_for_workers(1, timeout=CONNECT_SECONDS)
    except TimeoutError:
        raise BatchError(f"batch: the Dask scheduler at {scheduler} has no worker (waited {CONNECT_SECONDS} s); "
                         "start some with: dask worker " + str(scheduler)) from None
    found = client.run(importlib.util.find_spec, "core.batch.job", on_error="return")
    try:
        found["the scheduler"] = client.run_on_scheduler(importlib.util.find_spec, "core.batch.job")
    except ImportError as exc:
        found["the scheduler"] = exc
    bad = {w: r for w, r in found.items() if r is None or isinstance(r, BaseException)}
    if bad:
        where, why = sorted(bad.items())[0]
        raise BatchError(f"batch: {', '.join(sorted(bad))} cannot import core (at {where}: {why or 'not found'}); "
                         "the scheduler and workers need the environment of this command: start them with "
                         f"PYTHONPATH={Path(__file__).resolve().parents[2]}")
