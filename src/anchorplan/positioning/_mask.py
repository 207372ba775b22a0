"""Masked anchors: a NaN range leaves its anchor out of that problem.

The compiled kernels skip a masked anchor's residual term by term (a mask check per residual).
The rules computed from the anchor set as a whole are applied per pattern of usable anchors, so
a masked problem gets exactly what it would get with those anchors deleted: the linear start
computes its pseudo-inverse once per pattern and solves every row, whatever its pattern, in one
parallel pass (``_start``); the centroid and the anchors' best-fit plane of the mirror restart
go through ``by_usable_pattern`` (one batched call per distinct pattern, at most ``2^K`` and
usually a handful, never one per problem). A problem with fewer usable ranges than the solve
needs (``required_anchors``) is unlocalizable.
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

    Returns
    -------
    (M, 3) float64 array
        Rows without NaN come from one call with all anchors (exactly as without masks); rows
        with NaN from one call per usable-anchor pattern; a row with no usable range is NaN.
    """
    if not has_nan(ranges):
        return rule(anchors, ranges, *rows)
    partial = np.isnan(ranges).any(axis=1)
    out = np.full((ranges.shape[0], 3), np.nan)
    complete = np.flatnonzero(~partial)
    if complete.size:
        out[complete] = rule(anchors, np.ascontiguousarray(ranges[complete]), *(r[complete] for r in rows))
    partial_rows = np.flatnonzero(partial)
    patterns, which = usable_patterns(~np.isnan(ranges[partial_rows]))
    for index, pattern in enumerate(patterns):
        if not pattern.any():
            continue
        members = partial_rows[which == index]
        subset = np.ascontiguousarray(ranges[np.ix_(members, pattern)])
        out[members] = rule(np.ascontiguousarray(anchors[pattern]), subset, *(r[members] for r in rows))
    return out


def usable_patterns(usable: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct rows of a mask, and which of them each row is.

    Parameters
    ----------
    usable : (M, K) bool array
        True where an anchor's range is usable.

    Returns
    -------
    patterns : (P, K) bool array
        The distinct rows, in no particular order.
    which : (M,) int64 array
        Row i equals ``patterns[which[i]]``.
    """
    n_anchors = usable.shape[1]
    packed = np.packbits(usable, axis=1, bitorder="little")
    if packed.shape[1] <= 8:
        # Up to 64 anchors a row is one 64-bit key: a sort of integers, not numpy's row-wise
        # unique (a sort of void records, ~40 × slower on 57 000 rows of 12).
        keys = np.zeros((usable.shape[0], 8), dtype=np.uint8)
        keys[:, : packed.shape[1]] = packed
        distinct, which = np.unique(keys.view(np.uint64).ravel(), return_inverse=True)
        packed_patterns = distinct.view(np.uint8).reshape(-1, 8)
    else:
        packed_patterns, which = np.unique(packed, axis=0, return_inverse=True)
    patterns = np.unpackbits(packed_patterns, axis=1, count=n_anchors, bitorder="little").astype(bool)
    return patterns, which.ravel().astype(np.int64)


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
