"""Shipping planned tasks to workers: pieces, submissions, and putting the outcomes back together.

A pool or a cluster wants units of work that are neither tiny (each submission costs pickling,
a round trip and scheduling, ≈ 1–10 ms) nor huge (a few huge ones leave workers idle at the
end, and a lost worker loses all of one). So the executors of :mod:`._executors_processes` and
:mod:`._executors_dask` do not submit :class:`GroupTask` objects one by one:

* a task costing more than ``1.5 × target`` is split into pieces of contiguous tag points
  (tag ``i`` of a group draws from ``tag_keys(group_key, i)`` wherever it is computed, so a
  piece's rows equal those of the whole task),
* consecutive small pieces are batched into one submission of about ``target``,

and :class:`Gatherer` puts each finished task back together from its pieces, reports progress
and the finished task, and returns the outcomes in plan order — never in completion order.

The cost of a task counts the anchor ranges its position solves and random draws touch:
``cost = (n_solves + n_tags · n_repeats) · n_anchors``; the target is
``clamp(total cost / (PIECES_PER_WORKER · workers), MIN_COST, MAX_COST)``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Callable, Sequence

import numpy as np

from anchorplan.pipeline._evaluate import GroupOutcome
from anchorplan.pipeline._tasks import GroupTask, run_task

#: Pieces aimed at per worker: enough to even out the last round (≤ 1/16 of a worker's share
#: idle at the end), few enough that the ≈ 1–10 ms per submission stays negligible.
PIECES_PER_WORKER = 16
#: Smallest submission [ranges]: ≈ 0.2 s of Levenberg–Marquardt on one core.
MIN_COST = 2_000_000
#: Largest piece [ranges]: ≈ 10 s of Levenberg–Marquardt on one core.
MAX_COST = 120_000_000


@dataclass(frozen=True)
class Piece:
    """A task, or a contiguous slice of its tag points, as shipped to a worker.

    Attributes
    ----------
    task : int
        Position of the task in the executor's ``tasks``.
    first_tag : int
        Index of the piece's first tag point among the task's.
    work : GroupTask
        The task restricted to its tags ``first_tag …`` (a slice of the tag array, so a
        piece ships only its own tags).
    """

    task: int
    first_tag: int
    work: GroupTask


@dataclass(frozen=True)
class Submission:
    """Pieces run one after another by one worker call (consecutive in plan order)."""

    number: int
    pieces: tuple[Piece, ...]

    @property
    def n_solves(self) -> int:
        """Position solves of the submission."""
        return sum(piece.work.n_solves for piece in self.pieces)


@dataclass(frozen=True)
class PieceResult:
    """What a worker sends back for one piece: its outcome and the seconds it took [s]."""

    task: int
    first_tag: int
    outcome: GroupOutcome
    seconds: float


def task_cost(task: GroupTask) -> int:
    """Work of a task [ranges]: ``(n_solves + n_tags · n_repeats) · n_anchors``."""
    return int((task.n_solves + len(task.tag_positions) * task.n_repeats) * len(task.anchor_positions))


def plan_submissions(tasks: Sequence[GroupTask], workers: int, target: int | None = None) -> list[Submission]:
    """Split big tasks and batch small ones into submissions of about ``target`` cost.

    Parameters
    ----------
    tasks : sequence of GroupTask
    workers : int
        Worker slots that will run them (sets the default target).
    target : int, optional
        Cost per submission [ranges]; default
        ``clamp(total / (PIECES_PER_WORKER · workers), MIN_COST, MAX_COST)``.
    """
    total = sum(task_cost(task) for task in tasks)
    if target is None:
        target = min(MAX_COST, max(MIN_COST, total // max(1, PIECES_PER_WORKER * workers)))
    target = max(1, int(target))
    pieces: list[tuple[Piece, int]] = []
    for position, task in enumerate(tasks):
        cost, n_tags = task_cost(task), len(task.tag_positions)
        parts = min(n_tags, max(1, round(cost / target))) if cost > 1.5 * target else 1
        bounds = np.linspace(0, n_tags, parts + 1).round().astype(int)
        for start, stop in zip(bounds[:-1], bounds[1:]):
            pieces.append((Piece(position, int(start), _slice(task, int(start), int(stop))), cost * (stop - start) // max(1, n_tags)))
    submissions: list[Submission] = []
    batch: list[Piece] = []
    batch_cost = 0
    for piece, cost in pieces:
        if batch and batch_cost + cost > target:
            submissions.append(Submission(len(submissions), tuple(batch)))
            batch, batch_cost = [], 0
        batch.append(piece)
        batch_cost += cost
    if batch:
        submissions.append(Submission(len(submissions), tuple(batch)))
    return submissions


def _slice(task: GroupTask, start: int, stop: int) -> GroupTask:
    """``task`` restricted to its tag points ``start:stop`` (the task itself when that is all)."""
    n_tags = len(task.tag_positions)
    if start == 0 and stop == n_tags:
        return task
    # n_solves is n_tags × (solves per tag), so the share is exact
    return replace(task, tag_positions=task.tag_positions[start:stop], n_solves=task.n_solves // n_tags * (stop - start))


def run_submission(submission: Submission, numba_threads: int | None = None) -> list[PieceResult]:
    """Run the pieces of one submission (on a worker); ``numba_threads`` caps the kernels' threads."""
    if numba_threads:
        import numba

        numba.set_num_threads(max(1, min(int(numba_threads), numba.config.NUMBA_NUM_THREADS)))
    results = []
    for piece in submission.pieces:
        started = time.perf_counter()
        outcome = run_task(piece.work, None, piece.first_tag)
        results.append(PieceResult(piece.task, piece.first_tag, outcome, time.perf_counter() - started))
    return results


def merge_pieces(task: GroupTask, parts: Sequence[tuple[int, GroupOutcome]]) -> GroupOutcome:
    """The outcome of ``task`` from its pieces' ``(first_tag, outcome)`` (any order).

    Positions are stacked in tag order, solve counts added; the beyond-σ-table fraction
    ``b / (n_tags · K)`` goes back to its integer count per piece (exact: ``round(fl(b/d)·d) = b``)
    so that the merged fraction is the same float as the whole task's.
    """
    parts = sorted(parts, key=lambda part: part[0])
    if len(parts) == 1:
        return parts[0][1]
    n_anchors = len(task.anchor_positions)
    keys = list(parts[0][1].positions)
    beyond = 0
    for _, outcome in parts:
        n_piece = len(next(iter(outcome.positions.values())))
        beyond += round(outcome.beyond_sigma_fraction * max(1, n_piece * n_anchors))
    return GroupOutcome(
        positions={key: np.concatenate([outcome.positions[key] for _, outcome in parts]) for key in keys},
        n_solves={key: sum(outcome.n_solves[key] for _, outcome in parts) for key in keys},
        n_nonconverged={key: sum(outcome.n_nonconverged[key] for _, outcome in parts) for key in keys},
        beyond_sigma_fraction=beyond / max(1, len(task.tag_positions) * n_anchors),
    )


@dataclass
class ExecutionStats:
    """How a run's work was shipped and how long it took.

    Attributes
    ----------
    submissions, pieces : int
        Worker calls made, and the pieces (whole tasks or tag slices) they ran.
    compute_seconds : float
        Seconds the workers spent inside the pieces, summed over pieces [s].
    wall_seconds : float
        From the executor's start (pool or cluster start-up included) to the last outcome [s].
    slots : int
        Worker slots that ran them.
    """

    submissions: int = 0
    pieces: int = 0
    compute_seconds: float = 0.0
    wall_seconds: float = 0.0
    slots: int = 1

    @property
    def overhead_seconds(self) -> float:
        """Wall time beyond a perfect split of the compute over the slots [s]:
        ``wall − compute / slots`` (start-up, shipping, scheduling, idle slots at the end)."""
        return self.wall_seconds - self.compute_seconds / max(1, self.slots)


@dataclass
class Gatherer:
    """Collect piece results as they arrive; hand back the outcomes in plan order.

    ``on_progress(n_solves)`` is called for each finished piece, ``on_done(task, outcome)`` for
    each task once all its pieces are in (in the parent, so a checkpoint saves it right away).
    """

    tasks: Sequence[GroupTask]
    submissions: Sequence[Submission]
    on_progress: Callable[[int], None] | None = None
    on_done: Callable[[GroupTask, GroupOutcome], None] | None = None
    stats: ExecutionStats = field(default_factory=ExecutionStats)
    started: float = field(default_factory=time.perf_counter)

    def __post_init__(self) -> None:
        self._expected = [0] * len(self.tasks)
        for submission in self.submissions:
            for piece in submission.pieces:
                self._expected[piece.task] += 1
        self._parts: dict[int, list[tuple[int, GroupOutcome]]] = {}
        self._done: dict[int, GroupOutcome] = {}
        self.stats.submissions = len(self.submissions)
        self.stats.pieces = sum(self._expected)

    def add(self, results: Sequence[PieceResult]) -> None:
        """Take one submission's results."""
        for result in results:
            parts = self._parts.setdefault(result.task, [])
            if any(first == result.first_tag for first, _ in parts) or result.task in self._done:
                continue  # a retried piece that had already arrived
            parts.append((result.first_tag, result.outcome))
            self.stats.compute_seconds += result.seconds
            task = self.tasks[result.task]
            if self.on_progress is not None:
                n_piece = len(next(iter(result.outcome.positions.values())))
                self.on_progress(task.n_solves // max(1, len(task.tag_positions)) * n_piece)
            if len(parts) == self._expected[result.task]:
                self._done[result.task] = merge_pieces(task, self._parts.pop(result.task))
                if self.on_done is not None:
                    self.on_done(task, self._done[result.task])

    @property
    def finished(self) -> int:
        """Tasks whose every piece has arrived (and been handed to ``on_done``)."""
        return len(self._done)

    def outcomes(self) -> list[GroupOutcome]:
        """The outcomes in the order of ``tasks`` (all must have arrived)."""
        self.stats.wall_seconds = time.perf_counter() - self.started
        missing = [self.tasks[i].index for i in range(len(self.tasks)) if i not in self._done]
        if missing:
            raise RuntimeError(f"no outcome came back for tasks {missing}")
        return [self._done[i] for i in range(len(self.tasks))]


def default_workers() -> int:
    """Worker processes when none are asked for: one per core."""
    import os

    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1))


def threads_per_worker(workers: int) -> int:
    """Numba threads for each of ``workers`` processes on this machine, so that they share its
    cores instead of each taking all of them."""
    return max(1, math.floor(default_workers() / max(1, workers)))
