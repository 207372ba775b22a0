"""Batched Nelder–Mead: a faithful port of ``scipy.optimize.minimize(method="Nelder-Mead")``.

Port of ``scipy.optimize._optimize._minimize_neldermead`` (``adaptive=False``): the same
initial simplex (``nonzdelt = 0.05``, ``zdelt = 0.00025``), coefficients (reflection ρ = 1,
expansion χ = 2, contraction ψ = 0.5, shrink σ = 0.5), branch order and strict/non-strict
comparisons, function-evaluation budget (an evaluation past ``maxfev`` aborts the iteration
exactly as scipy's ``_MaxFuncCallError`` does), bound handling (clip the start, reflect the
simplex into the box, clip every trial point) and success flag. The objective is
``point_cost`` (anchors summed in index order; a NaN range masks its anchor, so a masked
problem is searched exactly as the problem with those anchors deleted).

Ties: scipy sorts the simplex with ``numpy.argsort`` (default kind), whose order of equal or
NaN values depends on numpy's sorting network for the CPU. ``argsort_table()`` records, on first use,
the permutation numpy itself returns for every possible order pattern of four values, so the
kernel reproduces numpy's tie rules on the machine it runs on.

``variant="fminsearch"`` runs MATLAB's ``fminsearch`` instead (R2006a and later, its
documented algorithm; the same coefficients and initial simplex): a stable sort that puts NaN
last, every evaluation of an iteration carried out (the budgets are checked only before an
iteration, so ``nfev`` may pass ``maxfev`` by up to n + 1), and the tolerances floored at
``10·eps`` of the best cost and of the best vertex's largest coordinate. ``initial_step`` and
``zero_step`` set the initial simplex of either (scipy's ``nonzdelt``/``zdelt``, MATLAB's
``usual_delta``/``zero_term_delta``).
"""

from __future__ import annotations

import functools
import itertools
import math
from typing import Literal

import numpy as np
from numba import njit, prange

from anchorplan._errors import UnknownNameError
from anchorplan.positioning._cost import point_cost
from anchorplan.positioning._multistart import mirror_multistart
from anchorplan.positioning._result import LocateResult
from anchorplan.positioning._mask import required_anchors, usable_count, write_unlocalizable
from anchorplan.positioning._validate import as_flat_problems

N_VERTICES = 4
CHUNK = 256
UNLIMITED = np.iinfo(np.int64).max // 2
_PAIRS = ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))
NelderMeadVariant = Literal["scipy", "fminsearch"]
NELDER_MEAD_VARIANTS: tuple[str, ...] = ("scipy", "fminsearch")


@njit(cache=True)
def _compare(a, b):
    """0, 1, 2 for a < b, a == b, a > b, ranking NaN above every number and equal to NaN."""
    if a < b:
        return 0
    if a > b:
        return 2
    if a == b:
        return 1
    a_nan = a != a
    b_nan = b != b
    if a_nan and b_nan:
        return 1
    return 2 if a_nan else 0


@njit(cache=True)
def _order_code(f):
    # numpy takes another sorting path when a NaN is present, so NaN-ness is part of the key.
    has_nan = (f[0] != f[0]) or (f[1] != f[1]) or (f[2] != f[2]) or (f[3] != f[3])
    return (
        729 * has_nan
        + _compare(f[0], f[1])
        + 3 * _compare(f[0], f[2])
        + 9 * _compare(f[0], f[3])
        + 27 * _compare(f[1], f[2])
        + 81 * _compare(f[1], f[3])
        + 243 * _compare(f[2], f[3])
    )


@functools.cache
def argsort_table() -> np.ndarray:
    """numpy's argsort of every order pattern of four values (built once, on first use)."""
    table = np.full((2 * 3**6, N_VERTICES), -1, dtype=np.int64)
    values = (0.0, 1.0, 2.0, 3.0, np.nan)
    for pattern in itertools.product(values, repeat=N_VERTICES):
        f = np.array(pattern)
        order = np.argsort(f)
        code = _order_code(f)
        if table[code, 0] >= 0 and not np.array_equal(table[code], order):
            raise RuntimeError("numpy.argsort is not a function of the order pattern; Nelder-Mead tie rules unknown")
        table[code] = order
    return table




@njit(cache=True)
def _sort_simplex(sim, fsim, scratch_sim, scratch_f, table):
    order = table[_order_code(fsim)]
    for j in range(N_VERTICES):
        scratch_f[j] = fsim[order[j]]
        for c in range(3):
            scratch_sim[j, c] = sim[order[j], c]
    for j in range(N_VERTICES):
        fsim[j] = scratch_f[j]
        for c in range(3):
            sim[j, c] = scratch_sim[j, c]


@njit(cache=True)
def _stable_sort_simplex(sim, fsim):
    """MATLAB's ``sort``: ascending, ties keep their order, NaN after every number."""
    for j in range(1, N_VERTICES):
        f = fsim[j]
        x0, x1, x2 = sim[j, 0], sim[j, 1], sim[j, 2]
        i = j - 1
        while i >= 0 and _compare(fsim[i], f) == 2:
            fsim[i + 1] = fsim[i]
            for c in range(3):
                sim[i + 1, c] = sim[i, c]
            i -= 1
        fsim[i + 1] = f
        sim[i + 1, 0], sim[i + 1, 1], sim[i + 1, 2] = x0, x1, x2


@njit(cache=True)
def _matlab_eps(x):
    """MATLAB's ``eps(x)``: the spacing of doubles at |x| (NaN for a non-finite x)."""
    if not np.isfinite(x):
        return np.nan
    if x == 0.0:
        return 5e-324
    _, exponent = math.frexp(abs(x))
    return math.ldexp(1.0, exponent - 53)


@njit(cache=True)
def _floored(tolerance, x):
    """``max(tolerance, 10·eps(x))`` with MATLAB's ``max``, which ignores NaN."""
    floor = 10.0 * _matlab_eps(x)
    return floor if floor > tolerance else tolerance


@njit(cache=True)
def _solve_one(
    anchors,
    r,
    x0,
    low,
    high,
    has_bounds,
    maxiter,
    maxfun,
    xatol,
    fatol,
    nonzdelt,
    zdelt,
    fminsearch,
    table,
    sim,
    fsim,
    scratch_sim,
    scratch_f,
    point,
):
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
        _stable_sort_simplex(sim, fsim)
    else:
        _sort_simplex(sim, fsim, scratch_sim, scratch_f, table)
        _sort_simplex(sim, fsim, scratch_sim, scratch_f, table)
    stale = False
    iterations = 1
    while nfev < maxfun and iterations < maxiter:
        x_tolerance = xatol
        f_tolerance = fatol
        if fminsearch:
            x_tolerance = _floored(xatol, max(sim[0, 0], max(sim[0, 1], sim[0, 2])))
            f_tolerance = _floored(fatol, fsim[0])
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
            xr0 = (1 + rho) * xbar0 - rho * sim[3, 0]
            xr1 = (1 + rho) * xbar1 - rho * sim[3, 1]
            xr2 = (1 + rho) * xbar2 - rho * sim[3, 2]
            if has_bounds:
                xr0 = min(max(xr0, low[0]), high[0])
                xr1 = min(max(xr1, low[1]), high[1])
                xr2 = min(max(xr2, low[2]), high[2])
            if nfev >= cap:
                break
            nfev += 1
            fxr = point_cost(xr0, xr1, xr2, anchors, r)
            if fxr < fsim[0]:
                xe0 = (1 + rho * chi) * xbar0 - rho * chi * sim[3, 0]
                xe1 = (1 + rho * chi) * xbar1 - rho * chi * sim[3, 1]
                xe2 = (1 + rho * chi) * xbar2 - rho * chi * sim[3, 2]
                if has_bounds:
                    xe0 = min(max(xe0, low[0]), high[0])
                    xe1 = min(max(xe1, low[1]), high[1])
                    xe2 = min(max(xe2, low[2]), high[2])
                if nfev >= cap:
                    break
                nfev += 1
                fxe = point_cost(xe0, xe1, xe2, anchors, r)
                if fxe < fxr:
                    sim[3, 0] = xe0
                    sim[3, 1] = xe1
                    sim[3, 2] = xe2
                    fsim[3] = fxe
                else:
                    sim[3, 0] = xr0
                    sim[3, 1] = xr1
                    sim[3, 2] = xr2
                    fsim[3] = fxr
            elif fxr < fsim[2]:
                sim[3, 0] = xr0
                sim[3, 1] = xr1
                sim[3, 2] = xr2
                fsim[3] = fxr
            else:
                shrink = False
                if fxr < fsim[3]:
                    xc0 = (1 + psi * rho) * xbar0 - psi * rho * sim[3, 0]
                    xc1 = (1 + psi * rho) * xbar1 - psi * rho * sim[3, 1]
                    xc2 = (1 + psi * rho) * xbar2 - psi * rho * sim[3, 2]
                    if has_bounds:
                        xc0 = min(max(xc0, low[0]), high[0])
                        xc1 = min(max(xc1, low[1]), high[1])
                        xc2 = min(max(xc2, low[2]), high[2])
                    if nfev >= cap:
                        break
                    nfev += 1
                    fxc = point_cost(xc0, xc1, xc2, anchors, r)
                    if fxc <= fxr:
                        sim[3, 0] = xc0
                        sim[3, 1] = xc1
                        sim[3, 2] = xc2
                        fsim[3] = fxc
                    else:
                        shrink = True
                else:
                    xcc0 = (1 - psi) * xbar0 + psi * sim[3, 0]
                    xcc1 = (1 - psi) * xbar1 + psi * sim[3, 1]
                    xcc2 = (1 - psi) * xbar2 + psi * sim[3, 2]
                    if has_bounds:
                        xcc0 = min(max(xcc0, low[0]), high[0])
                        xcc1 = min(max(xcc1, low[1]), high[1])
                        xcc2 = min(max(xcc2, low[2]), high[2])
                    if nfev >= cap:
                        break
                    nfev += 1
                    fxcc = point_cost(xcc0, xcc1, xcc2, anchors, r)
                    if fxcc < fsim[3]:
                        sim[3, 0] = xcc0
                        sim[3, 1] = xcc1
                        sim[3, 2] = xcc2
                        fsim[3] = fxcc
                    else:
                        shrink = True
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
            _stable_sort_simplex(sim, fsim)
        else:
            _sort_simplex(sim, fsim, scratch_sim, scratch_f, table)
    for c in range(n):
        point[c] = sim[0, c]
    if stale:
        cost = point_cost(sim[0, 0], sim[0, 1], sim[0, 2], anchors, r)
    else:
        cost = fsim[0]
    success = not (nfev >= maxfun or iterations >= maxiter)
    return cost, iterations, nfev, success


@njit(parallel=True, cache=True)
def _nelder_mead_kernel(
    anchors,
    ranges,
    initial,
    low,
    high,
    has_bounds,
    maxiter,
    maxfun,
    xatol,
    fatol,
    nonzdelt,
    zdelt,
    fminsearch,
    table,
    min_usable,
    positions,
    converged,
    iterations,
    evaluations,
    costs,
    unlocalizable,
):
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
                anchors,
                ranges[i],
                initial[i],
                low,
                high,
                has_bounds,
                maxiter,
                maxfun,
                xatol,
                fatol,
                nonzdelt,
                zdelt,
                fminsearch,
                table,
                sim,
                fsim,
                scratch_sim,
                scratch_f,
                point,
            )
            positions[i, 0] = point[0]
            positions[i, 1] = point[1]
            positions[i, 2] = point[2]
            converged[i] = success
            iterations[i] = count
            evaluations[i] = nfev
            costs[i] = cost


def _budgets(maxiter: int | None, maxfev: int | None) -> tuple[int, int]:
    """scipy's rule for the iteration and evaluation limits (N = 3); ``None`` means unlimited."""
    default = 200 * 3
    if maxiter is None and maxfev is None:
        return default, default
    if maxiter is None:
        return (default if maxfev == np.inf else UNLIMITED), int(maxfev)
    if maxfev is None:
        return (UNLIMITED if maxiter == np.inf else int(maxiter)), (default if maxiter == np.inf else UNLIMITED)
    return (UNLIMITED if maxiter == np.inf else int(maxiter)), (UNLIMITED if maxfev == np.inf else int(maxfev))


def nelder_mead(
    anchor_positions: np.ndarray,
    ranges: np.ndarray,
    initial: np.ndarray,
    bounds: np.ndarray | None = None,
    *,
    xatol: float = 1e-4,
    fatol: float = 1e-4,
    maxiter: int | None = None,
    maxfev: int | None = None,
    initial_step: float = 0.05,
    zero_step: float = 0.00025,
    variant: NelderMeadVariant = "scipy",
    multistart: bool = False,
) -> LocateResult:
    """Nelder–Mead simplex on the range cost, answer-for-answer equal to scipy's.

    Parameters
    ----------
    anchor_positions : (K, 3) array [m]
    ranges : (M, K) array [m]
    initial : (M, 3) array [m]
        Start points ``x0``.
    bounds : (2, 3) array [m], optional
        As scipy's ``bounds``: the start is clipped, the initial simplex reflected into the box
        and every trial point clipped.
    xatol : float
        Simplex size tolerance [m] (scipy default 1e-4).
    fatol : float
        Simplex cost-spread tolerance [m²] (scipy default 1e-4).
    maxiter, maxfev : int, optional
        Iteration and evaluation budgets, with scipy's defaults and rules (600 each for 3-D,
        which are also MATLAB's ``MaxIter = MaxFunEvals = 200·n``).
    initial_step : float
        Relative size [-] of the initial simplex: vertex k + 1 is the start with coordinate k
        multiplied by ``1 + initial_step`` (scipy's ``nonzdelt``, MATLAB's ``usual_delta``;
        both 0.05).
    zero_step : float
        Step [m] given instead to a coordinate of the start that is exactly 0 (scipy's
        ``zdelt``, MATLAB's ``zero_term_delta``; both 0.00025).
    variant : {"scipy", "fminsearch"}
        ``"scipy"``: ``scipy.optimize.minimize(method="Nelder-Mead")`` answer for answer.
        ``"fminsearch"``: MATLAB's ``fminsearch`` (stable sort with NaN last, no stop inside
        an iteration, tolerances ``max(TolX, 10·eps(max(v₁)))`` and ``max(TolFun,
        10·eps(f₁))``); with ``bounds`` the trial points are clipped as in the scipy variant
        (``fminsearch`` itself has no bounds).
    multistart : bool
        Also start from the mirror image of the first answer across the anchors' best-fit plane
        and keep the lower cost (see ``mirror_multistart``); scipy parity is then lost.

    Returns
    -------
    LocateResult
        ``converged`` is scipy's ``success`` (neither budget exhausted); ``iterations`` is
        scipy's ``nit``; ``cost`` [m²] is the objective at the returned vertex.
    """
    anchors, flat, start, box = as_flat_problems(anchor_positions, ranges, initial, bounds)
    tolerances = {"xatol": xatol, "fatol": fatol, "maxiter": maxiter, "maxfev": maxfev,
                  "initial_step": initial_step, "zero_step": zero_step, "variant": variant}
    if multistart:
        return mirror_multistart(nelder_mead, anchors, flat, start, box, **tolerances)
    result, _ = nelder_mead_with_evaluations(anchors, flat, start, box, **tolerances)
    return result


def nelder_mead_with_evaluations(
    anchors: np.ndarray,
    ranges: np.ndarray,
    initial: np.ndarray,
    bounds: np.ndarray | None,
    *,
    xatol: float = 1e-4,
    fatol: float = 1e-4,
    maxiter: int | None = None,
    maxfev: int | None = None,
    initial_step: float = 0.05,
    zero_step: float = 0.00025,
    variant: NelderMeadVariant = "scipy",
) -> tuple[LocateResult, np.ndarray]:
    """``nelder_mead`` on validated flat arrays, also returning scipy's ``nfev`` per solve."""
    if variant not in NELDER_MEAD_VARIANTS:
        raise UnknownNameError("variant", variant, list(NELDER_MEAD_VARIANTS))
    iteration_limit, evaluation_limit = _budgets(maxiter, maxfev)
    n_problems = ranges.shape[0]
    positions = np.empty((n_problems, 3))
    converged = np.empty(n_problems, dtype=np.bool_)
    iterations = np.empty(n_problems, dtype=np.int64)
    evaluations = np.empty(n_problems, dtype=np.int64)
    costs = np.empty(n_problems)
    has_bounds = bounds is not None
    box = bounds if has_bounds else np.zeros((2, 3))
    unlocalizable = np.zeros(n_problems, dtype=np.bool_)
    _nelder_mead_kernel(
        anchors,
        ranges,
        initial,
        box[0].copy(),
        box[1].copy(),
        has_bounds,
        iteration_limit,
        evaluation_limit,
        float(xatol),
        float(fatol),
        float(initial_step),
        float(zero_step),
        variant == "fminsearch",
        argsort_table(),
        required_anchors(bounds),
        positions,
        converged,
        iterations,
        evaluations,
        costs,
        unlocalizable,
    )
    return LocateResult(positions, converged, iterations, costs, unlocalizable), evaluations
