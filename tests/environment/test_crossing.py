"""The crossing kernel against shapely and hand computations (issue 9, Done-when 2)."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from shapely.geometry import Polygon

from anchorplan.environment._crossing import obstacle_crossing, path_materials, wall_crossing


def _walls(rng, n_walls, size=50.0):
    starts = rng.uniform(0.0, size, (n_walls, 2))
    angles = rng.uniform(0.0, 2 * np.pi, n_walls)
    lengths = rng.uniform(1.0, 12.0, n_walls)
    ends = starts + lengths[:, None] * np.column_stack([np.cos(angles), np.sin(angles)])
    return np.column_stack([starts, ends])


def _kernel(anchors, tags, ends, half, z=(-1e3, 1e3), materials=None, obstacles=(), obstacle_z=None, stands_in=None):
    n_walls = len(ends)
    materials = np.arange(n_walls) if materials is None else np.asarray(materials)
    rings = [np.asarray(r, float) for r in obstacles]
    n_materials = int(max(materials.max(initial=-1) + 1, len(rings) + (materials.max(initial=-1) + 1)))
    obstacle_material = np.arange(len(rings)) + materials.max(initial=-1) + 1
    return path_materials(
        np.ascontiguousarray(anchors, float), np.ascontiguousarray(tags, float),
        np.ascontiguousarray(ends, float).reshape(-1, 4), np.broadcast_to(np.asarray(half, float), (n_walls,)).copy(),
        np.tile(np.asarray(z, float), (n_walls, 1)), materials.astype(np.int64),
        np.zeros(n_walls + 1, np.int64), np.empty((0, 4)),
        np.concatenate([[0], np.cumsum([len(r) for r in rings])]).astype(np.int64),
        np.concatenate([r[:, 0] for r in rings] or [np.empty(0)]), np.concatenate([r[:, 1] for r in rings] or [np.empty(0)]),
        np.asarray(obstacle_z if obstacle_z is not None else [(-1e3, 1e3)] * len(rings), float).reshape(-1, 2),
        obstacle_material.astype(np.int64), n_materials,
        np.zeros(n_materials, bool) if stands_in is None else np.asarray(stands_in, bool),
    )


@pytest.fixture(scope="module")
def random_plan():
    rng = np.random.default_rng(20261215)
    ends = _walls(rng, 240)
    anchors = np.column_stack([rng.uniform(-2, 52, (110, 2)), rng.uniform(0, 3, 110)])
    tags = np.column_stack([rng.uniform(-2, 52, (100, 2)), rng.uniform(0, 3, 100)])
    half = rng.uniform(0.02, 0.3, len(ends))
    return anchors, tags, ends, half


def _paths(anchors, tags):
    pairs = np.concatenate([np.repeat(tags[:, None, :2], len(anchors), 1), np.repeat(anchors[None, :, :2], len(tags), 0)], axis=2)
    return shapely.linestrings(pairs.reshape(-1, 2, 2)[:, ::-1])  # anchor → tag, (T·K) paths, tag-major


def test_centre_line_crossings_agree_exactly_with_shapely(random_plan):
    anchors, tags, ends, _ = random_plan
    # each wall its own material: counts say, wall by wall, whether the path crosses it
    _, counts, _ = _kernel(anchors, tags, ends, 0.0)
    paths = _paths(anchors, tags)
    walls = shapely.linestrings(ends.reshape(-1, 2, 2))
    expected = shapely.intersects(paths[:, None], walls[None, :])
    assert expected.size >= 10_000 * 200
    assert 0.01 < expected.mean() < 0.5  # a plan where crossings are neither rare nor everywhere
    np.testing.assert_array_equal(counts.reshape(-1, len(ends)) > 0, expected)


def test_length_through_a_wall_is_shapely_length_inside_its_slab(random_plan):
    anchors, tags, ends, half = random_plan
    lengths, counts, _ = _kernel(anchors, tags, ends, half)
    crossed = counts.reshape(-1, len(ends)) > 0
    pair, wall = np.nonzero(crossed)
    slabs = shapely.buffer(shapely.linestrings(ends.reshape(-1, 2, 2)), half, cap_style="flat")
    inside = shapely.length(shapely.intersection(_paths(anchors, tags)[pair], slabs[wall]))
    # the 3-D path: plan length × its 3-D / plan-view ratio
    p = np.repeat(anchors[None], len(tags), 0).reshape(-1, 3)[pair]
    q = np.repeat(tags[:, None], len(anchors), 1).reshape(-1, 3)[pair]
    ratio = np.linalg.norm(q - p, axis=1) / np.linalg.norm((q - p)[:, :2], axis=1)
    assert len(pair) > 10_000
    np.testing.assert_allclose(lengths.reshape(-1, len(ends))[pair, wall], inside * ratio, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(lengths.reshape(-1, len(ends))[~crossed], 0.0)


def test_length_through_a_wall_is_thickness_over_cos_incidence():
    # a 0.2 m wall along y at x = 5; a path at 30° from the wall's normal, level
    theta = np.radians(30.0)
    anchor = np.array([[0.0, 0.0, 1.5]])
    tag = np.array([[10.0, 10.0 * np.tan(theta), 1.5]])
    lengths, counts, _ = _kernel(anchor, tag, [[5.0, -10.0, 5.0, 20.0]], 0.1)
    assert counts[0, 0, 0] == 1
    assert lengths[0, 0, 0] == pytest.approx(0.2 / np.cos(theta), abs=1e-12)


def test_partition_below_the_ceiling_counts_only_where_the_path_passes_through_it():
    # a partition from 0 to 2 m; the path rises from 1 m to 3 m and meets the wall's line half-way, at 2 m
    wall = [[5.0, -1.0, 5.0, 1.0]]
    anchor, tag = np.array([[0.0, 0.0, 1.0]]), np.array([[10.0, 0.0, 3.0]])
    for top, crossed in ((1.9, 0), (2.1, 1)):
        lengths, counts, _ = _kernel(anchor, tag, wall, 0.05, z=(0.0, top))
        assert counts[0, 0, 0] == crossed
    # z = 2.0 + 0.2·(x − 5): below 2.1 m the whole slab (|x − 5| ≤ 0.05) is on the path, 0.1 m of
    # plan run times the slope factor; below 2.005 m only x ≤ 5.025, 0.075 m of plan run
    slope = np.hypot(10.0, 2.0) / 10.0
    assert lengths[0, 0, 0] == pytest.approx(0.1 * slope, abs=1e-12)
    lengths, counts, _ = _kernel(anchor, tag, wall, 0.05, z=(0.0, 2.005))
    assert counts[0, 0, 0] == 1 and lengths[0, 0, 0] == pytest.approx(0.075 * slope, abs=1e-12)


def test_openings_let_the_path_through_at_their_heights():
    openings = np.array([[1.0, 2.0, 0.0, 2.1]])  # a door 1–2 m along the wall, up to 2.1 m
    args = dict(o_start=openings[:, 0], o_end=openings[:, 1], o_low=openings[:, 2], o_high=openings[:, 3],
                first_opening=0, last_opening=1)
    wall = (5.0, 0.0, 5.0, 4.0, 0.05, 0.0, 3.0)
    t, _ = wall_crossing(0.0, 1.5, 1.0, 10.0, 1.5, 1.0, *wall, **args)
    assert t < 0  # through the door
    t, length = wall_crossing(0.0, 1.5, 2.5, 10.0, 1.5, 2.5, *wall, **args)
    assert t == pytest.approx(0.5) and length == pytest.approx(0.1)  # above the door
    t, _ = wall_crossing(0.0, 3.0, 1.0, 10.0, 3.0, 1.0, *wall, **args)
    assert t == pytest.approx(0.5)  # beside the door


def _star(rng, centre, n_points):
    angles = np.sort(rng.uniform(0, 2 * np.pi, n_points))
    radii = rng.uniform(0.5, 4.0, n_points)
    return centre + np.column_stack([radii * np.cos(angles), radii * np.sin(angles)])


def test_obstacle_lengths_agree_with_shapely():
    rng = np.random.default_rng(7)
    rings = []
    while len(rings) < 30:
        ring = _star(rng, rng.uniform(5, 45, 2), int(rng.integers(3, 12)))
        shape = Polygon(ring)
        if shape.is_valid:
            rings.append(np.asarray(shapely.geometry.polygon.orient(shape, 1.0).exterior.coords)[:-1])
    anchors = np.column_stack([rng.uniform(0, 50, (60, 2)), np.zeros(60)])
    tags = np.column_stack([rng.uniform(0, 50, (60, 2)), np.zeros(60)])
    lengths, counts, _ = _kernel(anchors, tags, np.empty((0, 4)), 0.0, obstacles=rings)
    polygons = np.array([Polygon(r) for r in rings], dtype=object)
    expected = shapely.length(shapely.intersection(_paths(anchors, tags)[:, None], polygons[None, :]))
    np.testing.assert_allclose(lengths.reshape(-1, len(rings)), expected, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(counts.reshape(-1, len(rings)) > 0, expected > 0)
    assert (expected > 0).mean() > 0.05


def test_obstacle_length_is_clipped_to_its_heights():
    # a 2 × 2 m box from z = 0 to 1 m; the path rises from z = 0 to 2 m over x = 0 … 10 m
    ring = np.array([[4.0, -1.0], [6.0, -1.0], [6.0, 1.0], [4.0, 1.0]])
    t, length = obstacle_crossing(0.0, 0.0, 0.0, 10.0, 0.0, 2.0, ring[:, 0], ring[:, 1], 0, 4, 0.0, 1.0)
    # inside the footprint for x in [4, 6], below 1 m for x ≤ 5: the plan run 4 → 5 on a slope
    assert t == pytest.approx(0.4)
    assert length == pytest.approx(np.hypot(1.0, 0.2), abs=1e-12)
    t, _ = obstacle_crossing(0.0, 0.0, 1.5, 10.0, 0.0, 2.0, ring[:, 0], ring[:, 1], 0, 4, 0.0, 1.0)
    assert t < 0  # above the obstacle all the way


def test_first_stand_in_is_the_one_nearest_the_anchor():
    # two walls across the path, materials 0 (nearer the tag) and 1 (nearer the anchor), both stand-ins
    ends = [[8.0, -1.0, 8.0, 1.0], [2.0, -1.0, 2.0, 1.0]]
    anchors, tags = np.array([[0.0, 0.0, 1.0]]), np.array([[10.0, 0.0, 1.0]])
    _, counts, first = _kernel(anchors, tags, ends, 0.05, materials=[0, 1], stands_in=[True, True])
    assert counts[0, 0].tolist() == [1, 1] and first[0, 0] == 1
    _, _, first = _kernel(anchors, tags, ends, 0.05, materials=[0, 1], stands_in=[True, False])
    assert first[0, 0] == 0


def test_touching_and_collinear_cases_agree_exactly_with_shapely():
    # walls and points on an integer grid: paths ending on walls, through wall ends, along walls
    rng = np.random.default_rng(3)
    starts = rng.integers(0, 12, (220, 2))
    steps = rng.integers(-4, 5, (220, 2))
    steps[(steps == 0).all(axis=1)] = (1, 0)
    ends = np.column_stack([starts, starts + steps]).astype(float)
    # anchors at even x, tags at odd x: no path of zero length
    anchors = np.column_stack([2 * rng.integers(0, 6, 100), rng.integers(0, 12, 100), np.zeros(100)]).astype(float)
    tags = np.column_stack([2 * rng.integers(0, 6, 100) + 1, rng.integers(0, 12, 100), np.zeros(100)]).astype(float)
    _, counts, _ = _kernel(anchors, tags, ends, 0.0)
    expected = shapely.intersects(_paths(anchors, tags)[:, None], shapely.linestrings(ends.reshape(-1, 2, 2))[None, :])
    np.testing.assert_array_equal(counts.reshape(-1, len(ends)) > 0, expected)
