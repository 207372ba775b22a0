"""The ``dask`` executor: the planned tasks on a ``dask.distributed`` cluster.

Given a scheduler address (``tcp://host:8786``) it runs on that existing cluster; without one
it starts an embedded ``LocalCluster`` (worker processes on this machine, one thread each,
numba kernels using ``cores / workers`` threads) for the run and closes it afterwards. Each
submission is one Dask task (``pure=False``, its own key); Dask reruns the submissions of a
worker that dies on the others, and the outcomes are combined by task, in plan order, so
numbers do not depend on which worker ran what or when. Requires the optional extra:
``pip install "anchorplan[dask]"``.
"""

from __future__ import annotations

import contextlib
import logging
import time
import uuid
from typing import Any, Iterator, Sequence

from anchorplan._errors import InputError, RunError
from anchorplan.pipeline._evaluate import GroupOutcome
from anchorplan.pipeline._executors_work import (
    ExecutionStats,
    Gatherer,
    default_workers,
    plan_submissions,
    run_submission,
    threads_per_worker,
)
from anchorplan.pipeline._tasks import GroupTask

INSTALL_HINT = 'needs the optional packages dask and distributed: pip install "anchorplan[dask]"'


def import_distributed():
    """``distributed``, or a one-line InputError saying what to install."""
    try:
        import distributed
    except ImportError:
        raise InputError("executor", "dask", INSTALL_HINT) from None
    return distributed


class DaskExecutor:
    """Run the planned tasks on a Dask cluster.

    Parameters
    ----------
    scheduler : str, optional
        Address of a running scheduler (``tcp://10.0.0.5:8786``); default: an embedded
        ``LocalCluster`` started for the run.
    workers : int, optional
        Workers of the embedded cluster (default: one per core); not used with ``scheduler``.
    client : distributed.Client, optional
        A client to use as it is (neither started nor closed here); overrides ``scheduler``.
    batch_solves : int, optional
        Work per submission [ranges: (solves + draws) × anchors] (default: see :func:`plan_submissions`).
    numba_threads : int, optional
        Threads of the numba kernels in each Dask task; default cores / workers on the embedded
        cluster, the workers' own setting (``NUMBA_NUM_THREADS``) on a given one.

    Attributes
    ----------
    stats : ExecutionStats
        Of the last run.
    """

    name = "dask"

    def __init__(self, scheduler: str | None = None, workers: int | None = None, client: Any = None,
                 batch_solves: int | None = None, numba_threads: int | None = None) -> None:
        if client is None:
            import_distributed()  # refuse now, before any planning, when it is not installed
        self.scheduler = scheduler
        self.workers = int(workers) if workers else None
        self.client = client
        self.batch_solves = batch_solves
        self.numba_threads = numba_threads
        self.stats = ExecutionStats()

    @contextlib.contextmanager
    def _connect(self) -> Iterator[tuple[Any, int, int | None]]:
        """(client, worker slots, numba threads per task) for one run."""
        if self.client is not None:
            yield self.client, _slots(self.client), self.numba_threads
            return
        distributed = import_distributed()
        if self.scheduler is not None:
            try:
                client = distributed.Client(self.scheduler, set_as_default=False)
            except (OSError, ValueError, TypeError) as exc:  # unreachable, timed out, or a malformed address
                raise InputError("scheduler", self.scheduler, f"no Dask scheduler could be reached there ({exc})") from None
            with client:
                yield client, _slots(client), self.numba_threads
            return
        workers = self.workers or default_workers()
        with distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                      host="127.0.0.1", dashboard_address="127.0.0.1:0",
                                      silence_logs=logging.ERROR) as cluster, \
                distributed.Client(cluster, set_as_default=False) as client:
            client.register_plugin(_ignore_ctrl_c(distributed), name="anchorplan-ignore-ctrl-c")
            yield client, workers, self.numba_threads or threads_per_worker(workers)

    def run(self, tasks: Sequence[GroupTask], on_progress=None, on_done=None) -> list[GroupOutcome]:
        """Outcomes of ``tasks`` in their order; ``on_done`` here, in the client, as each finishes."""
        if not tasks:
            return []
        distributed = import_distributed()
        started = time.perf_counter()
        with self._connect() as (client, slots, threads):
            gather = Gatherer(tasks, plan_submissions(tasks, slots, self.batch_solves), on_progress, on_done,
                              started=started)
            self.stats = gather.stats
            self.stats.slots = slots
            run = uuid.uuid4().hex[:12]
            futures = [client.submit(run_submission, submission, threads, key=f"anchorplan-{run}-{submission.number}",
                                     pure=False) for submission in gather.submissions]
            try:
                for future in distributed.as_completed(futures, loop=client.loop):
                    gather.add(future.result())
            except distributed.KilledWorker as exc:
                client.cancel(futures)
                # the scheduler gave up on a piece after its workers died under it several times
                raise RunError(f"Dask workers kept dying while running a piece ({exc}); often a worker "
                               "out of memory: more memory per worker, or a smaller simulation.chunk_size; "
                               f"{gather.finished} of {len(tasks)} tasks had finished") from None
            except BaseException:
                client.cancel(futures)
                raise
        return gather.outcomes()


def _ignore_ctrl_c(distributed):
    """A worker plugin that leaves Ctrl-C to the client: the embedded cluster's workers share
    its terminal, and would otherwise each print a traceback while the client shuts them down.
    (Defined here so that importing this module does not need ``distributed``; it ships by value.)"""

    class IgnoreCtrlC(distributed.WorkerPlugin):
        def setup(self, worker) -> None:
            import signal
            import threading

            if threading.current_thread() is threading.main_thread():
                signal.signal(signal.SIGINT, signal.SIG_IGN)

    return IgnoreCtrlC()


def _slots(client: Any) -> int:
    """Worker threads of the cluster behind ``client`` (at least 1)."""
    workers = client.scheduler_info().get("workers", {})
    return max(1, sum(int(info.get("nthreads", 1)) for info in workers.values()))
