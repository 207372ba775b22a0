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
NaN values depends on numpy's sorting network for the CPU. ``argsort_table()`` (in
``_simplex_order``) records, on first use, the permutation numpy itself returns for every
possible order pattern of four values, so the kernel reproduces numpy's tie rules on the
machine it runs on.

``variant="fminsearch"`` runs MATLAB's ``fminsearch`` instead (R2006a and later, its
documented algorithm; the same coefficients and initial simplex): a stable sort that puts NaN
last, every evaluation of an iteration carried out (the budgets are checked only before an
iteration, so ``nfev`` may pass ``maxfev`` by up to n + 1), and the tolerances floored at
``10·eps`` of the best cost and of the best vertex's largest coordinate. ``initial_step`` and
``zero_step`` set the initial simplex of either (scipy's ``nonzdelt``/``zdelt``, MATLAB's
``usual_delta``/``zero_term_delta``).
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from anchorplan._errors import UnknownNameError
from anchorplan.positioning._mask import required_anchors
from anchorplan.positioning._multistart import mirror_multistart
from anchorplan.positioning._nelder_mead_kernel import UNLIMITED, nelder_mead_kernel
from anchorplan.positioning._result import LocateResult
from anchorplan.positioning._simplex_order import argsort_table
from anchorplan.positioning._validate import as_flat_problems

NelderMeadVariant = Literal["scipy", "fminsearch"]
NELDER_MEAD_VARIANTS: tuple[str, ...] = ("scipy", "fminsearch")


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
    nelder_mead_kernel(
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
