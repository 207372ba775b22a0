"""``levenberg-marquardt-reject``'s passes against the solves they stand for, bit for bit.

``score_and_step`` (the scores and the first least-squares iteration in one pass) against the LM
lane kernel run from the same answers; the reject solver's fast path (the least-squares answer
kept where every residual is within C, off the box's walls) and its Huber path against the
solves they replace; the Cauchy lanes' vectorised log1p against the scalar one.
"""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit
from positioning_geometry import ROOM, noisy_ranges, tag_points, true_ranges, wall_anchors

from anchorplan.positioning import locate
from anchorplan.positioning._least_squares import levenberg_marquardt
from anchorplan.positioning._lm_evaluate import _log1p_lanes
from anchorplan.positioning._lm_layout import _LPRODUCT, _LSIZE
from anchorplan.positioning._lsq_common import BLOCK
from anchorplan.positioning._score_pass import score_and_step, score_residuals

F_SCALE = 0.2


def problems(seed, n_points=3000, n_anchors=8, outliers=True, near_walls=False, masks=True):
    """Wall anchors, noisy ranges; 5 % of the ranges 0.5–6 m long and (``masks``) 2 % NaN if ``outliers``;
    tags within 0.3 m of a wall, the floor or the ceiling if ``near_walls``."""
    rng = np.random.default_rng(seed)
    anchors = wall_anchors(n_anchors, rng)
    points = tag_points(n_points, rng, margin=0.0)
    if near_walls:
        axis = rng.integers(0, 3, n_points)
        high = rng.integers(0, 2, n_points) == 1
        depth = rng.uniform(0.0, 0.3, n_points)
        points[np.arange(n_points), axis] = np.where(high, ROOM[1][axis] - depth, ROOM[0][axis] + depth)
    ranges = noisy_ranges(anchors, points, rng)
    if outliers:
        hit = rng.random(ranges.shape) < 0.05
        ranges[hit] += rng.uniform(0.5, 6.0, hit.sum())
        if masks:
            ranges[rng.random(ranges.shape) < 0.02] = np.nan
    return anchors, ranges


def assert_same(result, expected, rows):
    np.testing.assert_array_equal(result.positions[rows], expected.positions[rows])
    np.testing.assert_array_equal(result.cost[rows], expected.cost[rows])
    np.testing.assert_array_equal(result.iterations[rows], expected.iterations[rows])
    np.testing.assert_array_equal(result.converged[rows], expected.converged[rows])
    np.testing.assert_array_equal(result.unlocalizable[rows], expected.unlocalizable[rows])


@pytest.mark.parametrize("outliers", [False, True])
@pytest.mark.parametrize("near_walls", [False, True])
@pytest.mark.parametrize("max_iterations", [50, 1, 0])
def test_first_step_is_the_lane_kernels_solve_where_it_stopped(outliers, near_walls, max_iterations):
    anchors, ranges = problems(3, outliers=outliers, near_walls=near_walls)
    box = ROOM if near_walls else None
    # Start from the Huber answers, as reject does (and from the raw linear starts: farther away).
    for solver in ("levenberg-marquardt-huber", None):
        answers = locate(anchors, ranges, solver, bounds=box) if solver else locate(
            anchors, ranges, "levenberg-marquardt", bounds=box, max_iterations=0)
        step = score_and_step(anchors, ranges, answers, box, max_iterations=max_iterations)
        full = levenberg_marquardt(anchors, ranges, answers, box, max_iterations=max_iterations)
        stopped = ~step.running
        assert_same(step.result, full, stopped)
        # Still running after one iteration: the full solve took more than one.
        assert np.all(full.iterations[step.running] > 1)
        if max_iterations > 1 and solver:
            # From the Huber answer nearly every solve stops at once, except where a residual
            # beyond C pulls the least-squares answer away or a wall stalled the Huber solve.
            assert stopped.mean() > (0.5 if outliers else 0.75 if near_walls else 0.9)


@pytest.mark.parametrize("near_walls", [False, True])
def test_scores_do_not_depend_on_the_step(near_walls):
    anchors, ranges = problems(4, near_walls=near_walls)
    answers = locate(anchors, ranges, "levenberg-marquardt-huber", bounds=ROOM if near_walls else None)
    limits = np.full(anchors.shape[0] + 1, 8.0)
    with_step = score_and_step(anchors, ranges, answers, thresholds=limits)
    scores_only = score_and_step(anchors, ranges, answers, thresholds=limits, with_step=False)
    np.testing.assert_array_equal(with_step.scores.worst, scores_only.scores.worst)
    np.testing.assert_array_equal(with_step.scores.usable, scores_only.scores.usable)
    np.testing.assert_array_equal(with_step.drop, scores_only.drop)
    np.testing.assert_array_equal(with_step.inside, scores_only.inside)
    np.testing.assert_allclose(with_step.scores.score, scores_only.scores.score, rtol=1e-12)
    assert with_step.drop.any() and not with_step.drop.all()


def test_inside_means_every_residual_within_f_scale_off_the_walls():
    anchors, ranges = problems(5, near_walls=True)
    answers = locate(anchors, ranges, bounds=ROOM)
    found = score_and_step(anchors, ranges, answers, ROOM, with_step=False, f_scale=F_SCALE).inside
    residuals = np.abs(true_ranges(anchors, answers) - ranges)
    on_wall = np.any((answers == ROOM[0]) | (answers == ROOM[1]), axis=1)
    enough = np.sum(~np.isnan(ranges), axis=1) >= 4
    expected = np.all(np.nan_to_num(residuals) <= F_SCALE, axis=1) & ~on_wall & enough
    np.testing.assert_array_equal(found, expected)
    assert expected.any() and (~expected).any() and (on_wall & ~expected).any()


@pytest.mark.parametrize("near_walls", [False, True])
@pytest.mark.parametrize(("n_anchors", "outliers"), [(4, True), (8, False)])
def test_reject_keeps_the_least_squares_answer_where_it_is_inside_else_solves_from_huber(near_walls, n_anchors,
                                                                                         outliers):
    """Where no anchor is dropped (K = 4; or clean ranges and a huge threshold, except where the
    residuals at the Huber answer score +inf, which at a Huber answer they can): the LS answer
    where all residuals are within C off the walls (a Huber minimum too); elsewhere least squares
    from the Huber answer, the solve this solver always did before."""
    anchors, ranges = problems(6, n_anchors=n_anchors, near_walls=near_walls, outliers=outliers)
    box = ROOM if near_walls else None
    result = locate(anchors, ranges, "levenberg-marquardt-reject", bounds=box, full_output=True, threshold=1e6)
    plain = locate(anchors, ranges, "levenberg-marquardt", bounds=box, full_output=True)
    inside = score_and_step(anchors, ranges, plain.positions, box, with_step=False, f_scale=F_SCALE).inside
    fast = inside & plain.converged
    huber = locate(anchors, ranges, "levenberg-marquardt-huber", bounds=box, full_output=True)
    polished = levenberg_marquardt(anchors, ranges, huber.positions, box)
    kept = score_residuals(anchors, ranges, huber.positions).score <= 1e6
    fast &= score_residuals(anchors, ranges, plain.positions).score <= 1e6
    np.testing.assert_array_equal(result.positions[fast], plain.positions[fast])
    np.testing.assert_array_equal(result.cost[fast], plain.cost[fast])
    np.testing.assert_array_equal(result.iterations[fast], plain.iterations[fast])
    slow = ~(inside & plain.converged) & kept
    np.testing.assert_array_equal(result.positions[slow], polished.positions[slow])
    np.testing.assert_array_equal(result.cost[slow], polished.cost[slow])
    np.testing.assert_array_equal(result.iterations[slow],
                                  (polished.iterations + huber.iterations + plain.iterations)[slow])
    assert fast.sum() > 100 and slow.sum() >= 10


def test_score_residuals_is_the_scoring_pass():
    anchors, ranges = problems(7)
    answers = locate(anchors, ranges, "levenberg-marquardt-huber")
    scores = score_residuals(anchors, ranges, answers)
    again = score_and_step(anchors, ranges, answers).scores
    np.testing.assert_array_equal(scores.worst, again.worst)
    np.testing.assert_allclose(scores.score, again.score, rtol=1e-12)


@njit(error_model="numpy")
def _scalar_log1p(values):
    out = np.empty_like(values)
    for i in range(values.size):
        out[i] = np.log1p(values[i])
    return out


@njit(error_model="numpy")
def _lane_log1p(values):
    out = np.empty_like(values)
    state = np.zeros(_LSIZE)
    for first in range(0, values.size, BLOCK):
        for j in range(BLOCK):
            state[_LPRODUCT + j] = values[first + j]
        _log1p_lanes(state, _LPRODUCT)
        for j in range(BLOCK):
            out[first + j] = state[_LPRODUCT + j]
    return out


def test_lane_log1p_is_libms():
    """Around every branch of fdlibm's log1p: within an ulp of libm's everywhere, its bits nearly
    everywhere (all of them where libm is glibc's FMA build, as on the development machines)."""
    rng = np.random.default_rng(8)
    pieces = [
        10.0 ** rng.uniform(-20, 70, 200_000),
        rng.uniform(0.0, 3.0, 200_000),
        (2.0 ** np.arange(-40, 120)[:, None] * (1 + rng.uniform(-1e-5, 1e-5, (160, 400)))).ravel(),
        ((2.0 ** np.arange(1, 60)[:, None]) * (1 + rng.uniform(-4e-6, 2e-6, (59, 400))) - 1).ravel(),
        ((np.sqrt(2.0) * 2.0 ** np.arange(0, 60)[:, None] - 1) * (1 + rng.uniform(-1e-6, 1e-6, (60, 400)))).ravel(),
        np.array([0.0, 2.0**-60, 2.0**-54, 2.0**-29, 2.0**53, 2.0**53 + 2, 1.0, 1e300, np.inf, np.nan]),
    ]
    values = np.abs(np.concatenate(pieces))
    values = np.concatenate([values, np.zeros(-values.size % BLOCK)])
    expected, found = _scalar_log1p(values), _lane_log1p(values)
    finite = np.isfinite(expected)
    np.testing.assert_array_equal(np.isnan(found), np.isnan(expected))
    np.testing.assert_array_equal(found[~finite & ~np.isnan(expected)], expected[~finite & ~np.isnan(expected)])
    ulps = np.abs(found[finite] - expected[finite]) / np.spacing(np.abs(expected[finite]) + 1e-300)
    assert ulps.max() <= 1.0
    assert np.mean(found[finite] == expected[finite]) > 0.999
