"""Faces of the box domain that may hold anchors, and regular candidate grids on them."""

from __future__ import annotations

import numpy as np

AXES = "xyz"

#: plane name -> (normal axis index, which face: 0 = min, 1 = max)
PLANES: dict[str, tuple[int, int]] = {
    "x-min": (0, 0),
    "x-max": (0, 1),
    "y-min": (1, 0),
    "y-max": (1, 1),
    "floor": (2, 0),
    "ceiling": (2, 1),
}

WALLS: tuple[str, ...] = ("y-min", "x-max", "y-max", "x-min")


def in_plane_axes(plane: str) -> tuple[str, str]:
    """The two axis names spanning ``plane`` (``"x-min"`` → ``("y", "z")``)."""
    normal, _ = PLANES[plane]
    first, second = (axis for i, axis in enumerate(AXES) if i != normal)
    return first, second


def plane_coordinate(plane: str, domain_min: np.ndarray, domain_max: np.ndarray) -> float:
    """Coordinate [m] of ``plane`` along its normal axis."""
    normal, side = PLANES[plane]
    return float((domain_min, domain_max)[side][normal])


def plane_grid_counts(
    plane: str,
    domain_min: np.ndarray,
    domain_max: np.ndarray,
    extent: dict[str, tuple[float, float]] | None = None,
    counts: tuple[int, int] | None = None,
    spacing: float | None = None,
) -> tuple[float, float]:
    """Points of :func:`plane_grid` along its two in-plane axes, as floats [-].

    Floats, so that an absurd spacing (1e-300 m) is measured — possibly as ``inf`` — and can be
    refused before anything is allocated. Parameters as :func:`plane_grid`.
    """
    extent = extent or {}
    numbers = []
    for i, axis in enumerate(in_plane_axes(plane)):
        index = AXES.index(axis)
        low, high = extent.get(axis, (domain_min[index], domain_max[index]))
        if counts is not None:
            numbers.append(float(counts[i]) if counts[i] < 1e300 else float("inf"))
        else:
            with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
                numbers.append(float(np.round((high - low) / (spacing or 1.0))) + 1.0)
    return numbers[0], numbers[1]


def plane_grid(
    plane: str,
    domain_min: np.ndarray,
    domain_max: np.ndarray,
    extent: dict[str, tuple[float, float]] | None = None,
    counts: tuple[int, int] | None = None,
    spacing: float | None = None,
) -> np.ndarray:
    """Regular grid of candidate anchor points on a rectangular area of one face.

    Parameters
    ----------
    plane : str
        One of :data:`PLANES`.
    domain_min, domain_max : (3,) arrays [m]
        Corners of the box domain.
    extent : dict, optional
        ``{axis: (low, high)}`` [m] for the plane's in-plane axes; a missing axis spans the
        whole face.
    counts : (2,) ints, optional
        Points along the two in-plane axes (in :func:`in_plane_axes` order), edges included.
    spacing : float, optional
        Target spacing [m] when ``counts`` is not given; each axis gets
        ``round(length / spacing) + 1`` points, edges included. Default 1 m.

    Returns
    -------
    points : (n_points, 3) array [m]
    """
    domain_min, domain_max = np.asarray(domain_min, float), np.asarray(domain_max, float)
    extent = extent or {}
    axes = in_plane_axes(plane)
    lines = []
    numbers = plane_grid_counts(plane, domain_min, domain_max, extent, counts, spacing)
    for i, axis in enumerate(axes):
        index = AXES.index(axis)
        low, high = extent.get(axis, (domain_min[index], domain_max[index]))
        n = int(numbers[i])
        lines.append(np.linspace(low, high, n) if n > 1 else np.array([(low + high) / 2.0]))
    u, v = np.meshgrid(lines[0], lines[1], indexing="ij")
    points = np.empty((u.size, 3))
    normal, _ = PLANES[plane]
    points[:, normal] = plane_coordinate(plane, domain_min, domain_max)
    points[:, AXES.index(axes[0])] = u.ravel()
    points[:, AXES.index(axes[1])] = v.ravel()
    return points


def on_plane(points: np.ndarray, plane: str, domain_min: np.ndarray, domain_max: np.ndarray,
             tolerance: float = 1e-9) -> np.ndarray:
    """Whether each point (n, 3) [m] lies on ``plane`` of the domain."""
    normal, _ = PLANES[plane]
    coordinate = plane_coordinate(plane, np.asarray(domain_min), np.asarray(domain_max))
    return np.abs(np.asarray(points)[:, normal] - coordinate) <= tolerance
