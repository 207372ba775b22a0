"""Random subsets of a calibration data set, shaped like a quick site inspection.

A subset of N ranges is what a user with little time would measure: ``N // m`` measurement
points (distinct anchor–distance setups) chosen at random, and at each one a burst of ``m``
*consecutive* ranges starting at a random position (consecutive, not scattered, because that
is how a device delivers repeats — correlated ones included). A point with fewer than ``m``
ranges gives all it has; when N asks for more points than exist, every point is used and the
burst grows to ``N // n_points``.
"""

from __future__ import annotations

import numpy as np

DEFAULT_REPEATS_PER_POINT = 10


def draw_subset(
    groups: np.ndarray, n_ranges: int, repeats_per_point: int, rng: np.random.Generator
) -> np.ndarray:
    """Indices of a random inspection-like subset.

    Parameters
    ----------
    groups : (n,) int array
        Measurement point of each range (any ids); ranges of one point in measurement order.
    n_ranges : int
        Ranges wanted, N ≥ 1.
    repeats_per_point : int
        Burst length m ≥ 1.
    rng : numpy.random.Generator

    Returns
    -------
    (≤ N,) int array
        Row indices into the data set, sorted.
    """
    _, compact = np.unique(groups, return_inverse=True)
    compact = compact.ravel()
    order = np.argsort(compact, kind="stable")  # rows grouped by point, file order inside
    sizes = np.bincount(compact)
    starts = np.cumsum(sizes) - sizes
    n_points_total = sizes.size
    n_points = min(n_points_total, max(1, n_ranges // repeats_per_point))
    burst = max(repeats_per_point, n_ranges // n_points) if n_points == n_points_total else repeats_per_point
    # No point holds more than sizes.max() ranges, so a longer burst only pads the index table
    # (N = 10⁹ would allocate gigabytes); the draw and the rows chosen are the same.
    burst = min(burst, int(sizes.max()))
    chosen = rng.choice(n_points_total, size=n_points, replace=False)
    room = np.maximum(sizes[chosen] - burst, 0)
    offset = np.floor(rng.random(n_points) * (room + 1)).astype(np.int64)
    steps = np.arange(burst)
    positions = starts[chosen, None] + offset[:, None] + steps[None, :]
    valid = steps[None, :] < sizes[chosen, None]
    return np.sort(order[positions[valid]])
