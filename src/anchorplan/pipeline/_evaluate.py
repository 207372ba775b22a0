"""Evaluating one ranging group: ideal ranges → perturbation → positioning → fused positions.

Tag points are processed in chunks of at most ``chunk_size`` simulated ranges, so memory is
bounded by the chunk, not by the sweep; the counter-based random streams make the numbers
independent of the chunking.

With an environment that has walls or obstacles, or a device with range limits, each chunk's
ranges go through :func:`~anchorplan.ranging.ranges_through_walls` (added bias and σ of crossed
materials, stand-in devices, lost pairs as NaN); where nothing is crossed and nothing can be
lost, the perturbation runs alone, exactly as without an environment.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from anchorplan.environment import PathEffects
from anchorplan.positioning._mask import MIN_USABLE_3D
from anchorplan.pipeline._fusion import Fused, FusionFunction, SolveFunction
from anchorplan.ranging import ideal_ranges, ranges_through_walls, tag_keys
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


class _TrackDraw:
    """``perturb``'s signature for moving tags: the repeats are epochs along each tag point's track.

    The wall model calls its draw with a subset of a chunk's tags (those crossing a stand-in
    material); the tags' stream keys say which rows they are, so the tracks are those tags' own.
    """

    def __init__(self, anchor_positions: np.ndarray, tag_positions: np.ndarray, keys: np.ndarray, motion) -> None:
        self.anchor_positions, self.tag_positions, self.motion = anchor_positions, tag_positions, motion
        self.rows = {int(key): row for row, key in enumerate(keys)}

    def __call__(self, ideal: np.ndarray, device, n_repeats: int, keys: np.ndarray, bias_mode: str) -> np.ndarray:
        rows = np.fromiter((self.rows[int(key)] for key in keys), dtype=np.intp, count=len(keys))
        return track_ranges(self.anchor_positions, self.tag_positions[rows], device, n_repeats, keys, bias_mode,
                            self.motion)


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
    environment=None,
    stand_ins: tuple = (),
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
    environment : Environment, optional
        Walls and obstacles on the anchor–tag paths (``path_effects``); none: a clear box.
    stand_ins : tuple of DeviceModel
        Device models of the environment's calibrated NLOS conditions (``PathEffects.condition_device``
        indexes them).
    motion : TagMotion, optional
        Moving tags (``scenario.motion``): the repeats are epochs along each tag point's track,
        drawn by ``ranging._motion.track_ranges`` with the device's motion terms instead of
        ``perturb``; walls and obstacles are then taken at the track's centre, the tag point.
        None: static tags.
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
        keys = keys_all[start:stop]
        draw = perturb if motion is None else _TrackDraw(anchor_positions, tag_positions[start:stop], keys, motion)
        effects = None if environment is None else environment.path_effects(anchor_positions, tag_positions[start:stop])
        if (effects is None or effects.is_clear) and not device.has_range_limits:
            ranges = draw(ideal, device, n_repeats, keys, bias_mode)
        else:
            if effects is None:
                effects = PathEffects.none(*ideal.shape)
            ranges = ranges_through_walls(ideal, device, n_repeats, keys, bias_mode, effects, draw, stand_ins)
            # a tag with fewer usable anchors than a 3-D solve needs is a failed localization
            # whatever its ranges: no solver is asked to try
            unlocalizable = (~np.isnan(ranges).any(axis=1)).sum(axis=1) < MIN_USABLE_3D
            ranges[unlocalizable] = np.nan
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
