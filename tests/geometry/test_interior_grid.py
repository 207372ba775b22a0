"""The 'interior' reading of a tag grid: equally spaced, the walls as excluded end points."""

from __future__ import annotations

import numpy as np

from anchorplan.geometry._tags import counts_from_spacing, grid_axis, tag_grid


def test_interior_axis_by_hand():
    # 15 m, 6 points: spacing 15 / 7 m, from 15/7 to 90/7 m.
    np.testing.assert_allclose(grid_axis(0.0, 15.0, 6, "interior"), [15 / 7 * k for k in range(1, 7)], rtol=0, atol=1e-12)
    np.testing.assert_allclose(grid_axis(0.0, 3.0, 2, "interior"), [1.0, 2.0], rtol=0, atol=1e-12)


def test_interior_grid_is_inside_and_216_points():
    grid = tag_grid(np.zeros(3), np.array([15.0, 15.0, 3.0]), (6, 6, 6), "interior")
    assert grid.shape == (216, 3)
    assert grid.min() > 0 and np.all(grid.max(axis=0) < [15.0, 15.0, 3.0])


def test_interior_counts_from_spacing():
    # 15 m at 2.5 m spacing: 0, 2.5, …, 15 has 7 points, 5 of them inside.
    assert counts_from_spacing(np.zeros(3), np.array([15.0, 15.0, 3.0]), 2.5, "interior") == (5, 5, 1)
