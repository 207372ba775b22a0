"""The range cost ``Σ_k (‖p − a_k‖ − r_k)²``, batched and compiled."""

from __future__ import annotations

import numpy as np
from numba import njit, prange
from numpy.typing import ArrayLike

from anchorplan.positioning._validate import as_anchor_positions, as_ranges


@njit(cache=True)
def point_cost(x: float, y: float, z: float, anchors: np.ndarray, ranges_row: np.ndarray) -> float:
    """Cost at one point, summed over anchors in index order (the order scipy tests reproduce).

    ``anchors`` is ``(K, 3)`` [m], ``ranges_row`` is ``(K,)`` [m]; returns [m²]. A NaN range
    masks its anchor: its term is skipped, so the sum equals the one with that anchor deleted.
    """
    total = 0.0
    for k in range(anchors.shape[0]):
        if ranges_row[k] != ranges_row[k]:
            continue
        dx = x - anchors[k, 0]
        dy = y - anchors[k, 1]
        dz = z - anchors[k, 2]
        residual = np.sqrt(dx * dx + dy * dy + dz * dz) - ranges_row[k]
        total += residual * residual
    return total


@njit(parallel=True, cache=True)
def _cost_kernel(anchors, ranges, positions, out):
    for i in prange(ranges.shape[0]):
        out[i] = point_cost(positions[i, 0], positions[i, 1], positions[i, 2], anchors, ranges[i])


def range_cost(anchor_positions: ArrayLike, ranges: ArrayLike, positions: ArrayLike) -> np.ndarray:
    """Sum of squared range residuals at given positions.

    Parameters
    ----------
    anchor_positions : (n_anchors, 3) array [m]
        Anchor coordinates.
    ranges : (..., n_anchors) array [m]
        Measured ranges, any leading batch shape.
    positions : (..., 3) array [m]
        Candidate tag positions, broadcastable against the batch shape of ``ranges``.

    Returns
    -------
    (...) float64 array [m²]
        ``Σ_k (‖p − a_k‖ − r_k)²`` per problem over its non-NaN ranges (a NaN range masks
        that anchor; a row of NaN gives 0).
    """
    anchors = as_anchor_positions(anchor_positions)
    values = as_ranges(ranges, anchors.shape[0])
    points = np.asarray(positions, dtype=np.float64)
    if points.ndim < 1 or points.shape[-1] != 3:
        raise ValueError(f"positions must have shape (..., 3), got {points.shape}")
    batch_shape = np.broadcast_shapes(values.shape[:-1], points.shape[:-1])
    flat_ranges = np.ascontiguousarray(np.broadcast_to(values, batch_shape + values.shape[-1:])).reshape(
        -1, anchors.shape[0]
    )
    flat_points = np.ascontiguousarray(np.broadcast_to(points, batch_shape + (3,))).reshape(-1, 3)
    out = np.empty(flat_ranges.shape[0])
    _cost_kernel(anchors, flat_ranges, flat_points, out)
    return out.reshape(batch_shape)
