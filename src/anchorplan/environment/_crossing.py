"""The crossing kernel: which walls and obstacles each straight anchor–tag path crosses, and how far.

Walls are 2-D centre-line segments with a half thickness ``h``, a height range ``[z_low, z_high]``
and openings (doors, windows: an interval of the wall's length and a height range). A path
*crosses* a wall when its plan view meets the centre line (touching counts, as in
``shapely.intersects``), at a height within the wall's range and outside every opening. Its length
inside the wall is the length of the 3-D path inside the wall's slab (the flat-capped rectangle
``|ξ − ξ_wall| ≤ h`` times the height range): ``2h / |cos θ|`` for a path through the wall at
incidence θ.

Obstacles are prisms: a simple polygon (counter-clockwise) and a height range. A path crosses an
obstacle when its length inside the prism is > 0. With ``t ∈ [0, 1]`` along the path and
``[t_a, t_b]`` the part within the prism's heights, the length inside is

    ∫_{t_a}^{t_b} inside(t) dt = in(t_a)·(t_b − t_a) + Σ_enter (t_b − t_e) − Σ_leave (t_b − t_l)

over the edge crossings ``t_e`` (entering) and ``t_l`` (leaving) in ``(t_a, t_b)``, times the path's
3-D length: no sorting, one pass over the edges.

Everything is plain float arithmetic without fast-math, so fresh and cached compiles agree bit for
bit; the loop over tags runs in parallel.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def _orient(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> float:
    # twice the signed area of (a, b, c): > 0 when c lies left of a → b
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@numba.njit(cache=True)
def _within(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> bool:
    # c, collinear with a and b, lies within their bounding box
    return min(ax, bx) <= cx <= max(ax, bx) and min(ay, by) <= cy <= max(ay, by)


@numba.njit(cache=True)
def segments_meet(px: float, py: float, qx: float, qy: float,
                  ax: float, ay: float, bx: float, by: float) -> bool:
    """Whether the 2-D segments p–q and a–b share a point (touching and overlapping included)."""
    d1 = _orient(ax, ay, bx, by, px, py)
    d2 = _orient(ax, ay, bx, by, qx, qy)
    d3 = _orient(px, py, qx, qy, ax, ay)
    d4 = _orient(px, py, qx, qy, bx, by)
    if ((d1 > 0.0 and d2 < 0.0) or (d1 < 0.0 and d2 > 0.0)) and ((d3 > 0.0 and d4 < 0.0) or (d3 < 0.0 and d4 > 0.0)):
        return True
    if d1 == 0.0 and _within(ax, ay, bx, by, px, py):
        return True
    if d2 == 0.0 and _within(ax, ay, bx, by, qx, qy):
        return True
    if d3 == 0.0 and _within(px, py, qx, qy, ax, ay):
        return True
    if d4 == 0.0 and _within(px, py, qx, qy, bx, by):
        return True
    return False


@numba.njit(cache=True)
def _clip(low: float, high: float, start: float, step: float, t0: float, t1: float) -> tuple[float, float]:
    # the t-interval of [t0, t1] where low ≤ start + t·step ≤ high (empty: t0 > t1)
    if step == 0.0:
        if start < low or start > high:
            return 1.0, 0.0
        return t0, t1
    ta = (low - start) / step
    tb = (high - start) / step
    if ta > tb:
        ta, tb = tb, ta
    return max(t0, ta), min(t1, tb)


@numba.njit(cache=True)
def wall_crossing(px, py, pz, qx, qy, qz, ax, ay, bx, by, half, z_low, z_high,
                  o_start, o_end, o_low, o_high, first_opening, last_opening):
    """Where the path p → q crosses the wall a–b: ``(t, length)``; ``t < 0`` when it does not.

    ``t`` [-] is the fraction of the path at the crossing, ``length`` [m] the 3-D length of the
    path inside the wall's slab. Openings ``first_opening … last_opening − 1`` are intervals
    ``[o_start, o_end]`` [m] along a → b and ``[o_low, o_high]`` [m] of height.
    """
    if not segments_meet(px, py, qx, qy, ax, ay, bx, by):
        return -1.0, 0.0
    dx, dy = qx - px, qy - py
    ex, ey = bx - ax, by - ay
    wall_length = np.sqrt(ex * ex + ey * ey)
    denominator = dx * ey - dy * ex
    if denominator != 0.0:
        t = ((ax - px) * ey - (ay - py) * ex) / denominator
        u = ((ax - px) * dy - (ay - py) * dx) / denominator
    else:
        # collinear: the path runs along the centre line; take the first shared point
        span = dx * dx + dy * dy
        if span == 0.0:
            t = 0.0
        else:
            ta = ((ax - px) * dx + (ay - py) * dy) / span
            tb = ((bx - px) * dx + (by - py) * dy) / span
            t = max(0.0, min(ta, tb))
        cx, cy = px + t * dx, py + t * dy
        u = ((cx - ax) * ex + (cy - ay) * ey) / (wall_length * wall_length) if wall_length > 0.0 else 0.0
    t = min(1.0, max(0.0, t))
    u = min(1.0, max(0.0, u))
    z = pz + t * (qz - pz)
    if z < z_low or z > z_high:
        return -1.0, 0.0
    s = u * wall_length
    for k in range(first_opening, last_opening):
        if o_start[k] <= s <= o_end[k] and o_low[k] <= z <= o_high[k]:
            return -1.0, 0.0
    # the slab in the wall's frame: ξ along a → b in [0, L], η across in [−h, h]
    t0, t1 = 0.0, 1.0
    if wall_length > 0.0:
        ux, uy = ex / wall_length, ey / wall_length
        xi0 = (px - ax) * ux + (py - ay) * uy
        eta0 = -(px - ax) * uy + (py - ay) * ux
        dxi = dx * ux + dy * uy
        deta = -dx * uy + dy * ux
        t0, t1 = _clip(0.0, wall_length, xi0, dxi, t0, t1)
        t0, t1 = _clip(-half, half, eta0, deta, t0, t1)
    t0, t1 = _clip(z_low, z_high, pz, qz - pz, t0, t1)
    length = 0.0
    if t1 > t0:
        dz = qz - pz
        length = (t1 - t0) * np.sqrt(dx * dx + dy * dy + dz * dz)
    return t, length


@numba.njit(cache=True)
def inside_polygon(x: float, y: float, vx: np.ndarray, vy: np.ndarray, first: int, last: int) -> bool:
    """Whether (x, y) lies inside the ring ``vx[first:last], vy[first:last]`` (crossing number)."""
    inside = False
    j = last - 1
    for i in range(first, last):
        if (vy[i] > y) != (vy[j] > y):
            x_cross = vx[j] + (y - vy[j]) * (vx[i] - vx[j]) / (vy[i] - vy[j])
            if x < x_cross:
                inside = not inside
        j = i
    return inside


@numba.njit(cache=True)
def obstacle_crossing(px, py, pz, qx, qy, qz, vx, vy, first, last, z_low, z_high):
    """Where the path p → q enters the prism: ``(t, length)`` [-, m]; ``t < 0`` when it does not.

    The ring ``vx[first:last], vy[first:last]`` is counter-clockwise (interior on the left).
    """
    dx, dy, dz = qx - px, qy - py, qz - pz
    ta, tb = _clip(z_low, z_high, pz, dz, 0.0, 1.0)
    if tb <= ta:
        return -1.0, 0.0
    inside = inside_polygon(px + ta * dx, py + ta * dy, vx, vy, first, last)
    measure = (tb - ta) if inside else 0.0
    entry = ta if inside else 2.0
    j = last - 1
    for i in range(first, last):
        ex, ey = vx[i] - vx[j], vy[i] - vy[j]
        denominator = dx * ey - dy * ex
        if denominator != 0.0:
            t = ((vx[j] - px) * ey - (vy[j] - py) * ex) / denominator
            u = ((vx[j] - px) * dy - (vy[j] - py) * dx) / denominator
            # half-open in u: a path through a vertex is counted on one of its two edges
            if 0.0 <= u < 1.0 and ta < t < tb:
                if ex * dy - ey * dx > 0.0:  # path heads to the edge's left: into the polygon
                    measure += tb - t
                    entry = min(entry, t)
                else:
                    measure -= tb - t
        j = i
    if measure <= 0.0:
        return -1.0, 0.0
    return entry, measure * np.sqrt(dx * dx + dy * dy + dz * dz)


@numba.njit(cache=True, parallel=True)
def path_materials(anchors, tags,
                   wall_ends, wall_half, wall_z, wall_material, opening_pointer, openings,
                   obstacle_pointer, vertices_x, vertices_y, obstacle_z, obstacle_material,
                   n_materials, stands_in):
    """Lengths and crossings per material of every anchor–tag path.

    Parameters
    ----------
    anchors : (K, 3) array [m]
    tags : (T, 3) array [m]
    wall_ends : (W, 4) array [m]
        Centre lines ``x_a, y_a, x_b, y_b``.
    wall_half : (W,) array [m]
        Half thicknesses.
    wall_z : (W, 2) array [m]
        Height ranges.
    wall_material : (W,) int array
    opening_pointer : (W + 1,) int array
        Openings of wall ``w`` are rows ``opening_pointer[w]:opening_pointer[w + 1]`` of ``openings``.
    openings : (n_openings, 4) array [m]
        ``start, end`` along the wall from its end a, ``z_low, z_high``.
    obstacle_pointer : (B + 1,) int array
        Vertices of obstacle ``b`` are ``vertices_*[obstacle_pointer[b]:obstacle_pointer[b + 1]]``.
    vertices_x, vertices_y : (n_vertices,) arrays [m]
        Counter-clockwise rings.
    obstacle_z : (B, 2) array [m]
    obstacle_material : (B,) int array
    n_materials : int
    stands_in : (n_materials,) bool array
        Materials whose crossings draw from a stand-in device.

    Returns
    -------
    lengths : (T, K, n_materials) array [m]
        Length of the path inside each material (crossed walls and obstacles only).
    counts : (T, K, n_materials) int32 array [-]
        Walls and obstacles of each material crossed.
    first : (T, K) int32 array [-]
        The stand-in material crossed first from the anchor; −1 where none.
    """
    n_tags, n_anchors = tags.shape[0], anchors.shape[0]
    n_walls, n_obstacles = wall_ends.shape[0], obstacle_z.shape[0]
    lengths = np.zeros((n_tags, n_anchors, n_materials))
    counts = np.zeros((n_tags, n_anchors, n_materials), dtype=np.int32)
    first = np.full((n_tags, n_anchors), -1, dtype=np.int32)
    # plan-view bounding boxes: most walls are far from most paths
    wall_box = np.empty((n_walls, 4))
    for w in range(n_walls):
        wall_box[w, 0] = min(wall_ends[w, 0], wall_ends[w, 2]) - wall_half[w]
        wall_box[w, 1] = max(wall_ends[w, 0], wall_ends[w, 2]) + wall_half[w]
        wall_box[w, 2] = min(wall_ends[w, 1], wall_ends[w, 3]) - wall_half[w]
        wall_box[w, 3] = max(wall_ends[w, 1], wall_ends[w, 3]) + wall_half[w]
    obstacle_box = np.empty((n_obstacles, 4))
    for b in range(n_obstacles):
        start, stop = obstacle_pointer[b], obstacle_pointer[b + 1]
        obstacle_box[b, 0] = vertices_x[start:stop].min()
        obstacle_box[b, 1] = vertices_x[start:stop].max()
        obstacle_box[b, 2] = vertices_y[start:stop].min()
        obstacle_box[b, 3] = vertices_y[start:stop].max()
    o_start, o_end = np.ascontiguousarray(openings[:, 0]), np.ascontiguousarray(openings[:, 1])
    o_low, o_high = np.ascontiguousarray(openings[:, 2]), np.ascontiguousarray(openings[:, 3])
    for i in numba.prange(n_tags):
        qx, qy, qz = tags[i, 0], tags[i, 1], tags[i, 2]
        for k in range(n_anchors):
            px, py, pz = anchors[k, 0], anchors[k, 1], anchors[k, 2]
            low_x, high_x = min(px, qx), max(px, qx)
            low_y, high_y = min(py, qy), max(py, qy)
            first_t = 2.0
            for w in range(n_walls):
                if high_x < wall_box[w, 0] or low_x > wall_box[w, 1] or high_y < wall_box[w, 2] or low_y > wall_box[w, 3]:
                    continue
                t, length = wall_crossing(
                    px, py, pz, qx, qy, qz,
                    wall_ends[w, 0], wall_ends[w, 1], wall_ends[w, 2], wall_ends[w, 3], wall_half[w],
                    wall_z[w, 0], wall_z[w, 1],
                    o_start, o_end, o_low, o_high,
                    opening_pointer[w], opening_pointer[w + 1],
                )
                if t >= 0.0:
                    m = wall_material[w]
                    counts[i, k, m] += 1
                    lengths[i, k, m] += length
                    if stands_in[m] and t < first_t:
                        first_t = t
                        first[i, k] = m
            for b in range(n_obstacles):
                if high_x < obstacle_box[b, 0] or low_x > obstacle_box[b, 1] or high_y < obstacle_box[b, 2] or low_y > obstacle_box[b, 3]:
                    continue
                t, length = obstacle_crossing(
                    px, py, pz, qx, qy, qz, vertices_x, vertices_y,
                    obstacle_pointer[b], obstacle_pointer[b + 1], obstacle_z[b, 0], obstacle_z[b, 1],
                )
                if t >= 0.0:
                    m = obstacle_material[b]
                    counts[i, k, m] += 1
                    lengths[i, k, m] += length
                    if stands_in[m] and t < first_t:
                        first_t = t
                        first[i, k] = m
    return lengths, counts, first
