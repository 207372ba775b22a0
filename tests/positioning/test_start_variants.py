"""The starts a MATLAB user might write: the origin and the nearest anchor."""

from __future__ import annotations

import numpy as np

from anchorplan.positioning import initial_positions

ANCHORS = np.array([[0.0, 0, 0], [10, 0, 0], [0, 10, 0], [0, 0, 3]])


def test_origin_start_is_zero_and_clipped_into_the_bounds():
    ranges = np.ones((3, 4))
    np.testing.assert_array_equal(initial_positions(ANCHORS, ranges, "origin"), np.zeros((3, 3)))
    box = np.array([[1.0, 1.0, 0.5], [9.0, 9.0, 2.5]])
    np.testing.assert_array_equal(initial_positions(ANCHORS, ranges, "origin", box), np.tile([1.0, 1.0, 0.5], (3, 1)))


def test_nearest_anchor_start_takes_the_shortest_range():
    ranges = np.array([[5.0, 2.0, 9.0, 7.0], [1.0, 1.0, 4.0, 4.0], [np.nan, 8.0, 3.0, 9.0], [np.nan] * 4])
    # rows: anchor 1; a tie goes to the first (anchor 0); NaN counts as far (anchor 2); all NaN: anchor 0
    expected = ANCHORS[[1, 0, 2, 0]]
    np.testing.assert_array_equal(initial_positions(ANCHORS, ranges, "nearest-anchor"), expected)
