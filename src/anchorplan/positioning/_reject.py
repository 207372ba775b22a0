"""Levenberg–Marquardt with residual-based outlier rejection, compiled and batched.

After a Huber solve (``_robust``; a least-squares answer would be pulled towards the outlier and
hide it), each problem's anchors are scored by their externally studentized residual at
the answer: with ``e_k`` the residual [m], ``u_k = (p − a_k)/d_k`` the Jacobian row,
``h_k = u_kᵀ (Σ_j u_j u_jᵀ)⁻¹ u_k`` its leverage, ``n`` usable anchors and ``S = Σ e_j²``,

    s_(k)² = (S − e_k² / (1 − h_k)) / (n − 4),     t_k = e_k / (s_(k) √(1 − h_k))   [-]

(the scatter estimated without anchor k; unlike the internally studentized residual, bounded
by √(n − 3), it grows without limit for a gross outlier). Where the largest |t_k| exceeds the
threshold and at least ``MIN_TO_REJECT`` anchors are usable, that anchor is masked (its range
set to NaN) and the problem re-solved (Huber, from the linear start without it); rounds repeat
until no problem drops an anchor; the answer is least squares on the anchors kept. Each round is
one compiled scoring pass and one batched solve of the problems that dropped one (a Python loop
per round, at most ``K − 4`` rounds, never one per problem).
"""

from __future__ import annotations

from typing import Annotated

import numpy as np
from numba import njit, prange
from pydantic import Field, Strict
from scipy.stats import t as student_t

from anchorplan.positioning._least_squares import levenberg_marquardt
from anchorplan.positioning._lsq_common import GTOL, MAX_ITERATIONS, XTOL
from anchorplan.positioning._mask import MIN_USABLE_3D, usable_count
from anchorplan.positioning._result import LocateResult
from anchorplan.positioning._robust import F_SCALE, LevenbergMarquardtOptions, robust_levenberg_marquardt
from anchorplan.positioning._start import initial_positions
from anchorplan.positioning._validate import as_flat_problems

SIGNIFICANCE = 0.01
"""Default false-rejection probability per round [-] of a problem with Gaussian residuals.

The threshold is then the Bonferroni critical value of the largest of n studentized residuals,
``t_{n−4}⁻¹(1 − significance / (2n))`` (Student's t with n − 4 degrees of freedom): ≈ 8.6 for
8 anchors, ≈ 15 for 7. A fixed threshold is too strict or too loose with so few degrees of
freedom (|t| > 4 has probability ≈ 0.03 per anchor at 3 degrees of freedom, so a fixed 4 drops a
good anchor from one problem in five); a gross outlier (metres against centimetres of scatter)
scores in the tens or hundreds."""
MIN_TO_REJECT = MIN_USABLE_3D + 1
"""Usable anchors a problem needs for one to be dropped (the solve keeps ≥ 4; ``s_(k)`` needs n > 4)."""
LEVERAGE_CEILING = 1.0 - 1e-9
"""Anchors with leverage at or above this are not scored (their residual is forced to ~0)."""


@njit(parallel=True, cache=True, error_model="numpy")
def _worst_anchor_kernel(ax, ay, az, ranges, positions, worst, score):
    """Per problem: the usable anchor with the largest |t_k| and that value (−1, 0 where none is scored)."""
    for i in prange(ranges.shape[0]):
        worst[i] = -1
        score[i] = 0.0
        n = usable_count(ranges, i)
        x = positions[i, 0]
        y = positions[i, 1]
        z = positions[i, 2]
        if n < MIN_TO_REJECT or not (np.isfinite(x) and np.isfinite(y) and np.isfinite(z)):
            continue
        total = 0.0
        a00 = a01 = a02 = a11 = a12 = a22 = 0.0
        for k in range(ax.shape[0]):
            if ranges[i, k] != ranges[i, k]:
                continue
            dx = x - ax[k]
            dy = y - ay[k]
            dz = z - az[k]
            d = np.sqrt(dx * dx + dy * dy + dz * dz)
            e = d - ranges[i, k]
            total += e * e
            ux = dx / d
            uy = dy / d
            uz = dz / d
            a00 += ux * ux
            a01 += ux * uy
            a02 += ux * uz
            a11 += uy * uy
            a12 += uy * uz
            a22 += uz * uz
        c00 = a11 * a22 - a12 * a12
        c01 = a02 * a12 - a01 * a22
        c02 = a01 * a12 - a02 * a11
        c11 = a00 * a22 - a02 * a02
        c12 = a01 * a02 - a00 * a12
        c22 = a00 * a11 - a01 * a01
        det = a00 * c00 + a01 * c01 + a02 * c02
        if not det > 0.0:
            continue
        best = 0.0
        for k in range(ax.shape[0]):
            if ranges[i, k] != ranges[i, k]:
                continue
            dx = x - ax[k]
            dy = y - ay[k]
            dz = z - az[k]
            d = np.sqrt(dx * dx + dy * dy + dz * dz)
            e = d - ranges[i, k]
            ux = dx / d
            uy = dy / d
            uz = dz / d
            leverage = (
                ux * (c00 * ux + c01 * uy + c02 * uz)
                + uy * (c01 * ux + c11 * uy + c12 * uz)
                + uz * (c02 * ux + c12 * uy + c22 * uz)
            ) / det
            if leverage >= LEVERAGE_CEILING:
                continue
            keep = 1.0 - leverage
            scatter = (total - e * e / keep) / (n - 4)
            if scatter > 0.0:
                t = abs(e) / np.sqrt(scatter * keep)
            else:
                t = np.inf if e != 0.0 else 0.0
            if t > best:
                best = t
                worst[i] = k
        score[i] = best


def worst_anchors(anchors: np.ndarray, ranges: np.ndarray, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each problem's anchor with the largest externally studentized residual.

    Parameters
    ----------
    anchors : (K, 3) array [m]
    ranges : (M, K) array [m]
        NaN masks an anchor.
    positions : (M, 3) array [m]
        The answers to score the residuals at.

    Returns
    -------
    worst : (M,) int64 array
        Anchor index; −1 where fewer than ``MIN_TO_REJECT`` anchors are usable, the position is
        not finite or the geometry is singular.
    score : (M,) float64 array [-]
        Its |t_k| (0 where ``worst`` is −1; +inf where the other anchors fit exactly).
    """
    worst = np.empty(ranges.shape[0], dtype=np.int64)
    score = np.empty(ranges.shape[0])
    _worst_anchor_kernel(
        np.ascontiguousarray(anchors[:, 0]),
        np.ascontiguousarray(anchors[:, 1]),
        np.ascontiguousarray(anchors[:, 2]),
        np.ascontiguousarray(ranges),
        np.ascontiguousarray(positions),
        worst,
        score,
    )
    return worst, score


class RejectOptions(LevenbergMarquardtOptions):
    """Options of ``levenberg-marquardt-reject``."""

    threshold: Annotated[float, Strict()] | None = Field(
        None, gt=0.0, description="Externally studentized residual |t| [-] above which the worst anchor is dropped; "
        "None: the Bonferroni critical value for `significance`."
    )
    significance: Annotated[float, Strict()] = Field(
        SIGNIFICANCE, gt=0.0, lt=1.0, description="False-rejection probability per round [-] that sets the default threshold."
    )
    f_scale: Annotated[float, Strict()] = Field(
        F_SCALE, gt=0.0, description="Soft margin C [m] of the Huber solves whose residuals are scored."
    )


def levenberg_marquardt_reject(
    anchor_positions: np.ndarray,
    ranges: np.ndarray,
    initial: np.ndarray,
    bounds: np.ndarray | None = None,
    *,
    threshold: float | None = None,
    significance: float = SIGNIFICANCE,
    f_scale: float = F_SCALE,
    max_iterations: int = MAX_ITERATIONS,
    xtol: float = XTOL,
    gtol: float = GTOL,
    multistart: bool = False,
) -> LocateResult:
    """Levenberg–Marquardt, then drop the worst anchor while its studentized residual exceeds threshold [-].

    Parameters
    ----------
    anchor_positions : (K, 3) array [m]
    ranges : (M, K) array [m]
        NaN masks an anchor.
    initial : (M, 3) array [m]
    bounds : (2, 3) array [m], optional
    threshold : float, optional
        Largest externally studentized residual |t| [-] an anchor may keep (> 0). Default: the
        Bonferroni critical value ``t_{n−4}⁻¹(1 − significance / (2n))`` of the problem's n usable
        anchors (see ``SIGNIFICANCE``).
    significance : float
        False-rejection probability per round [-] (0 < significance < 1) for the default threshold.
    f_scale : float
        Soft margin C [m] of the Huber solves whose residuals are scored.
    max_iterations, xtol, gtol, multistart
        As ``levenberg_marquardt``, for every solve.

    Returns
    -------
    LocateResult
        Flat ``(M,)``: least squares on the anchors each problem kept; ``iterations`` sums all
        its solves; ``cost`` [m²] is over the anchors it kept.
    """
    if threshold is not None and not (np.isfinite(threshold) and threshold > 0.0):
        raise ValueError(f"threshold must be a positive number, got {threshold!r}")
    if not 0.0 < significance < 1.0:
        raise ValueError(f"significance must lie in (0, 1), got {significance!r}")
    anchors, flat, start, box = as_flat_problems(anchor_positions, ranges, initial, bounds)
    options = {"max_iterations": max_iterations, "xtol": xtol, "gtol": gtol, "multistart": multistart}
    # Residuals are scored at a Huber answer: a least-squares answer is pulled towards a gross
    # outlier, which spreads its error over the other anchors and hides it.
    scoring = robust_levenberg_marquardt(anchors, flat, start, box, loss="huber", f_scale=f_scale, **options)
    positions = scoring.positions.copy()
    iterations = scoring.iterations.copy()
    working = flat
    active = np.arange(flat.shape[0])
    for _ in range(anchors.shape[0] - MIN_USABLE_3D):
        worst, score = worst_anchors(anchors, working[active], positions[active])
        scored = worst >= 0
        limit: float | np.ndarray = np.inf
        if threshold is not None:
            limit = threshold
        elif scored.any():
            usable = np.count_nonzero(~np.isnan(working[active]), axis=1)
            n = np.maximum(usable, MIN_TO_REJECT)  # rows not scored get inf anyway
            limit = np.where(scored, student_t.isf(significance / (2.0 * n), n - 4), np.inf)
        drop = scored & (score > limit)
        if not drop.any():
            break
        if working is flat:
            working = flat.copy()
        active = active[drop]
        working[active, worst[drop]] = np.nan
        # From the linear start without the dropped anchor: the outlier may have pulled the last
        # answer onto a wall of the box, a poor place to restart.
        restart = initial_positions(anchors, working[active], "linear", box)
        again = robust_levenberg_marquardt(anchors, working[active], restart, box, loss="huber", f_scale=f_scale,
                                           **options)
        positions[active] = again.positions
        iterations[active] += again.iterations
    # The answer: least squares on the anchors kept, from the robust answer.
    final = levenberg_marquardt(anchors, working, positions, box, **options)
    return LocateResult(final.positions, final.converged, final.iterations + iterations, final.cost,
                        final.unlocalizable)


levenberg_marquardt_reject.options_model = RejectOptions  # type: ignore[attr-defined]
