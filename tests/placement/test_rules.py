"""The fixed quadrature rules of the screen."""

from __future__ import annotations

import numpy as np
import pytest

from anchorplan.placement._rules import _closed_form_rule, chi3_rule, half_sphere_rule, sphere_rule


@pytest.mark.parametrize("order", [7, 11])
def test_closed_form_lebedev_rules_match_scipy(order):
    integrate = pytest.importorskip("scipy.integrate")
    if not hasattr(integrate, "lebedev_rule"):
        pytest.skip("scipy < 1.15 has no lebedev_rule")
    points, weights = _closed_form_rule(order)
    reference, reference_weights = integrate.lebedev_rule(order)
    distance = np.linalg.norm(points.T[:, None] - reference.T[None], axis=-1)
    match = distance.argmin(axis=1)
    assert sorted(match) == list(range(reference.shape[1]))
    assert distance.min(axis=1).max() < 1e-14
    np.testing.assert_allclose(weights, reference_weights[match], rtol=1e-14)


@pytest.mark.parametrize("order", [7, 11])
def test_sphere_rules_integrate_their_degree_exactly(order):
    # (1/4π) ∮ x^2a y^2b z^2c dΩ = (2a-1)!!(2b-1)!!(2c-1)!! / (2n+1)!!, n = a + b + c.
    def double_factorial(k):
        return 1.0 if k <= 0 else k * double_factorial(k - 2)

    for half in (False, True):
        directions, weights = (half_sphere_rule if half else sphere_rule)(order)
        for a, b, c in [(1, 0, 0), (1, 1, 0), (2, 1, 0), (1, 1, 1), (3, 0, 0)]:
            if 2 * (a + b + c) > order:
                continue
            exact = (double_factorial(2 * a - 1) * double_factorial(2 * b - 1) * double_factorial(2 * c - 1)
                     / double_factorial(2 * (a + b + c) + 1))
            x, y, z = directions.T
            assert weights @ (x ** (2 * a) * y ** (2 * b) * z ** (2 * c)) == pytest.approx(exact, rel=1e-13)


def test_chi3_rule_reproduces_the_moments_of_chi3():
    # Gauss in s = r²/2: exact for polynomials in r², close for the non-polynomial E r = √(8/π).
    radii, weights = chi3_rule(8)
    for power, moment in ((0, 1.0), (2, 3.0), (4, 15.0), (6, 105.0), (14, 2027025.0)):
        assert weights @ radii**power == pytest.approx(moment, rel=1e-11)
    assert weights @ radii == pytest.approx(np.sqrt(8 / np.pi), rel=3e-3)
