"""Compiled Nelder–Mead: one simplex search per problem, scipy's or MATLAB's rules.

The algorithm and what "faithful" means (initial simplex, coefficients, branch order, budgets,
bounds, ties) are documented in :mod:`anchorplan.positioning._nelder_mead`, which checks the
inputs and calls :func:`nelder_mead_kernel`.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from anchorplan.positioning._cost import point_cost
from anchorplan.positioning._mask import usable_count, write_unlocalizable
from anchorplan.positioning._simplex_order import N_VERTICES, floored, sort_simplex, stable_sort_simplex

#: Problems per parallel chunk (one scratch allocation each).
CHUNK = 256
#: A budget no search reaches: scipy's "no limit".
UNLIMITED = np.iinfo(np.int64).max // 2


@njit(cache=True, inline="always")
def _trial(a, b, xbar0, xbar1, xbar2, sim, low, high, has_bounds):
    """Trial point a·x̄ − b·x_worst [m] (scipy's xr, xe, xc, xcc), clipped into the box when bounded."""
    x0 = a * xbar0 - b * sim[3, 0]
    x1 = a * xbar1 - b * sim[3, 1]
    x2 = a * xbar2 - b * sim[3, 2]
    if has_bounds:
        x0 = min(max(x0, low[0]), high[0])
        x1 = min(max(x1, low[1]), high[1])
        x2 = min(max(x2, low[2]), high[2])
    return x0, x1, x2


@njit(cache=True, inline="always")
def _replace_worst(sim, fsim, x0, x1, x2, cost):
    """The trial point (x0, x1, x2) [m] with its cost [m²] replaces the worst vertex."""
    sim[3, 0] = x0
    sim[3, 1] = x1
    sim[3, 2] = x2
    fsim[3] = cost


@njit(cache=True)
def _solve_one(anchors, r, x0, low, high, has_bounds, maxiter, maxfun, xatol, fatol, nonzdelt, zdelt,
               fminsearch, table, sim, fsim, scratch_sim, scratch_f, point):
    """One search from ``x0`` [m]; the simplex lives in ``sim``/``fsim``, the answer goes to ``point``.

    Returns the cost [m²] at the answer, scipy's ``nit`` and ``nfev``, and its ``success``.
    """
    n = 3
    rho = 1.0
    chi = 2.0
    psi = 0.5
    sigma = 0.5
    # fminsearch checks its budgets only before an iteration: inside one it never stops early.
    cap = UNLIMITED if fminsearch else maxfun
    for c in range(n):
        start = x0[c]
        if has_bounds:
            start = min(max(start, low[c]), high[c])
        for j in range(N_VERTICES):
            sim[j, c] = start
    for k in range(n):
        if sim[k + 1, k] != 0:
            sim[k + 1, k] = (1 + nonzdelt) * sim[k + 1, k]
        else:
            sim[k + 1, k] = zdelt
    if has_bounds:
        for j in range(N_VERTICES):
            for c in range(n):
                v = sim[j, c]
                if v > high[c]:
                    v = 2 * high[c] - v
                sim[j, c] = min(max(v, low[c]), high[c])
    for j in range(N_VERTICES):
        fsim[j] = np.inf
    nfev = 0
    for j in range(N_VERTICES):
        if nfev >= cap:
            break
        nfev += 1
        fsim[j] = point_cost(sim[j, 0], sim[j, 1], sim[j, 2], anchors, r)
    if fminsearch:
        stable_sort_simplex(sim, fsim)
    else:
        sort_simplex(sim, fsim, scratch_sim, scratch_f, table)
        sort_simplex(sim, fsim, scratch_sim, scratch_f, table)
    stale = False
    iterations = 1
    while nfev < maxfun and iterations < maxiter:
        x_tolerance = xatol
        f_tolerance = fatol
        if fminsearch:
            x_tolerance = floored(xatol, max(sim[0, 0], max(sim[0, 1], sim[0, 2])))
            f_tolerance = floored(fatol, fsim[0])
        small = True
        for j in range(1, N_VERTICES):
            for c in range(n):
                if not abs(sim[j, c] - sim[0, c]) <= x_tolerance:
                    small = False
            if not abs(fsim[0] - fsim[j]) <= f_tolerance:
                small = False
        if small:
            break
        # One scipy iteration; `break` out of this block plays the role of _MaxFuncCallError.
        while True:
            xbar0 = (sim[0, 0] + sim[1, 0] + sim[2, 0]) / n
            xbar1 = (sim[0, 1] + sim[1, 1] + sim[2, 1]) / n
            xbar2 = (sim[0, 2] + sim[1, 2] + sim[2, 2]) / n
            xr0, xr1, xr2 = _trial(1 + rho, rho, xbar0, xbar1, xbar2, sim, low, high, has_bounds)
            if nfev >= cap:
                break
            nfev += 1
            fxr = point_cost(xr0, xr1, xr2, anchors, r)
            if fxr < fsim[0]:
                xe0, xe1, xe2 = _trial(1 + rho * chi, rho * chi, xbar0, xbar1, xbar2, sim, low, high, has_bounds)
                if nfev >= cap:
                    break
                nfev += 1
                fxe = point_cost(xe0, xe1, xe2, anchors, r)
                if fxe < fxr:
                    _replace_worst(sim, fsim, xe0, xe1, xe2, fxe)
                else:
                    _replace_worst(sim, fsim, xr0, xr1, xr2, fxr)
            elif fxr < fsim[2]:
                _replace_worst(sim, fsim, xr0, xr1, xr2, fxr)
            else:
                # Contraction: outside the simplex if the reflection beat the worst vertex, else
                # inside (scipy's (1 − ψ) x̄ + ψ x_worst: a − (−b)·x is a + b·x exactly in IEEE arithmetic).
                outside = fxr < fsim[3]
                if outside:
                    a, b = 1 + psi * rho, psi * rho
                else:
                    a, b = 1 - psi, -psi
                xc0, xc1, xc2 = _trial(a, b, xbar0, xbar1, xbar2, sim, low, high, has_bounds)
                if nfev >= cap:
                    break
                nfev += 1
                fxc = point_cost(xc0, xc1, xc2, anchors, r)
                shrink = not (fxc <= fxr if outside else fxc < fsim[3])
                if not shrink:
                    _replace_worst(sim, fsim, xc0, xc1, xc2, fxc)
                if shrink:
                    aborted = False
                    for j in range(1, N_VERTICES):
                        for c in range(n):
                            v = sim[0, c] + sigma * (sim[j, c] - sim[0, c])
                            if has_bounds:
                                v = min(max(v, low[c]), high[c])
                            sim[j, c] = v
                        if nfev >= cap:
                            # scipy has already moved this vertex but keeps its old value.
                            stale = True
                            aborted = True
                            break
                        nfev += 1
                        fsim[j] = point_cost(sim[j, 0], sim[j, 1], sim[j, 2], anchors, r)
                    if aborted:
                        break
            iterations += 1
            break
        if fminsearch:
            stable_sort_simplex(sim, fsim)
        else:
            sort_simplex(sim, fsim, scratch_sim, scratch_f, table)
    for c in range(n):
        point[c] = sim[0, c]
    if stale:
        cost = point_cost(sim[0, 0], sim[0, 1], sim[0, 2], anchors, r)
    else:
        cost = fsim[0]
    success = not (nfev >= maxfun or iterations >= maxiter)
    return cost, iterations, nfev, success


@njit(parallel=True, cache=True)
def nelder_mead_kernel(anchors, ranges, initial, low, high, has_bounds, maxiter, maxfun, xatol, fatol, nonzdelt,
                       zdelt, fminsearch, table, min_usable, positions, converged, iterations, evaluations, costs,
                       unlocalizable):
    """One simplex search per problem (``_solve_one``); fewer than ``min_usable`` non-NaN ranges: unlocalizable."""
    n_problems = ranges.shape[0]
    n_chunks = (n_problems + CHUNK - 1) // CHUNK
    for chunk in prange(n_chunks):
        sim = np.empty((N_VERTICES, 3))
        fsim = np.empty(N_VERTICES)
        scratch_sim = np.empty((N_VERTICES, 3))
        scratch_f = np.empty(N_VERTICES)
        point = np.empty(3)
        for i in range(chunk * CHUNK, min(n_problems, (chunk + 1) * CHUNK)):
            if usable_count(ranges, i) < min_usable:
                write_unlocalizable(i, positions, converged, iterations, costs, unlocalizable)
                evaluations[i] = 0
                continue
            cost, count, nfev, success = _solve_one(
                anchors, ranges[i], initial[i], low, high, has_bounds, maxiter, maxfun, xatol, fatol, nonzdelt,
                zdelt, fminsearch, table, sim, fsim, scratch_sim, scratch_f, point)
            positions[i, 0] = point[0]
            positions[i, 1] = point[1]
            positions[i, 2] = point[2]
            converged[i] = success
            iterations[i] = count
            evaluations[i] = nfev
            costs[i] = cost
