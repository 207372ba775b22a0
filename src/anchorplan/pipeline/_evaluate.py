"""Evaluating one ranging group: ideal ranges → perturbation → positioning → fused positions.

Tag points are processed in chunks of at most ``chunk_size`` simulated ranges, so memory is
bounded by the chunk, not by the sweep; the counter-based random streams make the numbers
independent of the chunking.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from anchorplan.pipeline._fusion import Fused, FusionFunction, SolveFunction
from anchorplan.ranging import ideal_ranges, tag_keys
from anchorplan.ranging._motion import track_ranges

PerturbFunction = Callable[..., np.ndarray]


@dataclass(frozen=True)
class Evaluator:
    """One (fusion, solver) pair to apply to a group's ranges."""

    fusion: str
    solver: str
    fuse: FusionFunction
    solve: SolveFunction


@dataclass
class GroupOutcome:
    """Fused positions of every tag point for each (fusion, solver) of a group."""

    positions: dict[tuple[str, str], np.ndarray]
    n_solves: dict[tuple[str, str], int]
    n_nonconverged: dict[tuple[str, str], int]
    beyond_sigma_fraction: float
    extra: dict[str, float] = field(default_factory=dict)


def evaluate_group(
    anchor_positions: np.ndarray,
    tag_positions: np.ndarray,
    device,
    n_repeats: int,
    group_key: np.uint64,
    evaluators: list[Evaluator],
    perturb: PerturbFunction,
    bias_mode: str,
    chunk_size: int,
    on_chunk: Callable[[int], None] | None = None,
    first_tag: int = 0,
    motion=None,
) -> GroupOutcome:
    """Simulate one ranging group over all tag points and fuse with every evaluator.

    Parameters
    ----------
    anchor_positions : (n_anchors, 3) array [m]
    tag_positions : (n_tags, 3) array [m]
    device : DeviceModel
    n_repeats : int
    group_key : uint64
        Random-stream key of the group (from the run's SeedSequence).
    evaluators : list of Evaluator
    perturb : callable
        ``perturb(ideal (T, K), device, n_repeats, keys (T,), bias_mode) -> (T, R, K)``.
    bias_mode : str
    chunk_size : int
        Most simulated ranges (tags × repeats × anchors) held at once.
    on_chunk : callable, optional
        Called with the number of position solves finished after each chunk.
    first_tag : int
        Index of ``tag_positions[0]`` in the group's tag points: a slice of a group's tags
        draws the same numbers as the whole group does for those tags (tag ``i`` uses
        ``tag_keys(group_key, first_tag + i)``), so a group can be split across workers.
    motion : TagMotion, optional
        Moving tags (``scenario.motion``): the repeats are epochs along each tag point's track,
        drawn by ``ranging._motion.track_ranges`` with the device's motion terms instead of
        ``perturb``. None: static tags.
    """
    n_tags, n_anchors = len(tag_positions), len(anchor_positions)
    tags_per_chunk = max(1, chunk_size // max(1, n_repeats * n_anchors))
    keys_all = tag_keys(group_key, first_tag + np.arange(n_tags))
    out = {(e.fusion, e.solver): np.empty((n_tags, 3)) for e in evaluators}
    solves = {(e.fusion, e.solver): 0 for e in evaluators}
    failed = {(e.fusion, e.solver): 0 for e in evaluators}
    beyond = 0
    for start in range(0, n_tags, tags_per_chunk):
        stop = min(n_tags, start + tags_per_chunk)
        ideal = ideal_ranges(anchor_positions, tag_positions[start:stop])
        beyond += int((ideal > device.max_modelled_range).sum())
        if motion is None:
            ranges = perturb(ideal, device, n_repeats, keys_all[start:stop], bias_mode)
        else:
            ranges = track_ranges(anchor_positions, tag_positions[start:stop], device, n_repeats,
                                  keys_all[start:stop], bias_mode, motion)
        done = 0
        for evaluator in evaluators:
            fused: Fused = evaluator.fuse(anchor_positions, ranges, evaluator.solve)
            key = (evaluator.fusion, evaluator.solver)
            out[key][start:stop] = fused.positions
            solves[key] += fused.n_solves
            failed[key] += fused.n_nonconverged
            done += fused.n_solves
        if on_chunk is not None:
            on_chunk(done)
    return GroupOutcome(out, solves, failed, beyond / max(1, n_tags * n_anchors))
