"""The planar refinement under a robust loss, and the planar residual rejection."""

import numpy as np
import pandas as pd
import pytest
import validation_synthetic as synthetic
from scipy.optimize import least_squares

from anchorplan.positioning import locate, loss_terms
from anchorplan.validation import planar_least_squares, validate
from anchorplan.validation._planar_robust import (
    PlanarObjective,
    planar_objective,
    planar_refine,
    planar_reject,
    worst_planar_anchors,
)
from anchorplan.validation._solve import SolverSetup, solve_epochs

HEIGHT = 1.1
SPREAD = np.array([[0.0, 0.0, 0.5], [20.0, 0.0, 2.5], [20.0, 10.0, 0.5], [0.0, 10.0, 2.5], [10.0, -3.0, 1.5],
                   [10.0, 13.0, 3.0]])
"""Six anchors around a 20 × 10 m area, at several heights."""
CLUSTER = np.array([[2.58, 0.87, 1.97], [2.58, -0.87, 1.97], [2.58, -0.87, 0.5], [0.69, 0.87, 0.5]])
"""The DW1000 runs' four anchors (within 2 m of each other; tags up to 40 m away)."""
LOSSES = ["linear", "huber", "soft_l1", "cauchy"]


def problems(anchors, tags, seed, outlier_share=0.15, sigma=0.05):
    """Ranges with Gaussian scatter and short outliers of 3–8 m (as on the DW1000 runs); starts near the truth."""
    rng = np.random.default_rng(seed)
    ranges = np.linalg.norm(tags[:, None] - anchors, axis=-1) + rng.normal(0.0, sigma, (len(tags), len(anchors)))
    outlier = rng.random(ranges.shape) < outlier_share
    ranges[outlier] -= rng.uniform(3.0, 8.0, outlier.sum())
    start = tags + np.column_stack([rng.normal(0.0, 0.3, (len(tags), 2)), np.zeros(len(tags))])
    return ranges, start


def scipy_planar(anchors, ranges, start, loss, f_scale=0.2):
    """scipy.optimize.least_squares with z fixed at HEIGHT (the independent reference)."""
    return least_squares(lambda p: np.linalg.norm(np.r_[p, HEIGHT] - anchors, axis=1) - ranges, start[:2],
                         loss=loss, f_scale=f_scale, xtol=1e-15, ftol=1e-15, gtol=1e-15).x


def test_loss_terms_are_scipys_rho_by_hand():
    e = np.array([0.0, 0.05, -0.19, 0.2, -0.3, 5.0])
    c = 0.2
    z = e**2 / c**2
    expected = {
        "linear": (e**2, np.ones_like(e)),
        "huber": (c**2 * np.where(z <= 1, z, 2 * np.sqrt(z) - 1), np.minimum(1.0, c / np.maximum(np.abs(e), 1e-300))),
        "soft_l1": (c**2 * 2 * (np.sqrt(1 + z) - 1), 1 / np.sqrt(1 + z)),
        "cauchy": (c**2 * np.log1p(z), 1 / (1 + z)),
    }
    for loss, (terms, weights) in expected.items():
        got_terms, got_weights, _ = loss_terms(e, loss, c)
        assert np.allclose(got_terms, terms, rtol=1e-14, atol=0), loss
        assert np.allclose(got_weights, weights, rtol=1e-14, atol=0), loss


@pytest.mark.parametrize("loss", LOSSES)
def test_planar_solve_matches_scipy_least_squares_per_loss(loss):
    rng = np.random.default_rng(21)
    tags = np.column_stack([rng.uniform(1, 19, 80), rng.uniform(1, 9, 80), np.full(80, HEIGHT)])
    ranges, start = problems(SPREAD, tags, seed=22)
    positions, converged = planar_least_squares(SPREAD, ranges, HEIGHT, start, loss=loss, f_scale=0.2)
    assert np.all(positions[:, 2] == HEIGHT)
    # Plain least squares keeps its Gauss–Newton matrix (its numbers are published): on metres of
    # outlier residual it converges linearly and a few problems run out of iterations.
    assert converged.mean() >= (0.9 if loss == "linear" else 1.0)
    for i in np.flatnonzero(converged):
        assert np.allclose(positions[i, :2], scipy_planar(SPREAD, ranges[i], start[i], loss), atol=1e-6, rtol=0)


@pytest.mark.parametrize("loss", ["huber", "soft_l1", "cauchy"])
def test_robust_planar_solve_lowers_the_error_of_problems_with_an_outlier(loss):
    rng = np.random.default_rng(23)
    tags = np.column_stack([rng.uniform(1, 19, 300), rng.uniform(1, 9, 300), np.full(300, HEIGHT)])
    ranges, start = problems(SPREAD, tags, seed=24)
    error = {name: np.linalg.norm(planar_least_squares(SPREAD, ranges, HEIGHT, start, loss=name)[0][:, :2] - tags[:, :2],
                                  axis=1).mean() for name in ("linear", loss)}
    assert error[loss] < 0.5 * error["linear"]


@pytest.mark.parametrize("loss", ["huber", "soft_l1", "cauchy"])
def test_planar_solve_on_the_clustered_anchors_ends_at_a_minimum(loss):
    """Four anchors within 2 m, tags up to 40 m away: the valley is long and flat, local minima abound.

    Where it reports convergence, scipy started from its answer stays there (a stationary point of the
    same robust cost); it converges in nearly all problems within its 100 iterations."""
    rng = np.random.default_rng(25)
    tags = np.column_stack([rng.uniform(-5, 40, 200), rng.uniform(-5, 5, 200), np.full(200, HEIGHT)])
    ranges, start = problems(CLUSTER, tags, seed=26, outlier_share=0.05)
    positions, converged = planar_least_squares(CLUSTER, ranges, HEIGHT, start, loss=loss)
    assert converged.mean() >= 0.97
    for i in np.flatnonzero(converged):
        assert np.allclose(positions[i, :2], scipy_planar(CLUSTER, ranges[i], positions[i], loss), atol=1e-6, rtol=0)


@pytest.mark.parametrize("loss", LOSSES)
def test_a_nan_range_masks_its_anchor(loss):
    rng = np.random.default_rng(27)
    tags = np.column_stack([rng.uniform(1, 19, 40), rng.uniform(1, 9, 40), np.full(40, HEIGHT)])
    ranges, start = problems(SPREAD, tags, seed=28)
    masked = ranges.copy()
    masked[:, 2] = np.nan
    expected, _ = planar_least_squares(np.delete(SPREAD, 2, axis=0), np.delete(ranges, 2, axis=1), HEIGHT, start, loss=loss)
    got, converged = planar_least_squares(SPREAD, masked, HEIGHT, start, loss=loss)
    assert converged.all()
    assert np.allclose(got, expected, atol=1e-7, rtol=0)


def test_planar_studentized_residuals_by_hand():
    rng = np.random.default_rng(29)
    tags = np.column_stack([rng.uniform(1, 19, 30), rng.uniform(1, 9, 30), np.full(30, HEIGHT)])
    ranges, _ = problems(SPREAD, tags, seed=30, outlier_share=0.1)
    ranges[0, 1] = np.nan
    # At the least-squares answer, where the deletion formula holds (and s_(k)² > 0).
    positions, _ = planar_least_squares(SPREAD, ranges, HEIGHT, tags)
    worst, score = worst_planar_anchors(SPREAD, ranges, positions)
    for i in range(30):
        usable = np.flatnonzero(~np.isnan(ranges[i]))
        delta = positions[i] - SPREAD[usable]
        d = np.linalg.norm(delta, axis=1)
        e = d - ranges[i, usable]
        jacobian = delta[:, :2] / d[:, None]
        hat = np.diag(jacobian @ np.linalg.inv(jacobian.T @ jacobian) @ jacobian.T)
        n = len(usable)
        s2 = (np.sum(e**2) - e**2 / (1 - hat)) / (n - 3)
        t = np.abs(e) / np.sqrt(s2 * (1 - hat))
        assert worst[i] == usable[np.argmax(t)]
        assert score[i] == pytest.approx(t.max(), rel=1e-9)


def test_planar_studentized_residuals_need_four_anchors():
    tags = np.array([[5.0, 5.0, HEIGHT]])
    ranges = np.linalg.norm(tags[:, None] - SPREAD[:3], axis=-1) + np.array([[0.01, -0.02, 3.0]])
    worst, score = worst_planar_anchors(SPREAD[:3], ranges, tags)
    assert worst[0] == -1 and score[0] == 0.0


def test_planar_reject_drops_the_planted_outlier_and_solves_least_squares_without_it():
    rng = np.random.default_rng(31)
    m = 200
    tags = np.column_stack([rng.uniform(1, 19, m), rng.uniform(1, 9, m), np.full(m, HEIGHT)])
    ranges, start = problems(SPREAD, tags, seed=32, outlier_share=0.0)
    planted = rng.random(m) < 0.5
    which = rng.integers(0, len(SPREAD), m)
    ranges[planted, which[planted]] -= 5.0
    positions, kept = planar_reject(SPREAD, ranges, HEIGHT, start)
    dropped = ~kept
    right = planted & dropped[np.arange(m), which] & (dropped.sum(axis=1) == 1)
    assert right.mean() >= 0.95 * planted.mean()
    # Gaussian problems: a wrong drop per round has probability ≈ significance (0.01).
    assert dropped[~planted].any(axis=1).mean() <= 0.03
    for i in np.flatnonzero(right):
        use = kept[i]
        reference = scipy_planar(SPREAD[use], ranges[i, use], tags[i], "linear")
        assert np.allclose(positions[i, :2], reference, atol=1e-6, rtol=0)
    error = np.linalg.norm(positions[:, :2] - tags[:, :2], axis=1)
    plain = np.linalg.norm(planar_least_squares(SPREAD, ranges, HEIGHT, start)[0][:, :2] - tags[:, :2], axis=1)
    assert error[planted].mean() < 0.2 * plain[planted].mean()


def test_planar_reject_threshold_option():
    rng = np.random.default_rng(33)
    tags = np.column_stack([rng.uniform(1, 19, 50), rng.uniform(1, 9, 50), np.full(50, HEIGHT)])
    ranges, start = problems(SPREAD, tags, seed=34, outlier_share=0.0)
    # A tiny threshold drops an anchor every round, down to the 3 a planar solve keeps; a huge one none.
    _, kept = planar_reject(SPREAD, ranges, HEIGHT, start, threshold=1e-9)
    assert np.all(kept.sum(axis=1) == 3)
    _, kept = planar_reject(SPREAD, ranges, HEIGHT, start, threshold=1e9)
    assert kept.all()


def test_planar_objective_follows_the_registry():
    assert planar_objective("levenberg-marquardt", {}) == PlanarObjective()
    assert planar_objective("nelder-mead", {}).plain and planar_objective("gauss-newton", {}).plain
    assert planar_objective("levenberg-marquardt-huber", {}).loss == "huber"
    assert planar_objective("levenberg-marquardt-soft-l1", {"f_scale": 0.5}) == PlanarObjective("soft_l1", 0.5)
    assert planar_objective("levenberg-marquardt-cauchy", {}).loss == "cauchy"
    reject = planar_objective("levenberg-marquardt-reject", {"threshold": 12.0, "f_scale": 0.3})
    assert reject == PlanarObjective("linear", 0.3, True, 12.0) and not reject.plain


@pytest.mark.parametrize("solver, loss", [("levenberg-marquardt-huber", "huber"), ("levenberg-marquardt-cauchy", "cauchy")])
def test_solve_epochs_refines_a_robust_solvers_start_under_its_loss(solver, loss):
    rng = np.random.default_rng(35)
    tags = np.column_stack([rng.uniform(1, 19, 60), rng.uniform(1, 9, 60), np.full(60, HEIGHT)])
    ranges, _ = problems(SPREAD, tags, seed=36)
    setup = SolverSetup(SPREAD, solver, "linear", {}, np.array([[-5.0, -5.0, 0.0], [25.0, 15.0, 3.0]]), HEIGHT)
    got = solve_epochs(setup, ranges)
    box = setup.bounds.copy()
    box[:, 2] = HEIGHT
    start = locate(SPREAD, ranges, solver, "linear", bounds=box)
    expected, _ = planar_least_squares(SPREAD, ranges, HEIGHT, start, setup.bounds[:, :2], loss=loss)
    assert np.array_equal(got, expected)
    plain = solve_epochs(SolverSetup(SPREAD, "levenberg-marquardt", "linear", {}, setup.bounds, HEIGHT), ranges)
    assert np.abs(got - plain).max() > 0.1


def test_a_robust_loss_leaves_three_anchor_problems_to_least_squares():
    rng = np.random.default_rng(39)
    tags = np.column_stack([rng.uniform(1, 19, 60), rng.uniform(1, 9, 60), np.full(60, HEIGHT)])
    ranges, start = problems(SPREAD[:4], tags, seed=40)
    ranges[:30, 3] = np.nan
    got = planar_refine(SPREAD[:4], ranges, HEIGHT, start, None, PlanarObjective("huber"))
    plain, _ = planar_least_squares(SPREAD[:4], ranges[:30], HEIGHT, start[:30])
    huber, _ = planar_least_squares(SPREAD[:4], ranges[30:], HEIGHT, start[30:], loss="huber")
    assert np.array_equal(got[:30], plain) and np.array_equal(got[30:], huber)
    assert np.abs(huber - planar_least_squares(SPREAD[:4], ranges[30:], HEIGHT, start[30:])[0]).max() > 0.1


def test_validate_with_a_robust_solver_lowers_the_measured_planar_error(tmp_path):
    path = synthetic.write_static(tmp_path, tag_height=1.2)
    table = pd.read_csv(tmp_path / "static.csv")
    rng = np.random.default_rng(37)
    outlier = (rng.random(len(table)) < 0.05) & (table["range"] > 9.0)
    table.loc[outlier, "range"] -= rng.uniform(3.0, 8.0, outlier.sum())
    table.to_csv(tmp_path / "static.csv", index=False)
    errors = {}
    for solver in ("levenberg-marquardt", "levenberg-marquardt-huber", "levenberg-marquardt-reject"):
        text = path.read_text().replace("solver: levenberg-marquardt", f"solver: {solver}")
        (tmp_path / f"{solver}.yaml").write_text(text)
        result = validate(tmp_path / f"{solver}.yaml")
        measured = result.static.localizations
        errors[solver] = measured[measured["source"] == "measured"]["error"].mean()
        assert ("planar least squares under its huber loss" in result.notes[0]) == (solver == "levenberg-marquardt-huber")
    assert errors["levenberg-marquardt-huber"] < 0.7 * errors["levenberg-marquardt"]
    assert errors["levenberg-marquardt-reject"] < 0.7 * errors["levenberg-marquardt"]
