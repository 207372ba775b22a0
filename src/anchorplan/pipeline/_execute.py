"""Executors: run planned tasks and hand back their outcomes in plan order.

An executor is any object with ``run(tasks, on_progress=None, on_done=None) -> list`` that
returns one :class:`~anchorplan.pipeline._evaluate.GroupOutcome` per task, in the order of
``tasks`` whatever order they finished in. :class:`SerialExecutor` runs them here, one after
another; :class:`CheckpointedExecutor` wraps any executor so that each finished task is saved
as it completes and a rerun computes only what is missing. :func:`make_executor` builds one by
name — ``serial``, ``processes`` (a local pool, :mod:`._executors_processes`) or ``dask`` (a
``dask.distributed`` cluster, :mod:`._executors_dask`) — for ``--executor`` and
``design(executor=...)``.
"""

from __future__ import annotations

from typing import Callable, Protocol, Sequence

from anchorplan._errors import InputError
from anchorplan.pipeline._checkpoint import Checkpoint
from anchorplan.pipeline._evaluate import GroupOutcome
from anchorplan.pipeline._tasks import GroupTask, run_task

ProgressStep = Callable[[int], None]
DoneCallback = Callable[[GroupTask, GroupOutcome], None]


class Executor(Protocol):
    """What the design run needs from an executor."""

    def run(self, tasks: Sequence[GroupTask], on_progress: ProgressStep | None = None,
            on_done: DoneCallback | None = None) -> list[GroupOutcome]:
        """Outcomes of ``tasks`` in their order; ``on_progress(n_solves)`` as work finishes,
        ``on_done(task, outcome)`` once per finished task."""
        ...


class SerialExecutor:
    """Run every task in this process, in plan order."""

    def run(self, tasks: Sequence[GroupTask], on_progress: ProgressStep | None = None,
            on_done: DoneCallback | None = None) -> list[GroupOutcome]:
        outcomes = []
        for task in tasks:
            outcome = run_task(task, on_progress)
            if on_done is not None:
                on_done(task, outcome)
            outcomes.append(outcome)
        return outcomes


class CheckpointedExecutor:
    """Any executor, with each finished task saved to (and reloaded from) a checkpoint.

    Parameters
    ----------
    inner : Executor
        Runs the tasks the checkpoint does not hold.
    store : Checkpoint
        Folder of finished tasks under the run's fingerprint.
    """

    def __init__(self, inner: Executor, store: Checkpoint) -> None:
        self.inner = inner
        self.store = store

    def run(self, tasks: Sequence[GroupTask], on_progress: ProgressStep | None = None,
            on_done: DoneCallback | None = None) -> list[GroupOutcome]:
        found: dict[int, GroupOutcome] = {}
        for task in tasks:
            cached = self.store.load(task.index, task.outcome_keys, len(task.tag_positions))
            if cached is not None:
                found[task.index] = cached
                if on_progress is not None:
                    on_progress(task.n_solves)
                if on_done is not None:
                    on_done(task, cached)
        missing = [task for task in tasks if task.index not in found]

        def save(task: GroupTask, outcome: GroupOutcome) -> None:
            self.store.save(task.index, outcome)
            if on_done is not None:
                on_done(task, outcome)

        computed = dict(zip((t.index for t in missing), self.inner.run(missing, on_progress, save)))
        return [found[t.index] if t.index in found else computed[t.index] for t in tasks]


#: Executors by name (``--executor``).
EXECUTORS = ("serial", "processes", "dask")


def make_executor(name: str = "serial", workers: int | None = None, scheduler: str | None = None) -> Executor:
    """The executor called ``name`` (one of :data:`EXECUTORS`).

    Parameters
    ----------
    name : str
        ``"serial"`` (this process), ``"processes"`` (a local pool) or ``"dask"``.
    workers : int, optional
        Worker processes of ``processes`` or of dask's embedded ``LocalCluster`` (default:
        one per core); refused for ``serial``.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``); only with ``dask``.
    """
    if name not in EXECUTORS:
        raise InputError("executor", name, f"unknown executor; valid names are: {', '.join(EXECUTORS)}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise InputError("workers", workers, "must be a whole number ≥ 1")
    if workers is not None and name == "serial":
        raise InputError("workers", workers, "only with executor 'processes' or 'dask' (serial runs here)")
    if scheduler is not None and name != "dask":
        raise InputError("scheduler", scheduler, "only with executor 'dask'")
    if scheduler is not None and workers is not None:
        raise InputError("workers", workers, "sets the size of the embedded cluster; with a scheduler "
                         "address the cluster's own workers run the tasks")
    if name == "serial":
        return SerialExecutor()
    if name == "processes":
        from anchorplan.pipeline._executors_processes import ProcessExecutor

        return ProcessExecutor(workers)
    from anchorplan.pipeline._executors_dask import DaskExecutor

    return DaskExecutor(scheduler, workers)
