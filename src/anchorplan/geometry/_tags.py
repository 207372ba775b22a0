"""Tag points: the discretised localization region (paper Fig. 2, initialization)."""

from __future__ import annotations

from typing import Literal

import numpy as np

GridLayout = Literal["cell-centres", "inclusive", "interior"]


def grid_axis(low: float, high: float, count: int, layout: GridLayout) -> np.ndarray:
    """``count`` coordinates [m] on [low, high]: cell centres, end points included, or excluded.

    ``"interior"`` is ``linspace(low, high, count + 2)`` without its two end points: spacing
    ``(high − low) / (count + 1)``, the first and last point one spacing inside the walls.
    """
    if layout == "interior":
        return np.linspace(low, high, count + 2)[1:-1]
    if layout == "cell-centres":
        step = (high - low) / count
        return low + step * (np.arange(count) + 0.5)
    if count == 1:
        return np.array([(low + high) / 2.0])
    return np.linspace(low, high, count)


def tag_grid(
    region_min: np.ndarray,
    region_max: np.ndarray,
    counts: tuple[int, int, int],
    layout: GridLayout = "cell-centres",
) -> np.ndarray:
    """Uniform grid of tag points over a box region, x varying slowest.

    ``"cell-centres"`` splits each axis into ``count`` equal cells and takes their centres
    (a 15 m axis with 6 points gives 1.25, 3.75, …, 13.75 m), so no tag sits on a wall where
    anchors may be; ``"inclusive"`` spaces ``count`` points from edge to edge; ``"interior"``
    spaces them equally with the walls as the (excluded) end points (15 m, 6 points: 2.14,
    4.29, …, 12.86 m).

    Returns
    -------
    tag_positions : (prod(counts), 3) array [m]
    """
    axes = [grid_axis(region_min[i], region_max[i], counts[i], layout) for i in range(3)]
    grid = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.ravel() for g in grid], axis=-1)


def spacing_counts(region_min: np.ndarray, region_max: np.ndarray, spacing: float,
                   layout: GridLayout = "cell-centres") -> np.ndarray:
    """Points per axis for a target spacing [m], as floats (3,) [-] (at least one per axis).

    Floats, so that a tiny spacing is measured (possibly as ``inf``) before anything is allocated.
    """
    lengths = np.asarray(region_max, float) - np.asarray(region_min, float)
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        steps = np.round(lengths / spacing)
    offset = {"cell-centres": 0.0, "interior": -1.0}.get(layout, 1.0)
    return np.maximum(1.0, steps + offset)


def counts_from_spacing(region_min: np.ndarray, region_max: np.ndarray, spacing: float,
                        layout: GridLayout = "cell-centres") -> tuple[int, int, int]:
    """Points per axis for a target spacing [m] (at least one per axis)."""
    return tuple(int(c) for c in spacing_counts(region_min, region_max, spacing, layout))  # type: ignore[return-value]
