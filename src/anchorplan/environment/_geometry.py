"""A site's walls and obstacles as the flat arrays the crossing kernel reads."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon

if TYPE_CHECKING:
    from anchorplan.environment._site import Opening, Site


@dataclass(frozen=True)
class WallSegment:
    """One straight piece of a wall: centre line, half thickness, heights, openings along it.

    ``openings`` rows are ``start, end`` [m] along a → b and ``z_low, z_high`` [m].
    """

    label: str
    a: tuple[float, float]
    b: tuple[float, float]
    half: float
    z: tuple[float, float]
    material: str
    openings: np.ndarray
    outer: bool
    mountable: bool
    #: which side of a → b the inner face of an outer wall is on: +1 left, −1 right (0: interior wall)
    inner_side: float = 0.0
    #: the stretch [start, end] [m] along a → b of the inner face, corner to corner (outer walls)
    face: tuple[float, float] = (0.0, 0.0)


def rings(site: "Site") -> list[tuple[str, np.ndarray]]:
    """The outer walls' rings with their labels' stems: ``outline`` and ``hole<j>`` ((n, 2) [m])."""
    found = [("outline", np.asarray(site.outline, float))]
    found += [(f"hole{j}", np.asarray(hole, float)) for j, hole in enumerate(site.holes)]
    return found


def _openings_on(site: "Site", openings: "tuple[Opening, ...]", start: float, end: float) -> np.ndarray:
    # the parts of openings placed along a polyline that fall on its piece [start, end] [m]
    rows = []
    for opening in openings:
        low, high = max(opening.position, start), min(opening.position + opening.width, end)
        if high > low:
            rows.append((low - start, high - start, *site.opening_heights(opening)))
    return np.asarray(rows, float).reshape(-1, 4)


def _inner_faces(ring: np.ndarray, offset: float) -> list[tuple[float, float]]:
    # each edge's face line, offset by ``offset`` [m] to the left, runs between its crossings with
    # the neighbouring edges' face lines (the inner corners); [start, end] [m] along the edge
    n = len(ring)
    starts = ring
    directions = np.roll(ring, -1, axis=0) - ring
    lengths = np.linalg.norm(directions, axis=1)
    units = directions / lengths[:, None]
    normals = np.column_stack([-units[:, 1], units[:, 0]])
    origins = starts + offset * normals

    def meet(i: int, j: int) -> float | None:
        # where face line j crosses face line i, as a distance along i [m]; None when parallel
        cross = units[i, 0] * units[j, 1] - units[i, 1] * units[j, 0]
        if abs(cross) < 1e-12:
            return None
        gap = origins[j] - origins[i]
        return float((gap[0] * units[j, 1] - gap[1] * units[j, 0]) / cross)

    faces = []
    for i in range(n):
        start, end = meet(i, (i - 1) % n), meet(i, (i + 1) % n)
        faces.append((0.0 if start is None else start, lengths[i] if end is None else end))
    return faces


def wall_segments(site: "Site") -> list[WallSegment]:
    """Every straight wall piece: outer walls (ring edges) first, then interior walls."""
    segments = []
    whole = (site.floor, site.top)
    outer = site.outer_walls
    half = outer.thickness / 2.0
    for stem, ring in rings(site):
        counter = Polygon(ring).exterior.is_ccw
        # the plan lies left of a counter-clockwise outline and of a clockwise hole
        side = 1.0 if counter == (stem == "outline") else -1.0
        faces = _inner_faces(ring, side * half)
        for i in range(len(ring)):
            a, b = ring[i], ring[(i + 1) % len(ring)]
            openings = outer.openings.get(i, ()) if stem == "outline" else ()
            segments.append(WallSegment(
                f"{stem}.{i}", tuple(a), tuple(b), half, whole, outer.material,
                _openings_on(site, openings, 0.0, float(np.linalg.norm(b - a))), True, True, side, faces[i],
            ))
    for wall, name in zip(site.walls, site.wall_ids):
        points = np.asarray(wall.points, float)
        along = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
        for i in range(len(points) - 1):
            segments.append(WallSegment(
                name, tuple(points[i]), tuple(points[i + 1]), wall.thickness / 2.0, wall.z or whole, wall.material,
                _openings_on(site, wall.openings, along[i], along[i + 1]), False, wall.mountable,
            ))
    return segments


def slab(segment: WallSegment) -> Polygon:
    """The wall piece's footprint: its centre line widened by the half thickness, flat ends [m]."""
    return LineString([segment.a, segment.b]).buffer(segment.half, cap_style="flat", join_style="mitre")


def counter_clockwise(points) -> np.ndarray:
    """The ring ``points`` (n, 2) [m], counter-clockwise (interior on the left), without a closing point."""
    ring = shapely.geometry.polygon.orient(Polygon(points), 1.0).exterior.coords
    return np.asarray(ring, float)[:-1]


@dataclass(frozen=True)
class KernelArrays:
    """The arguments of :func:`~anchorplan.environment._crossing.path_materials` after the positions."""

    wall_ends: np.ndarray
    wall_half: np.ndarray
    wall_z: np.ndarray
    wall_material: np.ndarray
    opening_pointer: np.ndarray
    openings: np.ndarray
    obstacle_pointer: np.ndarray
    vertices_x: np.ndarray
    vertices_y: np.ndarray
    obstacle_z: np.ndarray
    obstacle_material: np.ndarray

    def arguments(self) -> tuple:
        """The arrays in the kernel's order."""
        return (self.wall_ends, self.wall_half, self.wall_z, self.wall_material, self.opening_pointer, self.openings,
                self.obstacle_pointer, self.vertices_x, self.vertices_y, self.obstacle_z, self.obstacle_material)


def kernel_arrays(site: "Site", segments: list[WallSegment], material_index: dict[str, int]) -> KernelArrays:
    """Flat arrays of ``segments`` and the site's obstacles, materials as indices."""
    ends = np.asarray([(*s.a, *s.b) for s in segments], float).reshape(-1, 4)
    counts = [len(s.openings) for s in segments]
    rings_ = [counter_clockwise(o.polygon) for o in site.obstacles]
    sizes = [len(r) for r in rings_]
    return KernelArrays(
        wall_ends=ends,
        wall_half=np.asarray([s.half for s in segments], float),
        wall_z=np.asarray([s.z for s in segments], float).reshape(-1, 2),
        wall_material=np.asarray([material_index[s.material] for s in segments], np.int64),
        opening_pointer=np.concatenate([[0], np.cumsum(counts)]).astype(np.int64),
        openings=np.concatenate([s.openings for s in segments] or [np.empty((0, 4))]).reshape(-1, 4),
        obstacle_pointer=np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64),
        vertices_x=np.concatenate([r[:, 0] for r in rings_] or [np.empty(0)]),
        vertices_y=np.concatenate([r[:, 1] for r in rings_] or [np.empty(0)]),
        obstacle_z=np.asarray([o.z for o in site.obstacles], float).reshape(-1, 2),
        obstacle_material=np.asarray([material_index[o.material] for o in site.obstacles], np.int64),
    )
