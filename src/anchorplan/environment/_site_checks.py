"""Geometry checks of a :class:`~anchorplan.environment.Site`: each problem one field error."""

from __future__ import annotations

import re
from typing import TYPE_CHECKING, Sequence

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon
from shapely.validation import explain_validity

from anchorplan._errors import InputError

if TYPE_CHECKING:
    from anchorplan.environment._site import Site

#: How far a wall or place may stray outside the plan and still count as on it [m]: walls meet
#: the outer walls' centre line, and coordinates come rounded from drawings.
PLAN_TOLERANCE = 1e-6


def polygon(points: Sequence[Sequence[float]], field: str, holes: Sequence[Sequence[Sequence[float]]] = ()) -> Polygon:
    """A valid shapely polygon of ``points`` [m], or an :class:`InputError` on ``field``."""
    shape = Polygon(points, holes)
    if not shape.is_valid:
        raise InputError(field, None, f"is not a simple polygon: {explain_validity(shape)}")
    if shape.area <= 0.0:
        raise InputError(field, None, "encloses no area")
    return shape


def plan_polygon(site: "Site") -> Polygon:
    """The plan: the outline less its holes [m]."""
    return polygon(site.outline, "site.outline", site.holes)


def check_site(site: "Site") -> None:
    """Raise an :class:`InputError` for the first problem of ``site``'s geometry."""
    for index, hole in enumerate(site.holes):
        polygon(hole, f"site.holes[{index}]")
    plan = plan_polygon(site)
    near_plan = plan.buffer(PLAN_TOLERANCE)
    _check_materials(site)
    _check_outer_openings(site)
    top = site.top
    for index, room in enumerate(site.rooms):
        shape = polygon(room.polygon, f"site.rooms[{index}].polygon")
        if not near_plan.covers(shape):
            raise InputError(f"site.rooms[{index}].polygon", None, "reaches outside the plan's outline")
    ids = site.wall_ids
    for index, wall in enumerate(site.walls):
        field = f"site.walls[{index}]"
        if ids[index] in ids[:index] or re.fullmatch(r"(outline|hole\d+)\.\d+", ids[index]):
            raise InputError(f"{field}.id", ids[index], "names another wall (ids are unique; 'outline.<i>' and 'hole<j>.<i>' name outer walls)")
        line = np.asarray(wall.points, float)
        steps = np.linalg.norm(np.diff(line, axis=0), axis=1)
        if (steps <= 0.0).any():
            raise InputError(f"{field}.points", None, f"point {int(np.argmax(steps <= 0.0)) + 1} repeats the one before it")
        if not near_plan.covers(LineString(line)):
            raise InputError(f"{field}.points", [list(p) for p in wall.points][:4], "the wall leaves the plan's outline")
        if wall.z is not None:
            _check_heights(wall.z, f"{field}.z", site.floor, top)
        for number, opening in enumerate(wall.openings):
            _check_opening(site, opening, float(steps.sum()), wall.z, f"{field}.openings[{number}]")
    for index, obstacle in enumerate(site.obstacles):
        field = f"site.obstacles[{index}]"
        shape = polygon(obstacle.polygon, f"{field}.polygon")
        if not near_plan.covers(shape):
            raise InputError(f"{field}.polygon", None, "reaches outside the plan's outline")
        _check_heights(obstacle.z, f"{field}.z", site.floor, top)
    for index, region in enumerate(site.tag_regions):
        field = f"site.tag_regions[{index}]"
        if region.polygon is not None and not polygon(region.polygon, f"{field}.polygon").intersects(plan):
            raise InputError(f"{field}.polygon", None, "does not overlap the plan")
        _check_levels(region.heights, f"{field}.heights", site.floor, top)
    for index, zone in enumerate(site.keep_out):
        polygon(zone.polygon, f"site.keep_out[{index}].polygon")
    _check_places(site, plan, near_plan, top)


def _check_materials(site: "Site") -> None:
    known = site.all_materials
    uses = [("site.outer_walls.material", site.outer_walls.material)]
    uses += [(f"site.walls[{i}].material", wall.material) for i, wall in enumerate(site.walls)]
    uses += [(f"site.obstacles[{i}].material", obstacle.material) for i, obstacle in enumerate(site.obstacles)]
    for field, name in uses:
        if name not in known:
            raise InputError(field, name, f"unknown material; known: {', '.join(sorted(known))} (or define it under site.materials)")


def _check_outer_openings(site: "Site") -> None:
    ring = np.asarray(site.outline, float)
    lengths = np.linalg.norm(np.roll(ring, -1, axis=0) - ring, axis=1)
    for edge, openings in site.outer_walls.openings.items():
        if not 0 <= edge < len(ring):
            raise InputError(f"site.outer_walls.openings.{edge}", edge, f"no such outline edge (the outline has {len(ring)}: 0 to {len(ring) - 1})")
        for number, opening in enumerate(openings):
            _check_opening(site, opening, float(lengths[edge]), None, f"site.outer_walls.openings.{edge}[{number}]")


def _check_opening(site: "Site", opening, wall_length: float, wall_z, field: str) -> None:
    end = opening.position + opening.width
    if end > wall_length + PLAN_TOLERANCE:
        raise InputError(f"{field}.width", opening.width,
                         f"the opening runs to {end:g} m along a wall {wall_length:g} m long")
    low, high = site.opening_heights(opening)
    wall_low, wall_high = wall_z if wall_z is not None else (site.floor, site.top)
    if high <= wall_low or low >= wall_high:
        raise InputError(f"{field}.z", [low, high], f"outside the wall's heights [{wall_low:g}, {wall_high:g}] m")


def _check_heights(z: tuple[float, float], field: str, floor: float, top: float) -> None:
    if z[1] <= floor or z[0] >= top:
        raise InputError(field, list(z), f"outside the site's heights [{floor:g}, {top:g}] m (floor to highest ceiling)")


def _check_levels(levels: Sequence[float], field: str, floor: float, top: float) -> None:
    for number, level in enumerate(levels):
        if not floor <= level <= top:
            raise InputError(f"{field}[{number}]", level, f"outside the site's heights [{floor:g}, {top:g}] m")


def _check_places(site: "Site", plan: Polygon, near_plan: Polygon, top: float) -> None:
    places = site.anchor_places
    known = set(site.wall_ids) | {f"outline.{i}" for i in range(len(site.outline))}
    for index, spec in enumerate(places.walls):
        if not isinstance(spec.walls, str):
            for name in spec.walls:
                if name not in known:
                    raise InputError(f"site.anchor_places.walls[{index}].walls", name,
                                     "no wall has this id ('outline.<i>' names outline edge i)")
        _check_levels(spec.heights, f"site.anchor_places.walls[{index}].heights", site.floor, top)
    if not places.points:
        return
    points = np.asarray(places.points, float)
    from anchorplan.environment._places import ceilings

    inside = shapely.intersects_xy(near_plan, points[:, 0], points[:, 1])
    heights = ceilings(site, points[:, :2])
    for index, point in enumerate(points):
        field = f"site.anchor_places.points[{index}]"
        if not inside[index]:
            raise InputError(field, list(places.points[index]), "outside the plan's outline")
        if not site.floor - PLAN_TOLERANCE <= point[2] <= heights[index] + PLAN_TOLERANCE:
            raise InputError(field, list(places.points[index]), f"below the floor or above the ceiling ({heights[index]:g} m)")
        for number, obstacle in enumerate(site.obstacles):
            if Polygon(obstacle.polygon).contains(Point(point[:2])) and obstacle.z[0] < point[2] < obstacle.z[1]:
                raise InputError(field, list(places.points[index]), f"inside obstacle {obstacle.id or f'o{number}'} (site.obstacles[{number}])")
        for number, zone in enumerate(site.keep_out):
            low, high = zone.z if zone.z is not None else (-np.inf, np.inf)
            if Polygon(zone.polygon).intersects(Point(point[:2])) and low <= point[2] <= high:
                raise InputError(field, list(places.points[index]), f"inside keep-out zone site.keep_out[{number}]")
