"""Geometry: the box domain, anchor planes and candidate grids, tag grids, weak-geometry checks."""

from anchorplan.geometry._checks import are_coplanar, outside_hull, planarity
from anchorplan.geometry._planes import PLANES, WALLS, in_plane_axes, on_plane, plane_grid, plane_grid_counts
from anchorplan.geometry._tags import counts_from_spacing, grid_axis, spacing_counts, tag_grid

__all__ = [
    "PLANES",
    "WALLS",
    "are_coplanar",
    "counts_from_spacing",
    "grid_axis",
    "in_plane_axes",
    "on_plane",
    "outside_hull",
    "planarity",
    "plane_grid",
    "plane_grid_counts",
    "spacing_counts",
    "tag_grid",
]
