"""Points on a site: ceilings over the plan, anchor places on wall faces and the ceiling, tag grids."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import shapely
from shapely.geometry import Polygon

from anchorplan.environment._geometry import WallSegment, slab
from anchorplan.environment._site_checks import PLAN_TOLERANCE, plan_polygon
from anchorplan.geometry import grid_axis

if TYPE_CHECKING:
    from anchorplan.environment._site import Site, WallPlaces


def ceilings(site: "Site", xy: np.ndarray) -> np.ndarray:
    """Ceiling height z [m] above each plan point (n, 2) [m]: its room's, else the site's.

    Where rooms overlap the first listed wins.
    """
    xy = np.asarray(xy, float).reshape(-1, 2)
    heights = np.full(len(xy), site.ceiling_of(None))
    placed = np.zeros(len(xy), bool)
    for room in site.rooms:
        inside = shapely.intersects_xy(Polygon(room.polygon).buffer(PLAN_TOLERANCE), xy[:, 0], xy[:, 1]) & ~placed
        heights[inside] = site.ceiling_of(room)
        placed |= inside
    return heights


def blocked(site: "Site", segments: list[WallSegment], points: np.ndarray) -> np.ndarray:
    """Whether each point (n, 3) [m] is off the plan, outside floor–ceiling, or inside a wall or obstacle.

    A point on a wall's face is not inside it (faces are where anchors go).
    """
    points = np.asarray(points, float).reshape(-1, 3)
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    near_plan = plan_polygon(site).buffer(PLAN_TOLERANCE)
    bad = ~shapely.intersects_xy(near_plan, x, y)
    bad |= (z < site.floor - PLAN_TOLERANCE) | (z > ceilings(site, points[:, :2]) + PLAN_TOLERANCE)
    for segment in segments:
        # shrunk by the tolerance, so that the wall's own faces stay outside
        core = slab(segment).buffer(-PLAN_TOLERANCE, join_style="mitre")
        if not core.is_empty:
            bad |= shapely.intersects_xy(core, x, y) & (z >= segment.z[0]) & (z <= segment.z[1])
    for obstacle in site.obstacles:
        bad |= shapely.contains_xy(Polygon(obstacle.polygon), x, y) & (z > obstacle.z[0]) & (z < obstacle.z[1])
    return bad


def kept_out(site: "Site", points: np.ndarray) -> np.ndarray:
    """Whether each point (n, 3) [m] lies in a keep-out zone."""
    points = np.asarray(points, float).reshape(-1, 3)
    out = np.zeros(len(points), bool)
    for zone in site.keep_out:
        low, high = zone.z if zone.z is not None else (-np.inf, np.inf)
        out |= shapely.intersects_xy(Polygon(zone.polygon), points[:, 0], points[:, 1]) & (points[:, 2] >= low) & (points[:, 2] <= high)
    return out


def _along(a: np.ndarray, b: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    # points from a to b at about ``spacing``, both ends included, and their distances from a [m]
    length = float(np.linalg.norm(b - a))
    count = max(1, int(np.round(length / spacing)))
    s = np.linspace(0.0, length, count + 1)
    return a + (s / length)[:, None] * (b - a) if length > 0 else a[None, :], s


def _in_opening(segment: WallSegment, s: np.ndarray, z: float) -> np.ndarray:
    rows = segment.openings
    if not len(rows):
        return np.zeros(len(s), bool)
    return ((s[:, None] >= rows[:, 0]) & (s[:, None] <= rows[:, 1]) & (z >= rows[:, 2]) & (z <= rows[:, 3])).any(axis=1)


def _chosen(spec: "WallPlaces", segment: WallSegment) -> bool:
    if spec.walls == "all":
        return segment.mountable
    if spec.walls == "outer":
        return segment.outer
    if spec.walls == "interior":
        return not segment.outer and segment.mountable
    return segment.label in spec.walls


def wall_places(site: "Site", segments: list[WallSegment], spec: "WallPlaces") -> tuple[np.ndarray, np.ndarray]:
    """Anchor places on the faces of the walls ``spec`` names: positions (n, 3) [m] and labels.

    Outer walls give their inner face, interior walls both faces, each sampled from end to end at
    about ``spec.spacing``; places in openings, off the plan or inside another wall are dropped.
    """
    blocks, labels = [], []
    for segment in segments:
        if not _chosen(spec, segment):
            continue
        a, b = np.asarray(segment.a), np.asarray(segment.b)
        length = float(np.linalg.norm(b - a))
        direction = (b - a) / length
        normal = np.array([-direction[1], direction[0]])
        sides, start, end = (1.0, -1.0), 0.0, length
        if segment.outer:
            sides, (start, end) = (segment.inner_side,), segment.face
            # a reflex corner pushes the face past the centre line's end: keep to the wall
            start, end = max(start, 0.0), min(end, length)
            if end < start:
                continue
        line, s = _along(a + start * direction, a + end * direction, spec.spacing)
        s = s + start
        for side in sides:
            face = line + side * segment.half * normal
            for z in spec.heights:
                if not segment.z[0] <= z <= segment.z[1]:
                    continue
                keep = ~_in_opening(segment, s, z)
                points = np.column_stack([face[keep], np.full(int(keep.sum()), z)])
                blocks.append(points)
                labels.append(np.full(len(points), f"wall:{segment.label}", dtype=object))
    if not blocks:
        return np.empty((0, 3)), np.empty(0, dtype=object)
    return np.concatenate(blocks), np.concatenate(labels)


def _plan_grid(shape, spacing: float) -> np.ndarray:
    # cell centres of the shape's bounding box at about ``spacing`` (n, 2) [m]
    low_x, low_y, high_x, high_y = shape.bounds
    xs = grid_axis(low_x, high_x, max(1, int(np.round((high_x - low_x) / spacing))), "cell-centres")
    ys = grid_axis(low_y, high_y, max(1, int(np.round((high_y - low_y) / spacing))), "cell-centres")
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    return np.column_stack([gx.ravel(), gy.ravel()])


def ceiling_places(site: "Site", spacing: float, drop: float) -> np.ndarray:
    """Anchor places on the ceiling grid (n, 3) [m], ``drop`` below each point's ceiling."""
    grid = _plan_grid(plan_polygon(site), spacing)
    return np.column_stack([grid, ceilings(site, grid) - drop])


def tag_points(site: "Site", segments: list[WallSegment]) -> np.ndarray:
    """Tag points of every tag region (n, 3) [m]: grid points in the region at each height,
    outside walls and obstacles and below the ceiling; duplicates dropped, order kept."""
    plan = plan_polygon(site)
    blocks = []
    for region in site.tag_regions:
        shape = plan if region.polygon is None else Polygon(region.polygon).intersection(plan)
        if shape.is_empty:
            continue
        grid = _plan_grid(shape, region.spacing)
        grid = grid[shapely.intersects_xy(shape, grid[:, 0], grid[:, 1])]
        for z in region.heights:
            points = np.column_stack([grid, np.full(len(grid), z)])
            blocks.append(points[~blocked(site, segments, points)])
    points = np.concatenate(blocks) if blocks else np.empty((0, 3))
    return points[unique_rows(points)]


def unique_rows(points: np.ndarray) -> np.ndarray:
    """Indices of the first of each group of equal rows (to 1e-9 m), in order."""
    _, first = np.unique(np.round(points, 9), axis=0, return_index=True)
    return np.sort(first)


