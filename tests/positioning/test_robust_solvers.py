"""Robust Levenberg–Marquardt (Huber, soft-L1, Cauchy) against scipy, and outlier rejection."""

from __future__ import annotations

import numpy as np
import pytest
from positioning_geometry import LAYOUTS, ROOM, noisy_ranges, tag_points, true_ranges
from scipy.optimize import least_squares

from anchorplan._errors import InputError
from anchorplan.pipeline._design import _check_solver_options
from anchorplan.positioning import SOLVERS, locate
from anchorplan.positioning._reject import score_residuals

ROBUST = {"huber": "levenberg-marquardt-huber", "soft_l1": "levenberg-marquardt-soft-l1",
          "cauchy": "levenberg-marquardt-cauchy"}


def robust_cost(position, anchors, ranges, loss, f_scale):
    """Σ C² ρ(e²/C²) [m²] with scipy's ρ, written independently of the kernel."""
    e = np.linalg.norm(position - anchors, axis=1) - ranges
    z = (e / f_scale) ** 2
    rho = {"huber": np.where(z <= 1, z, 2 * np.sqrt(z) - 1), "soft_l1": 2 * (np.sqrt(1 + z) - 1),
           "cauchy": np.log1p(z)}[loss]
    return f_scale**2 * np.sum(rho)


def outlier_problems(rng, n_points=40):
    """Spread anchors, Gaussian-ish ranges, one anchor per problem 1–3 m long; starts near the truth."""
    anchors = LAYOUTS["spread"](8, rng)
    points = tag_points(n_points, rng)
    ranges = noisy_ranges(anchors, points, rng)
    ranges[np.arange(n_points), rng.integers(0, 8, n_points)] += rng.uniform(1.0, 3.0, n_points)
    return anchors, points, ranges, points + rng.normal(0.0, 0.1, points.shape)


@pytest.mark.parametrize("loss", sorted(ROBUST))
@pytest.mark.parametrize("f_scale", [0.3, 1.0])
def test_robust_loss_agrees_with_scipy_least_squares(loss, f_scale):
    anchors, _, ranges, starts = outlier_problems(np.random.default_rng(1))
    result = locate(anchors, ranges, ROBUST[loss], starts, full_output=True, f_scale=f_scale)
    reference = np.array([
        least_squares(lambda p, r=r: np.linalg.norm(p - anchors, axis=1) - r, start, loss=loss, f_scale=f_scale,
                      xtol=1e-15, ftol=1e-15, gtol=1e-15).x
        for r, start in zip(ranges, starts)
    ])
    assert np.all(result.converged)
    # scipy stops on ftol with gradients ~1e-8 (ours: 1e-10 or less), so ~1e-6 m is the resolution.
    np.testing.assert_allclose(result.positions, reference, atol=2e-6, rtol=0)
    expected = [robust_cost(p, anchors, r, loss, f_scale) for p, r in zip(result.positions, ranges)]
    np.testing.assert_allclose(result.cost, expected, rtol=1e-9)


@pytest.mark.parametrize("name", sorted(ROBUST.values()))
def test_robust_losses_beat_plain_least_squares_on_outliers(name):
    anchors, points, ranges, _ = outlier_problems(np.random.default_rng(2), 300)
    plain = np.linalg.norm(locate(anchors, ranges) - points, axis=1)
    robust = np.linalg.norm(locate(anchors, ranges, name) - points, axis=1)
    assert np.median(robust) < 0.5 * np.median(plain)


@pytest.mark.parametrize("name", sorted(ROBUST.values()))
def test_huge_f_scale_is_plain_least_squares(name):
    """With C far above every residual ρ(z) ≈ z: the robust minimum is the least-squares one."""
    rng = np.random.default_rng(3)
    anchors = LAYOUTS["walls"](8, rng)
    ranges = noisy_ranges(anchors, tag_points(50, rng), rng)
    plain = locate(anchors, ranges, bounds=ROOM)
    robust = locate(anchors, ranges, name, bounds=ROOM, f_scale=1e4)
    np.testing.assert_allclose(robust, plain, atol=1e-6)


def test_rejection_removes_a_planted_5_m_outlier():
    rng = np.random.default_rng(4)
    anchors = LAYOUTS["walls"](8, rng)
    points = tag_points(200, rng)
    ranges = noisy_ranges(anchors, points, rng)
    bad = rng.integers(0, 8, len(points))
    ranges[np.arange(len(points)), bad] += 5.0
    result = locate(anchors, ranges, "levenberg-marquardt-reject", bounds=ROOM, full_output=True)
    # Mostly exactly the least-squares solve without the planted anchor (from another start: to ~µm).
    clean = ranges.copy()
    clean[np.arange(len(points)), bad] = np.nan
    without = locate(anchors, clean, bounds=ROOM)
    assert np.mean(np.linalg.norm(result.positions - without, axis=1) < 1e-6) >= 0.95
    error = np.mean(np.linalg.norm(result.positions - points, axis=1))
    assert error < 1.05 * np.mean(np.linalg.norm(without - points, axis=1))
    plain = locate(anchors, ranges, bounds=ROOM)
    assert error < 0.2 * np.mean(np.linalg.norm(plain - points, axis=1))


def test_rejection_keeps_clean_problems_and_four_anchors():
    rng = np.random.default_rng(5)
    anchors = LAYOUTS["walls"](8, rng)
    points = tag_points(100, rng)
    ranges = noisy_ranges(anchors, points, rng)
    plain = locate(anchors, ranges, bounds=ROOM, full_output=True)
    result = locate(anchors, ranges, "levenberg-marquardt-reject", bounds=ROOM, full_output=True, threshold=1e6)
    np.testing.assert_allclose(result.positions, plain.positions, atol=1e-6)
    # Four usable anchors: nothing may be dropped, whatever the residuals.
    four = ranges.copy()
    four[:, 4:] = np.nan
    four[:, 0] += 5.0
    worst, score, _ = score_residuals(anchors, four, locate(anchors, four))
    assert np.all(worst == -1) and np.all(score == 0.0)


def test_studentized_residual_matches_a_hand_computation():
    rng = np.random.default_rng(6)
    anchors = LAYOUTS["spread"](7, rng)
    point = tag_points(1, rng)
    ranges = noisy_ranges(anchors, point, rng)
    position = locate(anchors, ranges)
    worst, score, _ = score_residuals(anchors, ranges, position)
    delta = position[0] - anchors
    distance = np.linalg.norm(delta, axis=1)
    e = distance - ranges[0]
    jacobian = delta / distance[:, None]
    leverage = np.diag(jacobian @ np.linalg.inv(jacobian.T @ jacobian) @ jacobian.T)
    t = []
    for k in range(7):
        # s_(k)² from the residuals of a fit that leaves anchor k's residual out (n − 1 − 3 dof).
        s2 = (np.sum(e**2) - e[k] ** 2 / (1 - leverage[k])) / (7 - 4)
        t.append(abs(e[k]) / np.sqrt(s2 * (1 - leverage[k])))
    assert worst[0] == int(np.argmax(t))
    np.testing.assert_allclose(score[0], max(t), rtol=1e-9)


@pytest.mark.parametrize("name", ["levenberg-marquardt-huber", "levenberg-marquardt-reject"])
def test_robust_options_are_checked_with_units(name):
    field = "f_scale" if name.endswith("huber") else "threshold"
    model = SOLVERS[name].options_model
    assert "[m]" in model.model_fields[field].description or "[-]" in model.model_fields[field].description
    steps = {name: SOLVERS[name]}
    _check_solver_options(steps, {name: {field: 0.5}})
    with pytest.raises(InputError, match=field):
        _check_solver_options(steps, {name: {field: -1.0}})
    with pytest.raises(InputError):
        _check_solver_options(steps, {name: {"unknown": 1.0}})


def test_noise_free_ranges_are_recovered_by_every_robust_solver():
    rng = np.random.default_rng(7)
    anchors = LAYOUTS["walls"](8, rng)
    points = tag_points(30, rng)
    for name in [*ROBUST.values(), "levenberg-marquardt-reject"]:
        positions = locate(anchors, true_ranges(anchors, points), name, bounds=ROOM)
        np.testing.assert_allclose(positions, points, atol=1e-6)
