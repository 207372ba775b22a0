"""Every registered solver recovers analytic positions and reports honest diagnostics."""

from __future__ import annotations

import numpy as np
import pytest
from positioning_geometry import LAYOUTS, ROOM, noisy_ranges, tag_points, true_ranges

from anchorplan.positioning import SOLVERS, locate, range_cost

SOLVER_NAMES = sorted(SOLVERS)
# With scipy's defaults Nelder–Mead stops once the simplex spans 1e-4 m and its costs 1e-4 m²,
# which along a weakly observable z can still be centimetres off: recovery tests tighten it.
TIGHT = {
    "nelder-mead": {"xatol": 1e-9, "fatol": 1e-14, "maxiter": 3000, "maxfev": 3000},
    "gauss-newton": {"max_iterations": 200},
    "levenberg-marquardt": {},
}
TOLERANCE = {"nelder-mead": 1e-6, "gauss-newton": 1e-6, "levenberg-marquardt": 1e-6}
# The robust and rejecting variants use LM's stopping rule; on noise-free ranges every loss has
# its minimum at the truth.
for _name in SOLVER_NAMES:
    TIGHT.setdefault(_name, {})
    TOLERANCE.setdefault(_name, 1e-6)
ROBUST_COST = {"levenberg-marquardt-huber", "levenberg-marquardt-soft-l1", "levenberg-marquardt-cauchy"}
"""Solvers whose ``cost`` is a robust objective rather than Σ e² (all robust losses equal it at zero residuals)."""


def perturbed_starts(points: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """The truth moved by ~0.3 m, kept 5 cm inside the room (a start on the face that holds
    coplanar anchors would sit on a saddle of the symmetric cost)."""
    return np.clip(points + rng.normal(0.0, 0.3, points.shape), ROOM[0] + 0.05, ROOM[1] - 0.05)


@pytest.mark.parametrize("solver", SOLVER_NAMES)
@pytest.mark.parametrize("n_anchors", [4, 6, 8, 12])
@pytest.mark.parametrize("layout", ["walls", "spread"])
@pytest.mark.parametrize("start", ["linear", "perturbed"])
def test_recovers_noise_free_positions(solver, n_anchors, layout, start):
    """From the linear start (exact here) and from the truth moved by ~0.3 m."""
    rng = np.random.default_rng(1000 * n_anchors + len(layout))
    anchors = LAYOUTS[layout](n_anchors, rng)
    points = tag_points(40, rng)
    initial = "linear" if start == "linear" else perturbed_starts(points, rng)
    # Away from the linear start, the weak (nearly flat) layouts of a 3 m high room have a mirror
    # local minimum; the documented remedy is the mirror restart.
    multistart = start != "linear"
    result = locate(
        anchors,
        true_ranges(anchors, points),
        solver,
        initial,
        bounds=ROOM,
        full_output=True,
        multistart=multistart,
        **TIGHT[solver],
    )
    error = np.linalg.norm(result.positions - points, axis=1)
    assert np.max(error) < TOLERANCE[solver]
    assert np.all(result.converged)
    np.testing.assert_allclose(
        result.cost, range_cost(anchors, true_ranges(anchors, points), result.positions), rtol=1e-9, atol=1e-20
    )


@pytest.mark.parametrize("solver", SOLVER_NAMES)
@pytest.mark.parametrize("n_anchors", [4, 8, 12])
def test_coplanar_anchors_with_bounds_give_the_room_side(solver, n_anchors, rng):
    """Ceiling anchors: the range cost is symmetric about z = 3 m; bounds select the room side.

    (The centroid start lies on the symmetry plane, a saddle of the cost, so it is not used.)
    """
    anchors = LAYOUTS["ceiling"](n_anchors, rng)
    points = tag_points(40, rng)
    ranges = true_ranges(anchors, points)
    for start in ("linear", perturbed_starts(points, rng)):
        positions = locate(anchors, ranges, solver, start, bounds=ROOM, **TIGHT[solver])
        recovered = np.linalg.norm(positions - points, axis=1) < TOLERANCE[solver]
        if solver == "nelder-mead":
            # scipy's bound handling clips trial points onto the ceiling face, which holds the
            # anchors and is a saddle of the symmetric cost: a simplex can collapse there.
            assert np.mean(recovered) >= 0.95
        else:
            assert np.all(recovered)


@pytest.mark.parametrize("solver", SOLVER_NAMES)
def test_coplanar_anchors_without_bounds_give_either_mirror(solver, rng):
    """Without bounds the mirror image across the anchors' plane is an equally valid answer."""
    anchors = LAYOUTS["ceiling"](6, rng)
    points = tag_points(40, rng)
    mirrored = points * np.array([1.0, 1.0, -1.0]) + np.array([0.0, 0.0, 6.0])
    start = points + rng.normal(0.0, 0.3, points.shape)
    start[::2, 2] = 6.0 - start[::2, 2]  # half of the starts above the ceiling
    positions = locate(anchors, true_ranges(anchors, points), solver, start, **TIGHT[solver])
    error = np.minimum(np.linalg.norm(positions - points, axis=1), np.linalg.norm(positions - mirrored, axis=1))
    assert np.max(error) < TOLERANCE[solver]


@pytest.mark.parametrize("solver", SOLVER_NAMES)
def test_noisy_ranges_reach_the_least_squares_optimum(solver, rng):
    if solver in ROBUST_COST:
        pytest.skip("a robust loss has another optimum (tests/positioning/test_robust_solvers.py)")
    anchors = LAYOUTS["walls"](8, rng)
    points = tag_points(200, rng)
    ranges = noisy_ranges(anchors, points, rng)
    result = locate(anchors, ranges, solver, full_output=True)
    reference = locate(anchors, ranges, "levenberg-marquardt", full_output=True, multistart=True)
    assert np.all(np.isfinite(result.positions))
    # Nelder–Mead stops on a 1e-4 simplex, so its cost may sit slightly above the optimum.
    slack = 1e-6 if solver == "nelder-mead" else 1e-12
    worse = result.cost > reference.cost * (1 + 1e-9) + slack
    assert np.mean(worse) < 0.02
    assert np.sqrt(np.mean(np.sum((result.positions - points) ** 2, axis=1))) < 0.5


@pytest.mark.parametrize("solver", ["gauss-newton", "levenberg-marquardt"])
def test_iteration_limit_reports_not_converged(solver, rng):
    anchors = LAYOUTS["walls"](8, rng)
    points = tag_points(50, rng)
    ranges = noisy_ranges(anchors, points, rng)
    result = locate(anchors, ranges, solver, "centroid", full_output=True, max_iterations=1)
    assert not np.any(result.converged)
    assert np.all(result.iterations == 1)
    np.testing.assert_allclose(result.cost, range_cost(anchors, ranges, result.positions), rtol=1e-12)


def test_nelder_mead_budget_reports_not_converged(rng):
    anchors = LAYOUTS["walls"](8, rng)
    points = tag_points(50, rng)
    result = locate(anchors, true_ranges(anchors, points), "nelder-mead", "centroid", full_output=True, maxiter=5)
    assert not np.any(result.converged)
    assert np.all(result.iterations == 5)


@pytest.mark.parametrize("solver", SOLVER_NAMES)
def test_nan_range_masks_that_anchor(solver, rng):
    """A NaN range drops that anchor from that problem only; the others are untouched."""
    anchors = LAYOUTS["walls"](6, rng)
    points = tag_points(10, rng)
    ranges = true_ranges(anchors, points)
    ranges[3, 2] = np.nan
    result = locate(anchors, ranges, solver, full_output=True, **TIGHT[solver])
    assert np.all(result.converged) and result.n_unlocalizable == 0
    np.testing.assert_allclose(result.positions, points, atol=TOLERANCE[solver])
    unmasked = locate(anchors, np.delete(ranges, 3, axis=0), solver, full_output=True, **TIGHT[solver])
    np.testing.assert_array_equal(np.delete(result.positions, 3, axis=0), unmasked.positions)


@pytest.mark.parametrize("solver", ["gauss-newton", "levenberg-marquardt", "nelder-mead"])
def test_bounds_keep_every_answer_inside_the_box(solver, rng):
    anchors = LAYOUTS["walls"](5, rng)
    points = tag_points(300, rng, margin=0.0)
    ranges = noisy_ranges(anchors, points, rng) + 0.5  # biased ranges pull answers outside
    positions = locate(anchors, ranges, solver, bounds=ROOM)
    assert np.all(positions >= ROOM[0]) and np.all(positions <= ROOM[1])


def test_multistart_escapes_the_mirror_minimum(rng):
    """Near-coplanar ceiling anchors, started above the ceiling: one start ends in the mirror basin."""
    anchors = LAYOUTS["ceiling"](6, rng)
    anchors[:, 2] += rng.uniform(-0.1, 0.1, 6)
    points = tag_points(100, rng)
    ranges = true_ranges(anchors, points)
    above = points * np.array([1.0, 1.0, -1.0]) + np.array([0.0, 0.0, 6.0])
    for solver in ("levenberg-marquardt", "gauss-newton", "nelder-mead"):
        single = locate(anchors, ranges, solver, above, full_output=True, **TIGHT[solver])
        multi = locate(anchors, ranges, solver, above, full_output=True, multistart=True, **TIGHT[solver])
        assert np.mean(np.linalg.norm(single.positions - points, axis=1) > 0.1) > 0.5
        assert np.all(multi.cost <= single.cost)
        assert np.max(np.linalg.norm(multi.positions - points, axis=1)) < TOLERANCE[solver]
