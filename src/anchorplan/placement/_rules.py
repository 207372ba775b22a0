"""Fixed quadrature rules for the norm of a 3-D Gaussian error: sphere directions × χ₃ radii.

A Gaussian error e = b + L z (L Lᵀ = C, z ~ N(0, I₃)) is written z = r ω with r ~ χ₃ and ω
uniform on the unit sphere, independent. Every statistic of ‖e‖ is then an average over
directions ω of a one-dimensional integral over r, which the screen takes with a fixed rule:

* directions: a Lebedev rule of the sphere (exact for spherical polynomials up to its order);
* radii, only where a closed form is missing (the mean with a bias b ≠ 0): the Gauss rule of the
  χ₃ density p(r) = √(2/π) r² e^{-r²/2} (generalised Gauss–Laguerre in s = r²/2, α = 1/2).

Both rules are exact in the limit of their size, so the screen's predictions converge to the
exact values of the Gaussian model as ``sphere_order`` grows.
"""

from __future__ import annotations

import itertools
from functools import cache

import numpy as np

#: Default Lebedev order: 26 directions (13 antipodal pairs); tests/placement check the mean
#: error against Carlson's R_G within 0.5 % for bound covariances with axis ratios up to 10.
DEFAULT_SPHERE_ORDER = 7
#: Default Lebedev order for F(ε): 50 directions (25 pairs); F's integrand is sharper than the
#: mean's, and F is computed only when thresholds are asked for.
DEFAULT_FRACTION_ORDER = 11
#: Radial Gauss nodes for the mean of a biased error.
DEFAULT_RADIAL_NODES = 8



#: Lebedev rules of orders 7 and 11 in closed form (Lebedev 1976): orbits of the octahedral
#: group — a1: (±1, 0, 0), a2: (±1, ±1, 0)/√2, a3: (±1, ±1, ±1)/√3, b: (±l, ±l, ±m), l = 1/√11,
#: m = 3/√11 — with their weights; the defaults need no recent scipy.
_CLOSED_FORM = {
    7: {"a1": 1 / 21, "a2": 4 / 105, "a3": 9 / 280},
    11: {"a1": 4 / 315, "a2": 64 / 2835, "a3": 27 / 1280, "b": 14641 / 725760},
}


def _closed_form_rule(order: int) -> tuple[np.ndarray, np.ndarray]:
    points, weights = [], []
    for orbit, weight in _CLOSED_FORM[order].items():
        if orbit == "a1":
            base = [(1.0, 0.0, 0.0)]
        elif orbit == "a2":
            base = [(1 / np.sqrt(2), 1 / np.sqrt(2), 0.0)]
        elif orbit == "a3":
            base = [(1 / np.sqrt(3),) * 3]
        else:
            base = [(1 / np.sqrt(11), 1 / np.sqrt(11), 3 / np.sqrt(11))]
        orbit_points = set()
        for point in base:
            for perm in itertools.permutations(point):
                for signs in itertools.product((1.0, -1.0), repeat=3):
                    orbit_points.add(tuple(float(np.round(c * sg, 15)) + 0.0 for c, sg in zip(perm, signs)))
        points += sorted(orbit_points)
        weights += [weight] * len(orbit_points)
    return np.array(points).T, 4 * np.pi * np.array(weights)


@cache
def sphere_rule(order: int = DEFAULT_SPHERE_ORDER) -> tuple[np.ndarray, np.ndarray]:
    """Lebedev directions and weights of the unit sphere.

    Returns
    -------
    directions : (n_directions, 3) array [-]
        Unit vectors.
    weights : (n_directions,) array [-]
        Summing to 1: ``Σ w f(ω) ≈ (1/4π) ∮ f dΩ``.
    """
    if order in _CLOSED_FORM:
        points, weights = _closed_form_rule(order)
    else:
        from scipy.integrate import lebedev_rule  # scipy ≥ 1.15 for orders other than 7 and 11

        points, weights = lebedev_rule(order)
    directions = np.ascontiguousarray(points.T)
    directions.setflags(write=False)
    weights = weights / weights.sum()
    weights.setflags(write=False)
    return directions, weights


@cache
def half_sphere_rule(order: int = DEFAULT_SPHERE_ORDER) -> tuple[np.ndarray, np.ndarray]:
    """One direction of each antipodal pair of :func:`sphere_rule`, weights doubled.

    For integrands even in ω (all zero-mean statistics: they depend on ωᵀCω only) this halves
    the work without changing the result; Lebedev rules are centrally symmetric.
    """
    directions, weights = sphere_rule(order)
    # The first non-zero coordinate positive picks one of each pair ±ω.
    key = np.where(np.abs(directions[:, 0]) > 1e-12, directions[:, 0],
                   np.where(np.abs(directions[:, 1]) > 1e-12, directions[:, 1], directions[:, 2]))
    keep = key > 0
    half, half_weights = np.ascontiguousarray(directions[keep]), 2.0 * weights[keep]
    if not np.isclose(half_weights.sum(), 1.0):
        raise AssertionError("the Lebedev rule is expected to be centrally symmetric")
    half.setflags(write=False)
    half_weights.setflags(write=False)
    return half, half_weights


@cache
def chi3_rule(n_nodes: int = DEFAULT_RADIAL_NODES) -> tuple[np.ndarray, np.ndarray]:
    """Gauss nodes r_i [-] and weights (summing to 1) for E f(r), r ~ χ₃."""
    from scipy.special import roots_genlaguerre

    s, weights = roots_genlaguerre(n_nodes, 0.5)
    radii = np.sqrt(2.0 * s)
    weights = weights / weights.sum()
    radii.setflags(write=False)
    weights.setflags(write=False)
    return radii, weights

