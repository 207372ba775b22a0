"""The batched masked paths equal the per-pattern ones: the linear start and the rejection rounds.

The linear start solves every row in one pass with its pattern's pseudo-inverse, and
``levenberg-marquardt-reject`` re-solves all problems that dropped an anchor in one lane-kernel
launch with per-problem masks; the references here run each usable-anchor pattern on its own,
with the masked anchors deleted, and must agree bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest
from positioning_geometry import LAYOUTS, ROOM, noisy_ranges, tag_points

from anchorplan.positioning import initial_positions, locate
from anchorplan.positioning import _reject
from anchorplan.positioning._mask import by_usable_pattern, usable_patterns
from anchorplan.positioning._reject import score_residuals
from anchorplan.positioning._robust import robust_levenberg_marquardt

THRESHOLD = 6.0
"""|t| above which an anchor is dropped in the rejection tests [-] (low, so that several rounds run)."""


def random_masks(rng: np.random.Generator, n_problems: int, n_anchors: int, fewest: int) -> np.ndarray:
    """Per problem a random usable-anchor pattern with at least ``fewest`` usable; every tenth row all NaN."""
    usable = np.ones((n_problems, n_anchors), dtype=bool)
    for i in range(n_problems):
        lost = rng.integers(0, n_anchors - fewest + 1)
        usable[i, rng.choice(n_anchors, lost, replace=False)] = False
    usable[::10] = False
    return usable


@pytest.mark.parametrize("layout", ["walls", "ceiling", "spread"])
def test_batched_linear_start_equals_the_per_pattern_start(layout, rng):
    """Full rank, coplanar (the filled normal component) and rows with three or no usable anchors."""
    anchors = LAYOUTS[layout](9, rng)
    ranges = noisy_ranges(anchors, tag_points(400, rng), rng)
    masked = np.where(random_masks(rng, 400, 9, fewest=3), ranges, np.nan)
    assert len(usable_patterns(~np.isnan(masked))[0]) > 50
    batched = initial_positions(anchors, masked, "linear", ROOM)
    per_pattern = by_usable_pattern(anchors, masked, lambda a, r: initial_positions(a, r, "linear", ROOM))
    np.testing.assert_array_equal(batched, per_pattern)
    assert np.all(np.isnan(batched[::10])) and np.all(np.isfinite(np.delete(batched, np.s_[::10], axis=0)))


@pytest.mark.parametrize("n_anchors", [5, 12, 70])
def test_usable_patterns_are_the_distinct_rows(n_anchors, rng):
    """The 64-bit keys (K ≤ 64) and the row-wise fallback (K = 70) alike."""
    usable = rng.random((300, n_anchors)) < 0.8
    usable[100:200] = usable[:100]
    patterns, which = usable_patterns(usable)
    np.testing.assert_array_equal(patterns[which], usable)
    assert len(patterns) == len(np.unique(usable, axis=0))


def reject_per_pattern(anchors: np.ndarray, ranges: np.ndarray, bounds: np.ndarray):
    """The rejection rounds with each usable-anchor pattern solved on its own, masked anchors deleted.

    Least squares first; where its answer is converged, off the box's walls and has every residual
    within C (0.2 m) it is the robust answer, elsewhere the Huber solve's; then the rounds."""
    n_problems, n_anchors = ranges.shape
    keep = np.ones((n_problems, n_anchors), dtype=bool)
    positions = np.empty((n_problems, 3))
    iterations = np.zeros(n_problems, dtype=np.int64)
    first = {name: np.empty(n_problems, dtype=dtype) for name, dtype in
             (("converged", bool), ("iterations", np.int64), ("cost", float))}

    def groups(rows):
        patterns, which = usable_patterns(keep[rows])
        for index, pattern in enumerate(patterns):
            yield rows[which == index], pattern

    def huber(rows):
        for members, pattern in groups(rows):
            subset = ranges[np.ix_(members, pattern)]
            start = initial_positions(anchors[pattern], subset, "linear", bounds)
            result = robust_levenberg_marquardt(anchors[pattern], subset, start, bounds, loss="huber")
            positions[members] = result.positions
            iterations[members] += result.iterations

    everything = np.arange(n_problems)
    for members, pattern in groups(everything):
        result = locate(anchors[pattern], ranges[np.ix_(members, pattern)], "levenberg-marquardt", bounds=bounds,
                        full_output=True)
        positions[members] = result.positions
        iterations[members] = result.iterations
        for name in first:
            first[name][members] = getattr(result, name)
    plain = positions.copy()
    residuals = np.abs(np.linalg.norm(plain[:, None, :] - anchors, axis=2) - ranges)
    off_walls = np.all((plain > bounds[0]) & (plain < bounds[1]), axis=1)
    fast = first["converged"] & off_walls & np.all(np.nan_to_num(residuals) <= 0.2, axis=1)
    huber(everything[~fast])
    active = everything
    replaced = ~fast
    for _ in range(n_anchors - 4):
        worst = np.full(n_problems, -1)
        score = np.zeros(n_problems)
        for members, pattern in groups(active):
            found = score_residuals(anchors[pattern], ranges[np.ix_(members, pattern)], positions[members])
            worst[members] = np.where(found.worst >= 0, np.flatnonzero(pattern)[found.worst], -1)
            score[members] = found.score
        active = active[(worst[active] >= 0) & (score[active] > THRESHOLD)]
        if active.size == 0:
            break
        keep[active, worst[active]] = False
        replaced[active] = True
        huber(active)
    final = {name: value.copy() for name, value in first.items()}
    answers = plain.copy()
    for members, pattern in groups(everything[replaced]):
        result = locate(anchors[pattern], ranges[np.ix_(members, pattern)], "levenberg-marquardt",
                        positions[members], bounds=bounds, full_output=True)
        answers[members] = result.positions
        final["converged"][members] = result.converged
        final["iterations"][members] = result.iterations + iterations[members]
        final["cost"][members] = result.cost
    return answers, final, keep


@pytest.mark.parametrize("serial_below", [0, 10**9])
def test_rejection_rounds_equal_the_per_pattern_rounds(serial_below, monkeypatch, rng):
    """Planted 1–6 m outliers on one or two anchors: several rounds and patterns, bit for bit.

    Both thread settings of the rounds (``SERIAL_BELOW``): the answers must not depend on them."""
    monkeypatch.setattr(_reject, "SERIAL_BELOW", serial_below)
    anchors = LAYOUTS["walls"](8, rng)
    ranges = noisy_ranges(anchors, tag_points(600, rng), rng)
    for _ in range(2):
        rows = rng.random(600) < 0.5
        ranges[rows, rng.integers(0, 8, rows.sum())] += rng.uniform(1.0, 6.0, rows.sum())
    ranges[rng.random(600) < 0.2, 3] = np.nan
    result = locate(anchors, ranges, "levenberg-marquardt-reject", bounds=ROOM, full_output=True,
                    threshold=THRESHOLD)
    answers, final, keep = reject_per_pattern(anchors, ranges, ROOM)
    dropped = np.count_nonzero(keep, axis=1) < np.count_nonzero(~np.isnan(ranges), axis=1)
    assert dropped.sum() > 200 and len(usable_patterns(keep)[0]) > 20
    assert np.any(np.count_nonzero(keep, axis=1) <= np.count_nonzero(~np.isnan(ranges), axis=1) - 2)
    np.testing.assert_array_equal(result.positions, answers)
    np.testing.assert_array_equal(result.converged, final["converged"])
    np.testing.assert_array_equal(result.iterations, final["iterations"])
    np.testing.assert_array_equal(result.cost, final["cost"])
