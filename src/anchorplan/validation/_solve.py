"""Solving epochs with the experiment's solver, whatever anchors each epoch has.

Epochs that miss some anchors are solved with the anchors they have: the epochs are grouped by
their pattern of available anchors and each group is one batched call (a handful of calls,
never one per solve). An epoch with fewer than ``min_anchors`` ranges (3 planar, 4 in 3-D)
is not solved (NaN position).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from anchorplan.positioning import locate
from anchorplan.validation._planar_robust import PlanarObjective, planar_objective, planar_refine

MIN_ANCHORS_PLANAR = 3
MIN_ANCHORS_3D = 4


@dataclass(frozen=True)
class SolverSetup:
    """Everything a solve needs besides the ranges.

    Attributes
    ----------
    anchors : (K, 3) array [m]
    solver : str
        Registered solver name or plug-in.
    start : str
        Start method of ``locate`` ("linear" or "centroid").
    options : dict
        Solver options.
    bounds : (2, 3) array [m] or None
        Search box.
    tag_height : float or None
        Planar solve at this height when set.
    """

    anchors: np.ndarray
    solver: str
    start: str
    options: dict
    bounds: np.ndarray | None
    tag_height: float | None

    @property
    def min_anchors(self) -> int:
        """Fewest ranges an epoch needs to be solved."""
        return MIN_ANCHORS_PLANAR if self.tag_height is not None else MIN_ANCHORS_3D

    @property
    def planar_objective(self) -> PlanarObjective:
        """What the planar refinement minimises: the solver's loss, or its residual rejection."""
        return planar_objective(self.solver, self.options)


def _planar_box(anchors: np.ndarray, ranges: np.ndarray, bounds: np.ndarray | None, height: float) -> np.ndarray:
    """Box for the planar start solve: the domain, else every place the ranges can reach."""
    if bounds is not None:
        box = bounds.copy()
    else:
        reach = float(np.nanmax(ranges)) if np.isfinite(ranges).any() else 1.0
        box = np.stack([anchors.min(axis=0) - reach, anchors.max(axis=0) + reach])
    box[:, 2] = height
    return box


def _solve_complete(setup: SolverSetup, anchors: np.ndarray, ranges: np.ndarray) -> np.ndarray:
    if setup.tag_height is None:
        return locate(anchors, ranges, setup.solver, setup.start, bounds=setup.bounds, **setup.options)
    box = _planar_box(anchors, ranges, setup.bounds, setup.tag_height)
    # The experiment's solver, held at the tag height, gives the start; the planar
    # refinement then finds the true 2-D minimum of the same loss (see _planar, _planar_robust).
    start = locate(anchors, ranges, setup.solver, setup.start, bounds=box, **setup.options)
    start = np.where(np.isfinite(start), start, box.mean(axis=0))
    xy_bounds = None if setup.bounds is None else setup.bounds[:, :2]
    return planar_refine(anchors, ranges, setup.tag_height, start, xy_bounds, setup.planar_objective)


def solve_epochs(setup: SolverSetup, ranges: np.ndarray) -> np.ndarray:
    """Positions of every epoch from its ranges.

    Parameters
    ----------
    setup : SolverSetup
    ranges : (..., K) array [m]
        NaN where an anchor was not ranged.

    Returns
    -------
    (..., 3) array [m]
        NaN for epochs with fewer than ``setup.min_anchors`` ranges.
    """
    values = np.asarray(ranges, float)
    flat = values.reshape(-1, values.shape[-1])
    out = np.full((flat.shape[0], 3), np.nan)
    available = np.isfinite(flat)
    patterns, which = np.unique(available, axis=0, return_inverse=True)
    which = which.ravel()
    for index, pattern in enumerate(patterns):
        if pattern.sum() < setup.min_anchors:
            continue
        rows = np.flatnonzero(which == index)
        out[rows] = _solve_complete(setup, setup.anchors[pattern], np.ascontiguousarray(flat[np.ix_(rows, pattern)]))
    return out.reshape(values.shape[:-1] + (3,))


def position_errors(truth: np.ndarray, estimates: np.ndarray, planar: bool) -> np.ndarray:
    """Localization error ‖ε‖ [m] (eq. 1); horizontal only for a planar experiment."""
    difference = np.asarray(estimates, float) - np.asarray(truth, float)
    if planar:
        difference = difference[..., :2]
    return np.linalg.norm(difference, axis=-1)
