"""A site as an environment: inside, bounds, anchor places, tag points, and what each path crosses."""

from __future__ import annotations

from functools import cached_property

import numpy as np
import shapely

from anchorplan._errors import InputError
from anchorplan.environment._base import Environment
from anchorplan.environment._geometry import KernelArrays, WallSegment, kernel_arrays, wall_segments
from anchorplan.environment._materials import Material
from anchorplan.environment._places import blocked, ceiling_places, ceilings, kept_out, tag_points, unique_rows, wall_places
from anchorplan.environment._site import Site
from anchorplan.environment._site_checks import plan_polygon
from anchorplan.models._device import DeviceModel


class SiteEnvironment(Environment):
    """The environment of a floor plan (:class:`Site`).

    Parameters
    ----------
    site : Site
        The validated plan; kept as :attr:`site` (for drawing).
    """

    def __init__(self, site: Site) -> None:
        self.site = site

    @cached_property
    def segments(self) -> list[WallSegment]:
        """Every straight wall piece, outer walls first."""
        return wall_segments(self.site)

    @cached_property
    def materials(self) -> tuple[Material, ...]:  # type: ignore[override]
        """The materials of the site's walls and obstacles, in order of first use."""
        known = self.site.all_materials
        names = [s.material for s in self.segments] + [o.material for o in self.site.obstacles]
        return tuple(known[name] for name in dict.fromkeys(names))

    @cached_property
    def stand_in_devices(self) -> tuple[DeviceModel, ...]:  # type: ignore[override]
        return tuple(m.device for m in self.materials if m.device is not None)

    @cached_property
    def _arrays(self) -> KernelArrays:
        index = {m.name: i for i, m in enumerate(self.materials)}
        return kernel_arrays(self.site, self.segments, index)

    @cached_property
    def _plan(self) -> shapely.Polygon:
        return plan_polygon(self.site)

    def _grown(self, tolerance: float) -> shapely.Polygon:
        # the plan widened by ``tolerance`` [m], built once per tolerance
        grown = self.__dict__.setdefault("_grown_plans", {})
        if tolerance not in grown:
            grown[tolerance] = self._plan.buffer(tolerance) if tolerance > 0 else shapely.Polygon(self._plan)
            shapely.prepare(grown[tolerance])
        return grown[tolerance]

    @property
    def bounds(self) -> np.ndarray:
        low_x, low_y, high_x, high_y = self._plan.bounds
        return np.array([[low_x, low_y, self.site.floor], [high_x, high_y, self.site.top]])

    def contains(self, points: np.ndarray, tolerance: float = 1e-9) -> np.ndarray:
        points = np.atleast_2d(np.asarray(points, float))
        shape = self._grown(tolerance)
        inside = shapely.intersects_xy(shape, points[:, 0], points[:, 1])
        return inside & (points[:, 2] >= self.site.floor - tolerance) & (points[:, 2] <= ceilings(self.site, points[:, :2]) + tolerance)

    def path_materials(self, anchor_positions: np.ndarray, tag_positions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        anchors = np.ascontiguousarray(np.atleast_2d(anchor_positions), float)
        tags = np.ascontiguousarray(np.atleast_2d(tag_positions), float)
        stands_in = np.array([m.device is not None for m in self.materials] or [False])[: len(self.materials)]
        # the kernel's module imports numba: loaded where a site is simulated, not where a
        # result holding a site is only read (a figure writer)
        from anchorplan.environment import _crossing

        return _crossing.path_materials(anchors, tags, *self._arrays.arguments(), len(self.materials), stands_in)

    def candidate_places(self):
        """Anchor places: wall faces, ceiling grid, explicit points; minus keep-out and blocked ones.

        Returns
        -------
        Candidates
            ``positions`` (n, 3) [m] and ``planes``: the surface of each, ``wall:<id>``
            (outer walls ``wall:outline.<i>``, ``wall:hole<j>.<i>``), ``ceiling`` or ``point``.
        """
        from anchorplan.pipeline._strategies import Candidates

        places = self.site.anchor_places
        blocks, labels = [], []
        for spec in places.walls:
            positions, names = wall_places(self.site, self.segments, spec)
            blocks.append(positions)
            labels.append(names)
        if places.ceiling is not None:
            grid = ceiling_places(self.site, places.ceiling.spacing, places.ceiling.drop)
            blocks.append(grid)
            labels.append(np.full(len(grid), "ceiling", dtype=object))
        positions = np.concatenate(blocks) if blocks else np.empty((0, 3))
        planes = np.concatenate(labels) if labels else np.empty(0, dtype=object)
        keep = ~blocked(self.site, self.segments, positions) & ~kept_out(self.site, positions)
        positions, planes = positions[keep], planes[keep]
        if places.points:
            # explicit places were checked when the site was built: they are all kept
            positions = np.concatenate([positions, np.asarray(places.points, float)])
            planes = np.concatenate([planes, np.full(len(places.points), "point", dtype=object)])
        first = unique_rows(positions)
        return Candidates(positions[first], planes[first])

    def tag_points(self) -> np.ndarray:
        """Tag points (n, 3) [m] of the site's tag regions (an :class:`InputError` when there are none)."""
        points = tag_points(self.site, self.segments)
        if not len(points):
            raise InputError("site.tag_regions", None, "hold no tag point: every grid point is off the plan, "
                             "inside a wall or obstacle, or above the ceiling (a finer spacing or other heights?)")
        return points

    def __repr__(self) -> str:
        return f"SiteEnvironment({len(self.segments)} wall pieces, {len(self.site.obstacles)} obstacles)"
