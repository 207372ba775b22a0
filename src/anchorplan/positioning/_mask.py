"""Masked anchors: a NaN range leaves its anchor out of that problem.

The compiled kernels skip a masked anchor's residual term by term (a mask check per residual);
the rules computed from the anchor set as a whole (the linear start's pseudo-inverse, the
centroid, the anchors' best-fit plane of the mirror restart) are applied per pattern of usable
anchors (``by_usable_pattern``: one batched call per distinct pattern, at most ``2^K`` and
usually a handful, never one per problem), so a masked problem gets exactly what it would get
with those anchors deleted. A problem with fewer usable ranges than the solve needs
(``required_anchors``) is unlocalizable.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numba import njit

MIN_USABLE_3D = 4
"""Usable (non-NaN) ranges a 3-D solve needs; fewer leave the position undetermined (unlocalizable)."""
MIN_USABLE_PLANAR = 3
"""Usable ranges a planar solve needs (bounds that pin one coordinate, ``min == max``)."""


def required_anchors(bounds: np.ndarray | None) -> int:
    """Fewest usable ranges a solve needs: 3 when ``bounds`` pin a coordinate (a planar solve), else 4.

    Parameters
    ----------
    bounds : (2, 3) array [m] or None
        The search box (min corner, max corner).

    Returns
    -------
    int
        ``MIN_USABLE_PLANAR`` or ``MIN_USABLE_3D``.
    """
    if bounds is not None and bool(np.any(bounds[0] == bounds[1])):
        return MIN_USABLE_PLANAR
    return MIN_USABLE_3D


def unlocalizable_mask(ranges: np.ndarray, bounds: np.ndarray | None) -> np.ndarray:
    """Problems with fewer usable (non-NaN) ranges than ``required_anchors(bounds)``.

    Parameters
    ----------
    ranges : (..., n_anchors) array [m]
        NaN marks a missing range (a masked anchor).
    bounds : (2, 3) array [m] or None

    Returns
    -------
    (...) bool array
    """
    return np.count_nonzero(~np.isnan(ranges), axis=-1) < required_anchors(bounds)


def by_usable_pattern(
    anchors: np.ndarray,
    ranges: np.ndarray,
    rule: Callable[..., np.ndarray],
    *rows: np.ndarray,
    complete_answer: np.ndarray | None = None,
) -> np.ndarray:
    """``rule(anchors, ranges, *rows)`` per problem, on its usable (non-NaN) anchors only.

    Parameters
    ----------
    anchors : (K, 3) array [m]
    ranges : (M, K) array [m]
        NaN masks an anchor.
    rule : callable
        ``rule(anchors (K', 3), ranges (M', K'), *rows (M', ...)) -> (M', 3)``, row by row
        (a row's answer must not depend on the others in its call).
    *rows : (M, ...) arrays
        Per-problem inputs passed along (e.g. positions to mirror).
    complete_answer : (M, 3) array, optional
        ``rule`` already applied to every row with all anchors, for a rule whose answer is NaN
        exactly where a range is NaN (the linear start): the NaN rows are the masked ones, and
        no separate scan of the ranges is needed.

    Returns
    -------
    (M, 3) float64 array
        Rows without NaN come from one call with all anchors (exactly as without masks); rows
        with NaN from one call per usable-anchor pattern; a row with no usable range is NaN.
    """
    if complete_answer is not None:
        partial = np.isnan(complete_answer[:, 0])
        if not partial.any():
            return complete_answer
        out = complete_answer.copy()
        out[partial] = np.nan
    else:
        if not has_nan(ranges):
            return rule(anchors, ranges, *rows)
        partial = np.isnan(ranges).any(axis=1)
        out = np.full((ranges.shape[0], 3), np.nan)
        complete = np.flatnonzero(~partial)
        if complete.size:
            out[complete] = rule(anchors, np.ascontiguousarray(ranges[complete]), *(r[complete] for r in rows))
    usable = ~np.isnan(ranges)
    partial_rows = np.flatnonzero(partial)
    patterns, which = np.unique(usable[partial_rows], axis=0, return_inverse=True)
    which = which.ravel()
    for index, pattern in enumerate(patterns):
        if not pattern.any():
            continue
        members = partial_rows[which == index]
        subset = np.ascontiguousarray(ranges[np.ix_(members, pattern)])
        out[members] = rule(np.ascontiguousarray(anchors[pattern]), subset, *(r[members] for r in rows))
    return out


@njit(cache=True)
def usable_count(ranges: np.ndarray, i: int) -> int:
    """Non-NaN ranges of problem i (compiled; the kernels' unlocalizable test)."""
    count = 0
    for k in range(ranges.shape[1]):
        count += ranges[i, k] == ranges[i, k]
    return count


@njit(cache=True)
def write_unlocalizable(i, positions, converged, iterations, costs, unlocalizable):
    """A kernel's answer for an unlocalizable problem i: NaN position and cost, not converged, 0 iterations."""
    positions[i, 0] = np.nan
    positions[i, 1] = np.nan
    positions[i, 2] = np.nan
    converged[i] = False
    iterations[i] = 0
    costs[i] = np.nan
    unlocalizable[i] = True


def has_nan(values: np.ndarray) -> bool:
    """Whether any value is NaN; one vectorised sum (the values are finite or NaN, never ±inf)."""
    return bool(np.isnan(np.sum(values)))
