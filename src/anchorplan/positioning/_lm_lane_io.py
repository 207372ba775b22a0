"""Problems into SIMD lanes and back: the LM lane kernel's load, store and per-launch constants.

Shared by ``_lm_lanes._lm_kernel`` and ``_score_pass`` (which takes a least-squares solve through
the same phases), so both load a problem bit for bit alike. Inlined into their kernels.
"""

# ruff: noqa: FURB136 (the lane loops spell min/max as explicit selects, see _lm_layout)
from __future__ import annotations

import numpy as np
from numba import njit

from anchorplan.positioning._lm_layout import _LCOST, _LCOUNT, _LEXTENT, _LFRESH, _LRADIUS, _LSTATUS, _LUSABLE, _LX, _LY, _LZ
from anchorplan.positioning._lsq_common import (
    BLOCK,
    bounding_box_diagonal,
    CONVERGED,
    FASTMATH,
    largest_norm,
    RUNNING,
    TRUST_RADIUS,
    usable_anchors,
)


@njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def _kernel_constants(ax, ay, az, low, high, has_bounds):
    """The anchors' largest ‖a_k‖ [m], Δ₀ [m], and the box corners as scalars [m] (±inf without a box)."""
    anchor_extent = largest_norm(ax, ay, az)
    # Coincident anchors: Δ₀ = 1 m (a zero Δ would stop every problem at its start; an infinite
    # one would make the cap's Δ / (det Δ) a NaN).
    diagonal = bounding_box_diagonal(ax, ay, az) if ax.shape[0] > 0 else 0.0
    initial_radius = TRUST_RADIUS * diagonal if diagonal > 0.0 else 1.0
    # Box corners as scalars (no loads from another array in the lane loops); ±inf without a box,
    # which makes the start clipping below a no-op.
    lo0 = low[0] if has_bounds else -np.inf
    lo1 = low[1] if has_bounds else -np.inf
    lo2 = low[2] if has_bounds else -np.inf
    hi0 = high[0] if has_bounds else np.inf
    hi1 = high[1] if has_bounds else np.inf
    hi2 = high[2] if has_bounds else np.inf
    return anchor_extent, initial_radius, lo0, lo1, lo2, hi0, hi1, hi2


@njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def _load_lane(state, lane_ranges, j, i, ranges, initial, ax, ay, az, lo0, lo1, lo2, hi0, hi1, hi2, anchor_extent,
               initial_radius):
    """Put problem i into lane j as a fresh lane: its start clipped into the box, its ranges, and Δ₀,
    the cost-noise extent and anchor count of its usable anchors (those of the whole set without NaN)."""
    state[_LX + j] = min(max(initial[i, 0], lo0), hi0)
    state[_LY + j] = min(max(initial[i, 1], lo1), hi1)
    state[_LZ + j] = min(max(initial[i, 2], lo2), hi2)
    state[_LFRESH + j] = 1.0
    state[_LSTATUS + j] = RUNNING
    n_anchors = ranges.shape[1]
    usable = 0
    for k in range(n_anchors):
        lane_ranges[k * BLOCK + j] = ranges[i, k]
        usable += ranges[i, k] == ranges[i, k]
    if usable == n_anchors:
        state[_LEXTENT + j] = anchor_extent
        state[_LRADIUS + j] = initial_radius
    else:
        # The same functions on the usable anchors: the deleted-anchor solve's values.
        ux, uy, uz = usable_anchors(ax, ay, az, ranges, i)
        masked_diagonal = bounding_box_diagonal(ux, uy, uz)
        state[_LEXTENT + j] = largest_norm(ux, uy, uz)
        state[_LRADIUS + j] = TRUST_RADIUS * masked_diagonal if masked_diagonal > 0.0 else 1.0
    state[_LUSABLE + j] = float(usable)


@njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def _store_lane(state, j, i, positions, converged, iterations, costs):
    """Write lane j's answer (a lane that has stopped) as problem i's."""
    positions[i, 0] = state[_LX + j]
    positions[i, 1] = state[_LY + j]
    positions[i, 2] = state[_LZ + j]
    converged[i] = state[_LSTATUS + j] == CONVERGED
    iterations[i] = int(state[_LCOUNT + j])
    costs[i] = state[_LCOST + j]
