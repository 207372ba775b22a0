"""The ``processes`` executor: a local pool of worker processes (one machine, all its cores).

Workers are started with the ``spawn`` method: a forked child of a process whose numba
kernels have already started their thread pool can deadlock, and ``spawn`` behaves the same on
Linux, macOS and Windows. Each worker imports the package once, loads the cached numba kernels
(``cache=True``) on its first piece and keeps them for the rest of the run; its kernels use
``cores / workers`` threads so that the workers share the cores instead of each taking all.
Workers ignore Ctrl-C: the parent stops them, and keeps every task that had finished.
"""

from __future__ import annotations

import multiprocessing
import pickle
import signal
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Sequence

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


def _start_worker(numba_threads: int) -> None:
    """Worker start-up: leave Ctrl-C to the parent, share the cores."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    import numba

    numba.set_num_threads(max(1, min(numba_threads, numba.config.NUMBA_NUM_THREADS)))


class ProcessExecutor:
    """Run the planned tasks on a pool of local worker processes.

    Parameters
    ----------
    workers : int, optional
        Worker processes (default: one per core).
    batch_solves : int, optional
        Work per submission [ranges: (solves + draws) × anchors] (default: see :func:`plan_submissions`).
    numba_threads : int, optional
        Threads of each worker's numba kernels (default: cores / workers, at least 1).

    Attributes
    ----------
    stats : ExecutionStats
        Of the last run: submissions, compute and wall seconds.

    Each run starts its own pool and closes it; inside ``with ProcessExecutor(n) as executor:``
    one pool serves every run.
    """

    name = "processes"

    def __init__(self, workers: int | None = None, batch_solves: int | None = None,
                 numba_threads: int | None = None) -> None:
        self.workers = int(workers) if workers else default_workers()
        self.batch_solves = batch_solves
        self.numba_threads = numba_threads
        self.stats = ExecutionStats()
        self._pool: ProcessPoolExecutor | None = None

    def __enter__(self) -> "ProcessExecutor":
        """Keep one pool for every run inside the ``with`` block (workers start and warm once)."""
        self._pool = self._start(self.workers)
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Shut the kept pool down (no-op when none is kept)."""
        pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown(wait=True)

    def _start(self, slots: int) -> ProcessPoolExecutor:
        threads = self.numba_threads or threads_per_worker(slots)
        return ProcessPoolExecutor(max_workers=slots, mp_context=multiprocessing.get_context("spawn"),
                                   initializer=_start_worker, initargs=(threads,))

    def run(self, tasks: Sequence[GroupTask], on_progress=None, on_done=None) -> list[GroupOutcome]:
        """Outcomes of ``tasks`` in their order; ``on_done`` here, in the parent, as each finishes."""
        gather = Gatherer(tasks, plan_submissions(tasks, self.workers, self.batch_solves), on_progress, on_done)
        self.stats = gather.stats
        if not tasks:
            return []
        _check_pickles(gather.submissions[0])
        kept = self._pool is not None
        self.stats.slots = self.workers if kept else min(self.workers, len(gather.submissions))
        pool = self._pool if kept else self._start(self.stats.slots)
        workers: list = []
        try:
            pending = {pool.submit(run_submission, submission) for submission in gather.submissions}
            # held here: once the pool breaks, its manager thread may already have forgotten them
            workers = list((getattr(pool, "_processes", None) or {}).values())
            while pending:
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in finished:
                    gather.add(future.result())
        except BrokenProcessPool:
            ended = _exit_codes(workers)
            _stop(pool)
            self._pool = None
            raise RunError(f"a worker process ended abruptly ({_describe_exit(ended)}); "
                           f"{gather.finished} of {len(tasks)} tasks had finished") from None
        except BaseException:
            _stop(pool)
            self._pool = None  # a kept pool is gone too: the next run starts a fresh one
            raise
        if not kept:
            pool.shutdown(wait=True)
        return gather.outcomes()


def _check_pickles(submission) -> None:
    """Refuse, in one line, steps that cannot reach another process (a lambda, a local function)."""
    try:
        pickle.dumps(submission)
    except (pickle.PicklingError, AttributeError, TypeError) as exc:
        raise InputError("executor", "processes", f"the run's steps cannot be sent to worker processes ({exc}); "
                         "define custom steps as module-level functions, or use executor 'serial'") from None


#: How long a broken pool's workers are waited for, for their exit codes [s].
EXIT_CODE_WAIT = 2.0


def _exit_codes(workers: list) -> list[int]:
    """Exit codes of the workers that have ended (negative: the signal that ended them)."""
    # The pool's manager thread reaps its workers too, so a dead one's exit code may be set a
    # moment late: wait for them a little (the manager ends the rest of a broken pool anyway).
    deadline = time.monotonic() + EXIT_CODE_WAIT
    for process in workers:
        process.join(timeout=max(0.0, deadline - time.monotonic()))
    return [process.exitcode for process in workers if process.exitcode is not None]


def _describe_exit(codes: list[int]) -> str:
    """Why a worker ended, in words: ``SIGKILL`` is most often the out-of-memory killer."""
    killed = [-code for code in codes if code < 0]
    if signal.SIGKILL in killed:
        return ("killed by SIGKILL, most often the system's out-of-memory killer: use fewer --workers "
                "or a smaller simulation.chunk_size")
    if killed:
        return f"ended by signal {signal.Signals(killed[0]).name}"
    failed = [code for code in codes if code]
    return f"exit code {failed[0]}" if failed else "no exit code was reported"


def _stop(pool: ProcessPoolExecutor) -> None:
    """Stop a pool now: drop what has not started and end the workers (their pieces are lost;
    every finished task has already been handed on)."""
    # concurrent.futures has no public way to end busy workers before Python 3.14
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        if process.is_alive():
            process.terminate()
    for process in processes:
        process.join(timeout=10)
