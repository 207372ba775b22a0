"""Mirror restarts for weak (near-coplanar) anchor geometries.

With coplanar anchors the range cost is symmetric about the anchors' plane, and with
near-coplanar anchors (all on the walls at similar heights, or all on the ceiling) the mirror
image of the true position across the best-fit plane stays a local minimum. Restarting from the
mirror image of the first solution and keeping the lower cost removes most of those wrong-basin
answers, at about twice the cost.

Rule of thumb (measured in ``benchmarks/solvers.py``): worth it when
``anchor_flatness(anchors) < MULTISTART_FLATNESS`` (smallest over largest singular value of the
centred anchor matrix). Wall-mounted layouts in a 15 × 15 × 3 m room have flatness 0.03–0.15;
there a single Levenberg–Marquardt start lands in the mirror basin for up to ~1.5 % of the
problems (about as often as scipy's Nelder–Mead) and the restart brings that to 0 for about
twice the time. Well spread 3-D layouts (flatness ≳ 0.3) gain nothing.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from anchorplan.positioning._mask import by_usable_pattern
from anchorplan.positioning._result import LocateResult
from anchorplan.positioning._start import anchor_plane

MULTISTART_FLATNESS = 0.2


def mirror_across_anchor_plane(
    anchor_positions: ArrayLike, positions: ArrayLike, bounds: np.ndarray | None = None
) -> np.ndarray:
    """Mirror images of positions across the anchors' best-fit plane.

    Parameters
    ----------
    anchor_positions : (n_anchors, 3) array [m]
    positions : (..., 3) array [m]
    bounds : (2, 3) array [m], optional
        The mirrored points are clipped into this box.

    Returns
    -------
    (..., 3) float64 array [m]
    """
    plane = anchor_plane(anchor_positions)
    points = np.asarray(positions, dtype=np.float64)
    normal = plane.axes[2]
    offsets = points - plane.centroid
    # Written out term by term, not ``offsets @ normal``: BLAS picks another kernel (and another
    # rounding) for a single point than for a batch, and results must not depend on batching.
    heights = offsets[..., 0] * normal[0] + offsets[..., 1] * normal[1] + offsets[..., 2] * normal[2]
    mirrored = points - 2.0 * heights[..., None] * normal
    if bounds is not None:
        mirrored = np.clip(mirrored, bounds[0], bounds[1])
    return np.ascontiguousarray(mirrored)


def keep_lower_cost(first: LocateResult, second: LocateResult) -> LocateResult:
    """Per problem, the result with the lower cost (ties and NaN keep ``first``).

    Iterations are the sum of both runs (the work spent); ``converged`` is the kept run's.
    """
    take_second = second.cost < first.cost
    return LocateResult(
        positions=np.where(take_second[:, None], second.positions, first.positions),
        converged=np.where(take_second, second.converged, first.converged),
        iterations=np.where((first.iterations < 0) | (second.iterations < 0), -1, first.iterations + second.iterations),
        cost=np.where(take_second, second.cost, first.cost),
        unlocalizable=first.unlocalizable,
    )


def mirror_multistart(
    solver: Callable[..., LocateResult],
    anchor_positions: np.ndarray,
    ranges: np.ndarray,
    initial: np.ndarray,
    bounds: np.ndarray | None = None,
    **options: Any,
) -> LocateResult:
    """Run ``solver`` from ``initial`` and from the mirror image of its answer; keep the better.

    Works with any solver that follows the contract, e.g. ``resolve_solver("nelder-mead")``.

    Parameters
    ----------
    solver : callable
        ``solver(anchor_positions, ranges, initial, bounds, **options) -> LocateResult``.
    anchor_positions : (K, 3) array [m]
    ranges : (M, K) array [m]
    initial : (M, 3) array [m]
    bounds : (2, 3) array [m], optional
    **options
        Passed to both runs.

    Returns
    -------
    LocateResult
        Flat ``(M,)`` result; iterations count both runs.
    """
    first = solver(anchor_positions, ranges, initial, bounds, **options)
    # Each problem is mirrored across the plane of its usable anchors (NaN ranges mask anchors);
    # fewer than three span no plane (and localize nothing): their answer is kept as it is.
    restart = by_usable_pattern(
        np.asarray(anchor_positions, dtype=np.float64),
        np.asarray(ranges, dtype=np.float64),
        lambda anchors, _, positions: (mirror_across_anchor_plane(anchors, positions, bounds)
                                       if len(anchors) >= 3 else positions),
        first.positions,
    )
    # A NaN first answer (NaN ranges) gives a NaN restart; keep the original start there.
    restart = np.where(np.isfinite(restart), restart, initial)
    second = solver(anchor_positions, ranges, restart, bounds, **options)
    return keep_lower_cost(first, second)
