"""Where a box scenario localizes: the domain box, the tag region and the candidate anchor places."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

# the submodules, not the package: anchorplan.environment imports the models first (import cycle)
from anchorplan.environment._base import BoxEnvironment
from anchorplan.geometry import WALLS, in_plane_axes
from anchorplan.models._types import Coordinate, Frozen, Integer, Point, PositiveMetres


class Domain(Frozen):
    """The localization domain: an axis-aligned box."""

    size: tuple[PositiveMetres, PositiveMetres, PositiveMetres] = Field(
        description="Box size along x, y, z [m]; each > 0."
    )
    origin: Point = Field(default=(0.0, 0.0, 0.0), description="Corner with the smallest x, y, z [m].")

    @property
    def minimum(self) -> np.ndarray:
        """Corner with the smallest coordinates (3,) [m]."""
        return np.asarray(self.origin, float)

    @property
    def maximum(self) -> np.ndarray:
        """Corner with the largest coordinates (3,) [m]."""
        return self.minimum + np.asarray(self.size, float)

    @property
    def environment(self) -> BoxEnvironment:
        """The box as an environment (nothing inside it to cross)."""
        return BoxEnvironment(self.minimum, self.maximum)

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) array [m]: minimum and maximum corners."""
        return self.environment.bounds

    def contains(self, points: np.ndarray, tolerance: float = 1e-9) -> np.ndarray:
        """Whether each point (n, 3) [m] is inside the box (faces included)."""
        return self.environment.contains(points, tolerance)


class TagRegion(Frozen):
    """Where tags are localized: a uniform grid over a sub-box, or explicit points."""

    minimum: Point | None = Field(default=None, description="Region corner, smallest x, y, z [m]; default: the domain's.")
    maximum: Point | None = Field(default=None, description="Region corner, largest x, y, z [m]; default: the domain's.")
    counts: tuple[Integer, Integer, Integer] | None = Field(default=None, description="Grid points along x, y, z [-], each ≥ 1.")
    spacing: PositiveMetres | None = Field(default=None, description="Target grid spacing [m], used when counts is not given.")
    layout: Literal["cell-centres", "inclusive", "interior"] = Field(
        default="cell-centres",
        description="'cell-centres': centres of equal cells (no tag on a wall); 'inclusive': edge to edge; "
        "'interior': equally spaced with the walls as excluded end points.",
    )
    points: tuple[Point, ...] | None = Field(default=None, description="Explicit tag points [m]; replaces the grid.")

    @field_validator("counts")
    @classmethod
    def _positive_counts(cls, counts: tuple[int, int, int] | None) -> tuple[int, int, int] | None:
        if counts is not None and min(counts) < 1:
            raise ValueError("every count must be ≥ 1")
        return counts

    @model_validator(mode="after")
    def _one_definition(self) -> "TagRegion":
        if self.points is not None and (self.counts or self.spacing):
            raise ValueError("give either points or a grid (counts / spacing), not both")
        if self.points is not None and len(self.points) == 0:
            raise ValueError("points is empty")
        return self


class PlaneArea(Frozen):
    """A rectangular area of one face of the domain with a regular grid of candidate anchor places."""

    plane: Literal["x-min", "x-max", "y-min", "y-max", "floor", "ceiling"] = Field(
        description="Face of the box: the walls x-min, x-max, y-min, y-max; floor (z-min) and ceiling "
        "(z-max) only where anchors may be mounted there."
    )
    extent: dict[Literal["x", "y", "z"], tuple[Coordinate, Coordinate]] = Field(
        default_factory=dict,
        description="{axis: [low, high]} [m] for the face's two in-plane axes; a missing axis spans the face.",
    )
    counts: tuple[Integer, Integer] | None = Field(
        default=None, description="Grid points along the two in-plane axes (x before y before z) [-], edges included."
    )
    spacing: PositiveMetres | None = Field(default=None, description="Target grid spacing [m] when counts is not given (default 1 m).")

    @model_validator(mode="after")
    def _axes_of_plane(self) -> "PlaneArea":
        allowed = in_plane_axes(self.plane)
        for axis, (low, high) in self.extent.items():
            if axis not in allowed:
                raise ValueError(f"axis {axis!r} is not in plane {self.plane} (its axes are {allowed[0]}, {allowed[1]})")
            if high < low:
                raise ValueError(f"extent {axis}: high {high} is below low {low}")
        if self.counts is not None and min(self.counts) < 1:
            raise ValueError("counts must be ≥ 1")
        return self


def _default_areas() -> tuple[PlaneArea, ...]:
    return tuple(PlaneArea(plane=wall) for wall in WALLS)  # type: ignore[arg-type]


class AnchorPlaces(Frozen):
    """The places anchors may be mounted: grids on areas of faces, and explicit points."""

    areas: tuple[PlaneArea, ...] = Field(
        default_factory=_default_areas,
        description="Areas of faces with candidate grids; default the four walls, 1 m spacing.",
    )
    points: tuple[Point, ...] = Field(default=(), description="Further explicit candidate places [m].")
