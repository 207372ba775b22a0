"""Masked anchors (NaN ranges): every registered solver and start rule solves without them."""

from __future__ import annotations

import numpy as np
import pytest
from positioning_geometry import LAYOUTS, ROOM, noisy_ranges, tag_points

from anchorplan.positioning import SOLVERS, initial_positions, locate
from anchorplan.positioning._start import START_METHODS

VARIANTS = [(name, multistart) for name in sorted(SOLVERS) for multistart in (False, True)]
# Usable-anchor patterns of an 8-anchor layout: one anchor lost, three lost, the minimum of four.
PATTERNS = (
    np.array([1, 1, 0, 1, 1, 1, 1, 1], dtype=bool),
    np.array([0, 1, 1, 0, 1, 1, 0, 1], dtype=bool),
    np.array([1, 0, 1, 0, 1, 0, 1, 0], dtype=bool),
)


def masked_problems(rng: np.random.Generator, n_points: int = 60):
    """Wall anchors, noisy ranges and, per problem, one of ``PATTERNS`` or no mask (index −1)."""
    anchors = LAYOUTS["walls"](8, rng)
    ranges = noisy_ranges(anchors, tag_points(n_points, rng), rng)
    which = rng.integers(-1, len(PATTERNS), n_points)
    masked = ranges.copy()
    for index, pattern in enumerate(PATTERNS):
        masked[np.ix_(which == index, ~pattern)] = np.nan
    return anchors, ranges, masked, which


def assert_same_result(actual, expected):
    np.testing.assert_array_equal(actual.positions, expected.positions)
    np.testing.assert_array_equal(actual.converged, expected.converged)
    np.testing.assert_array_equal(actual.iterations, expected.iterations)
    np.testing.assert_array_equal(actual.cost, expected.cost)


@pytest.mark.parametrize(("solver", "multistart"), VARIANTS)
def test_all_true_mask_equals_the_unmasked_solve_exactly(solver, multistart, rng):
    anchors, ranges, _, _ = masked_problems(rng)
    plain = locate(anchors, ranges, solver, bounds=ROOM, full_output=True, multistart=multistart)
    masked = locate(anchors, ranges, solver, bounds=ROOM, mask=np.ones(8, dtype=bool), full_output=True,
                    multistart=multistart)
    assert_same_result(masked, plain)
    assert masked.n_unlocalizable == 0


@pytest.mark.parametrize(("solver", "multistart"), VARIANTS)
def test_masked_solve_equals_the_solve_with_those_anchors_deleted(solver, multistart, rng):
    """Bit for bit: start, residuals, trust radius and stopping constants use the usable anchors only."""
    anchors, ranges, masked, which = masked_problems(rng)
    result = locate(anchors, masked, solver, bounds=ROOM, full_output=True, multistart=multistart)
    assert result.n_unlocalizable == 0
    for index, pattern in [(-1, np.ones(8, dtype=bool)), *enumerate(PATTERNS)]:
        rows = which == index
        deleted = locate(anchors[pattern], ranges[np.ix_(rows, pattern)], solver, bounds=ROOM, full_output=True,
                         multistart=multistart)
        np.testing.assert_array_equal(result.positions[rows], deleted.positions)
        np.testing.assert_array_equal(result.converged[rows], deleted.converged)
        np.testing.assert_array_equal(result.iterations[rows], deleted.iterations)
        np.testing.assert_array_equal(result.cost[rows], deleted.cost)


@pytest.mark.parametrize(("solver", "multistart"), VARIANTS)
def test_too_few_usable_anchors_is_unlocalizable(solver, multistart, rng):
    """Three, two, one or no usable ranges: NaN in 3-D (never an exception); solved when the
    bounds pin z and three are left (a planar solve needs 3)."""
    anchors = LAYOUTS["walls"](6, rng)
    points = tag_points(20, rng)
    points[:, 2] = 1.0
    ranges = np.linalg.norm(points[:, None, :] - anchors, axis=2)
    ranges[:5, 3:] = np.nan  # three left
    ranges[5:7, :] = np.nan  # none left
    ranges[7:9, 2:] = np.nan  # two left
    ranges[9, 1:] = np.nan  # one left
    ranges[10, 4] = np.nan  # five left
    result = locate(anchors, ranges, solver, bounds=ROOM, full_output=True, multistart=multistart)
    assert result.n_unlocalizable == 10
    np.testing.assert_array_equal(result.unlocalizable, np.arange(20) < 10)
    assert np.all(np.isnan(result.positions[:10])) and np.all(np.isnan(result.cost[:10]))
    assert not np.any(result.converged[:10]) and np.all(result.iterations[:10] == 0)
    assert np.all(np.isfinite(result.positions[10:]))
    planar_box = ROOM.copy()
    planar_box[:, 2] = 1.0
    planar = locate(anchors, ranges, solver, bounds=planar_box, full_output=True, multistart=multistart)
    assert planar.n_unlocalizable == 5
    np.testing.assert_array_equal(planar.unlocalizable, (np.arange(20) >= 5) & (np.arange(20) < 10))
    # Noise-free ranges at the pinned height: three anchors fix (x, y).
    np.testing.assert_allclose(planar.positions[:5], points[:5], atol=1e-3)


@pytest.mark.parametrize("method", START_METHODS)
def test_start_rules_skip_masked_anchors(method, rng):
    anchors, ranges, masked, which = masked_problems(rng)
    start = initial_positions(anchors, masked, method, ROOM)
    for index, pattern in [(-1, np.ones(8, dtype=bool)), *enumerate(PATTERNS)]:
        rows = which == index
        deleted = initial_positions(anchors[pattern], ranges[np.ix_(rows, pattern)], method, ROOM)
        np.testing.assert_array_equal(start[rows], deleted)


def test_mask_argument_is_the_same_as_nan_ranges(rng):
    anchors, ranges, masked, _ = masked_problems(rng)
    by_nan = locate(anchors, masked, full_output=True)
    by_mask = locate(anchors, ranges, mask=~np.isnan(masked), full_output=True)
    assert_same_result(by_mask, by_nan)
    with pytest.raises(ValueError, match="boolean"):
        locate(anchors, ranges, mask=np.ones(8))


def test_plugin_answers_follow_the_mask_rule(rng):
    anchors = LAYOUTS["walls"](6, rng)
    ranges = noisy_ranges(anchors, tag_points(4, rng), rng)
    ranges[1, :3] = np.nan

    def centroid_plugin(anchor_positions, ranges, initial, bounds):
        return np.broadcast_to(anchor_positions.mean(axis=0), (ranges.shape[0], 3))

    result = locate(anchors, ranges, centroid_plugin, full_output=True)
    assert result.n_unlocalizable == 1
    assert np.all(np.isnan(result.positions[1])) and not result.converged[1]
    assert np.all(result.converged[[0, 2, 3]])
