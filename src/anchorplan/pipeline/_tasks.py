"""Planned work: one task per simulated layout, as plain data an executor can ship anywhere.

A :class:`GroupTask` holds everything one ranging group needs — anchors, tag points, device,
repeats, its random-stream key, the (fusion, solver) pairs and the perturbation — and
:func:`run_task` turns it into a :class:`GroupOutcome`. Steps are module-level functions
(registered names resolve to them), so a task pickles for a process pool or a cluster; the
counter-based streams make its numbers independent of where and in which order it runs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from anchorplan.models._device import DeviceModel
from anchorplan.pipeline._evaluate import Evaluator, GroupOutcome, evaluate_group
from anchorplan.positioning import locate


@dataclass(frozen=True)
class SolveStep:
    """A solver bound to the run's start rule, bounds and options: ``step(anchors, ranges)``.

    A class rather than a closure so that a task holding it pickles.
    """

    solver: Callable[..., Any]
    name: str
    start: str
    bounds: np.ndarray | None
    options: dict[str, Any] = field(default_factory=dict)

    def __call__(self, anchor_positions: np.ndarray, ranges: np.ndarray):
        return locate(anchor_positions, ranges, solver=self.solver, initial=self.start, bounds=self.bounds,
                      full_output=True, **self.options)


@dataclass(frozen=True)
class GroupTask:
    """One unit of work: simulate one anchor layout for one ranging group.

    Attributes
    ----------
    index : int
        Position in the plan (results are combined in this order, never in completion order).
    group : int
        Ranging group it belongs to (several tasks share a group when a searched
        arrangement confirms several finalist placements of it).
    anchor_positions : (n_anchors, 3) array [m]
    tag_positions : (n_tags, 3) array [m]
    device : DeviceModel
    n_repeats : int
    key : numpy.uint64
        Random-stream key of the group: finalists of one group share it (common random numbers).
    evaluators : tuple of Evaluator
        The (fusion, solver) pairs applied to the same ranges.
    perturb : callable
        Perturbation step (Fig. 3).
    bias_mode : str
    chunk_size : int
        Most simulated ranges held at once.
    n_solves : int
        Position solves the task performs (for progress).
    finalist : int or None
        Rank (0 = best screened) of the searched placement this task confirms; None for a
        fixed arrangement.
    motion : TagMotion or None
        Moving tags (the scenario's ``motion``); None: static.
    """

    index: int
    group: int
    anchor_positions: np.ndarray
    tag_positions: np.ndarray
    device: DeviceModel
    n_repeats: int
    key: np.uint64
    evaluators: tuple[Evaluator, ...]
    perturb: Callable[..., np.ndarray]
    bias_mode: str
    chunk_size: int
    n_solves: int
    finalist: int | None = None
    motion: Any = None

    @property
    def outcome_keys(self) -> list[tuple[str, str]]:
        """The (fusion, solver) keys its outcome holds."""
        return [(e.fusion, e.solver) for e in self.evaluators]


def run_task(task: GroupTask, on_chunk: Callable[[int], None] | None = None, first_tag: int = 0) -> GroupOutcome:
    """Simulate one task (ideal ranges → perturbation → positioning → fusion).

    ``first_tag``: index of ``task.tag_positions[0]`` among the group's tag points, for a task
    that holds a slice of them (its numbers equal those rows of the whole task's).
    """
    return evaluate_group(
        task.anchor_positions, task.tag_positions, task.device, task.n_repeats, task.key,
        list(task.evaluators), task.perturb, task.bias_mode, task.chunk_size, on_chunk, first_tag, task.motion,
    )


def planned_solves(n_tags: int, n_repeats: int, fusions: tuple[str, ...] | list[str], n_solvers: int) -> int:
    """Position solves of one task: a solve per repeat for 'mean-position', one for the others."""
    return n_tags * sum(n_repeats if f == "mean-position" else 1 for f in fusions) * n_solvers
