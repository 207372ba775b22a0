"""Nelder–Mead options: the initial simplex against scipy, and the fminsearch variant against a
line-by-line Python transcription of MATLAB's fminsearch (its documented algorithm)."""

from __future__ import annotations

import numpy as np
import pytest
from positioning_geometry import LAYOUTS, noisy_ranges, tag_points
from scipy.optimize import minimize
from test_positioning_parity import scipy_objective

from anchorplan._errors import UnknownNameError
from anchorplan.positioning import initial_positions, locate


def fminsearch_reference(f, x0, tolx=1e-4, tolf=1e-4, maxiter=600, maxfun=600, usual_delta=0.05, zero_delta=0.00025):
    """MATLAB's fminsearch, transcribed statement by statement; returns (x, fval, itercount, func_evals)."""
    n = len(x0)
    v = np.zeros((n + 1, n))
    fv = np.zeros(n + 1)
    v[0] = x0
    fv[0] = f(v[0])
    for j in range(n):
        y = np.array(x0, float)
        y[j] = (1 + usual_delta) * y[j] if y[j] != 0 else zero_delta
        v[j + 1] = y
        fv[j + 1] = f(y)
    order = np.argsort(fv, kind="stable")
    fv, v = fv[order], v[order]
    itercount, func_evals = 1, n + 1
    while func_evals < maxfun and itercount < maxiter:
        if (np.max(np.abs(fv[0] - fv[1:])) <= max(tolf, 10 * np.spacing(abs(fv[0])))
                and np.max(np.abs(v[1:] - v[0])) <= max(tolx, 10 * np.spacing(abs(np.max(v[0]))))):
            break
        xbar = v[:n].sum(axis=0) / n
        xr = 2 * xbar - v[-1]
        fxr = f(xr)
        func_evals += 1
        if fxr < fv[0]:
            xe = 3 * xbar - 2 * v[-1]
            fxe = f(xe)
            func_evals += 1
            v[-1], fv[-1] = (xe, fxe) if fxe < fxr else (xr, fxr)
        elif fxr < fv[n - 1]:
            v[-1], fv[-1] = xr, fxr
        else:
            shrink = False
            if fxr < fv[-1]:
                xc = 1.5 * xbar - 0.5 * v[-1]
                fxc = f(xc)
                func_evals += 1
                if fxc <= fxr:
                    v[-1], fv[-1] = xc, fxc
                else:
                    shrink = True
            else:
                xcc = 0.5 * xbar + 0.5 * v[-1]
                fxcc = f(xcc)
                func_evals += 1
                if fxcc < fv[-1]:
                    v[-1], fv[-1] = xcc, fxcc
                else:
                    shrink = True
            if shrink:
                for j in range(1, n + 1):
                    v[j] = v[0] + 0.5 * (v[j] - v[0])
                    fv[j] = f(v[j])
                func_evals += n
        order = np.argsort(fv, kind="stable")
        fv, v = fv[order], v[order]
        itercount += 1
    return v[0], fv[0], itercount, func_evals


def _problems(rng, layout="walls", n_anchors=6, n_points=40, start="linear"):
    anchors = LAYOUTS[layout](n_anchors, rng)
    points = tag_points(n_points, rng)
    ranges = noisy_ranges(anchors, points, rng)
    return anchors, ranges, initial_positions(anchors, ranges, start)


def _initial_simplex(x0, step, zero_step):
    simplex = np.tile(np.asarray(x0, float), (4, 1))
    for k in range(3):
        simplex[k + 1, k] = (1 + step) * simplex[k + 1, k] if simplex[k + 1, k] != 0 else zero_step
    return simplex


@pytest.mark.parametrize(("step", "zero_step", "start"), [(0.05, 0.00025, "centroid"), (0.2, 0.01, "linear"), (0.01, 0.1, "origin")])
def test_initial_simplex_matches_scipy(step, zero_step, start, rng):
    """scipy with the same initial simplex (passed explicitly) finds the same points."""
    anchors, ranges, starts = _problems(rng, start=start)
    result = locate(anchors, ranges, "nelder-mead", starts, full_output=True, initial_step=step, zero_step=zero_step)
    for i in range(len(ranges)):
        expected = minimize(scipy_objective, starts[i], args=(anchors, ranges[i]), method="Nelder-Mead",
                            options={"initial_simplex": _initial_simplex(starts[i], step, zero_step)})
        np.testing.assert_allclose(result.positions[i], expected.x, rtol=0, atol=1e-9)
        assert result.iterations[i] == expected.nit


def test_default_options_are_scipy_defaults(rng):
    """Naming the defaults changes nothing, bit for bit."""
    anchors, ranges, starts = _problems(rng, start="centroid")
    plain = locate(anchors, ranges, "nelder-mead", starts, full_output=True)
    named = locate(anchors, ranges, "nelder-mead", starts, full_output=True, xatol=1e-4, fatol=1e-4, maxiter=600,
                   maxfev=600, initial_step=0.05, zero_step=0.00025, variant="scipy")
    np.testing.assert_array_equal(plain.positions, named.positions)
    np.testing.assert_array_equal(plain.iterations, named.iterations)


@pytest.mark.parametrize(("layout", "n_anchors", "start", "budget"), [
    ("walls", 6, "centroid", {}),
    ("spread", 8, "linear", {}),
    ("walls", 4, "centroid", {"maxfev": 40}),   # budget runs out inside an iteration
    ("ceiling", 5, "origin", {"maxiter": 25}),
])
def test_fminsearch_variant_matches_matlab_transcription(layout, n_anchors, start, budget, rng):
    anchors, ranges, starts = _problems(rng, layout, n_anchors, start=start)
    result = locate(anchors, ranges, "nelder-mead", starts, full_output=True, variant="fminsearch", **budget)
    limits = {"maxfun": budget.get("maxfev", 600), "maxiter": budget.get("maxiter", 600)}
    for i in range(len(ranges)):
        x, fval, iterations, evaluations = fminsearch_reference(
            lambda p, i=i: scipy_objective(p, anchors, ranges[i]), starts[i], **limits)
        np.testing.assert_allclose(result.positions[i], x, rtol=0, atol=1e-9)
        assert result.iterations[i] == iterations
        assert result.cost[i] == pytest.approx(fval, rel=1e-12, abs=1e-15)
        assert result.converged[i] == (evaluations < limits["maxfun"] and iterations < limits["maxiter"])


def test_fminsearch_variant_overruns_the_budget_as_matlab_does(rng):
    """scipy stops inside an iteration at maxfev; fminsearch finishes the iteration, so the two differ."""
    anchors, ranges, starts = _problems(rng, "walls", 4, start="centroid")
    scipy_result = locate(anchors, ranges, "nelder-mead", starts, full_output=True, maxfev=40)
    matlab_result = locate(anchors, ranges, "nelder-mead", starts, full_output=True, maxfev=40, variant="fminsearch")
    assert not np.array_equal(scipy_result.positions, matlab_result.positions)


def test_unknown_variant_is_refused(rng):
    anchors, ranges, starts = _problems(rng, n_points=2)
    with pytest.raises(UnknownNameError):
        locate(anchors, ranges, "nelder-mead", starts, variant="matlab")
