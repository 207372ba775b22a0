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
until no problem drops an anchor; the answer is least squares on the anchors kept, from the
Huber answer. Each round is one
compiled scoring pass (``score_residuals``, problems in SIMD lanes) and one batched solve of
the problems that dropped one, from their linear starts without it (one parallel pass for all
their mask patterns); a Python loop per round, at most ``K − 4`` rounds, never one per problem.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Annotated, NamedTuple

import numba
import numpy as np
from numba import njit, prange
from pydantic import Field, Strict

from anchorplan.positioning._lsq_common import BLOCK, CHUNK, GTOL, MAX_ITERATIONS, XTOL
from anchorplan.positioning._mask import MIN_USABLE_3D
from anchorplan.positioning._result import LocateResult
from anchorplan.positioning._robust import F_SCALE, LevenbergMarquardtOptions, solve_checked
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
SERIAL_BELOW = 4 * CHUNK
"""Problems below which a round's passes run on the calling thread only [-].

The re-solve rounds see the few problems that dropped an anchor (~1 % of clean ones), where
waking the thread pool costs more than the work: on 2 shared cores (load ≈ 10) a parallel
launch of the Huber solve took ≈ 5 ms CPU and 10 ms wall whatever its size up to a few thousand
problems, 2 000 problems on one thread 0.6 ms. The kernels' answers do not depend on threads."""


@contextmanager
def _threads_for(n_problems: int) -> Iterator[None]:
    """Numba threads for a pass over ``n_problems``: one below ``SERIAL_BELOW``, else unchanged."""
    threads = numba.get_num_threads()
    if n_problems >= SERIAL_BELOW or threads == 1:
        yield
        return
    numba.set_num_threads(1)
    try:
        yield
    finally:
        numba.set_num_threads(threads)


# Lane state of ``_score_kernel``: per-lane fields at fixed offsets (× BLOCK), and per anchor and
# lane the residual and unit vector (``cache[(4k + field)·BLOCK + j]``, fields ``_SE`` … ``_SUZ``).
_SX, _SY, _SZ, _STOTAL, _SA00, _SA01, _SA02, _SA11, _SA12, _SA22 = (f * BLOCK for f in range(10))
_SC00, _SC01, _SC02, _SC11, _SC12, _SC22, _SDET, _SINVDET, _SDOF, _SCOUNT, _SBEST, _SWORST = (
    f * BLOCK for f in range(10, 22)
)
_SFIELDS = 22 * BLOCK
_SE, _SUX, _SUY, _SUZ = range(4)


@njit(parallel=True, cache=True, error_model="numpy")
def _score_kernel(ax, ay, az, ranges, positions, worst, score, usable):
    """Per problem: the usable anchor with the largest |t_k|, that value (−1, 0 where none is scored)
    and the usable-anchor count.

    ``BLOCK`` problems at a time, one per lane, anchors outside (as the LM lane kernel): the first
    pass stores each residual and unit vector, the second reuses them for the leverages and
    compares ``t_k²`` (one division per anchor). The operations per problem are those of a
    scalar loop over its anchors in index order (a masked anchor adds +0.0 to the sums), so the
    scores do not depend on the lanes.
    """
    n_problems = ranges.shape[0]
    n_anchors = ranges.shape[1]
    n_chunks = (n_problems + CHUNK - 1) // CHUNK
    for chunk in prange(n_chunks):
        lane = np.zeros(_SFIELDS)
        lane_ranges = np.empty(n_anchors * BLOCK)
        cache = np.zeros(4 * n_anchors * BLOCK)
        stop = min(n_problems, (chunk + 1) * CHUNK)
        for first in range(chunk * CHUNK, stop, BLOCK):
            for j in range(BLOCK):
                i = first + j
                inside = i < stop
                lane[_SX + j] = positions[i, 0] if inside else 0.0
                lane[_SY + j] = positions[i, 1] if inside else 0.0
                lane[_SZ + j] = positions[i, 2] if inside else 0.0
                for k in range(n_anchors):
                    lane_ranges[k * BLOCK + j] = ranges[i, k] if inside else np.nan
                lane[_STOTAL + j] = 0.0
                lane[_SA00 + j] = 0.0
                lane[_SA01 + j] = 0.0
                lane[_SA02 + j] = 0.0
                lane[_SA11 + j] = 0.0
                lane[_SA12 + j] = 0.0
                lane[_SA22 + j] = 0.0
                lane[_SCOUNT + j] = 0.0
                lane[_SBEST + j] = 0.0
                lane[_SWORST + j] = -1.0
            for k in range(n_anchors):
                axk = ax[k]
                ayk = ay[k]
                azk = az[k]
                row = k * BLOCK
                cached = 4 * k * BLOCK
                for j in range(BLOCK):
                    r = lane_ranges[row + j]
                    use = r == r
                    dx = lane[_SX + j] - axk
                    dy = lane[_SY + j] - ayk
                    dz = lane[_SZ + j] - azk
                    d = np.sqrt(dx * dx + dy * dy + dz * dz)
                    inv_d = 1.0 / d
                    e = d - r
                    e = e if use else 0.0
                    ux = dx * inv_d if use else 0.0
                    uy = dy * inv_d if use else 0.0
                    uz = dz * inv_d if use else 0.0
                    cache[cached + _SE * BLOCK + j] = e
                    cache[cached + _SUX * BLOCK + j] = ux
                    cache[cached + _SUY * BLOCK + j] = uy
                    cache[cached + _SUZ * BLOCK + j] = uz
                    lane[_STOTAL + j] += e * e
                    lane[_SA00 + j] += ux * ux
                    lane[_SA01 + j] += ux * uy
                    lane[_SA02 + j] += ux * uz
                    lane[_SA11 + j] += uy * uy
                    lane[_SA12 + j] += uy * uz
                    lane[_SA22 + j] += uz * uz
                    lane[_SCOUNT + j] += 1.0 if use else 0.0
            for j in range(BLOCK):
                a00 = lane[_SA00 + j]
                a01 = lane[_SA01 + j]
                a02 = lane[_SA02 + j]
                a11 = lane[_SA11 + j]
                a12 = lane[_SA12 + j]
                a22 = lane[_SA22 + j]
                c00 = a11 * a22 - a12 * a12
                c01 = a02 * a12 - a01 * a22
                c02 = a01 * a12 - a02 * a11
                lane[_SC00 + j] = c00
                lane[_SC01 + j] = c01
                lane[_SC02 + j] = c02
                lane[_SC11 + j] = a00 * a22 - a02 * a02
                lane[_SC12 + j] = a01 * a02 - a00 * a12
                lane[_SC22 + j] = a00 * a11 - a01 * a01
                lane[_SDET + j] = a00 * c00 + a01 * c01 + a02 * c02
                lane[_SINVDET + j] = 1.0 / lane[_SDET + j]
                lane[_SDOF + j] = lane[_SCOUNT + j] - 4.0
            for k in range(n_anchors):
                row = k * BLOCK
                cached = 4 * k * BLOCK
                for j in range(BLOCK):
                    use = lane_ranges[row + j] == lane_ranges[row + j]
                    e = cache[cached + _SE * BLOCK + j]
                    ux = cache[cached + _SUX * BLOCK + j]
                    uy = cache[cached + _SUY * BLOCK + j]
                    uz = cache[cached + _SUZ * BLOCK + j]
                    c00 = lane[_SC00 + j]
                    c01 = lane[_SC01 + j]
                    c02 = lane[_SC02 + j]
                    c11 = lane[_SC11 + j]
                    c12 = lane[_SC12 + j]
                    c22 = lane[_SC22 + j]
                    leverage = (
                        ux * (c00 * ux + c01 * uy + c02 * uz)
                        + uy * (c01 * ux + c11 * uy + c12 * uz)
                        + uz * (c02 * ux + c12 * uy + c22 * uz)
                    ) * lane[_SINVDET + j]
                    # t² = e² / (s_(k)² (1 − h)) = (n − 4) e² / (S (1 − h) − e²): one division, no
                    # square root per anchor (the largest t² is rooted once, below).
                    squared = e * e
                    left = lane[_STOTAL + j] * (1.0 - leverage) - squared
                    t2 = lane[_SDOF + j] * squared / left if left > 0.0 else (np.inf if e != 0.0 else 0.0)
                    better = use & (leverage < LEVERAGE_CEILING) & (t2 > lane[_SBEST + j])
                    lane[_SBEST + j] = t2 if better else lane[_SBEST + j]
                    lane[_SWORST + j] = float(k) if better else lane[_SWORST + j]
            for j in range(BLOCK):
                i = first + j
                if i >= stop:
                    break
                count = int(lane[_SCOUNT + j])
                usable[i] = count
                scored = (
                    count >= MIN_TO_REJECT
                    and np.isfinite(positions[i, 0])
                    and np.isfinite(positions[i, 1])
                    and np.isfinite(positions[i, 2])
                    and lane[_SDET + j] > 0.0
                )
                worst[i] = int(lane[_SWORST + j]) if scored else -1
                score[i] = np.sqrt(lane[_SBEST + j]) if scored else 0.0


class Scores(NamedTuple):
    """What ``score_residuals`` finds at each problem's answer."""

    worst: np.ndarray
    """(M,) int64: anchor with the largest externally studentized residual; −1 where fewer than
    ``MIN_TO_REJECT`` anchors are usable, the position is not finite or the geometry is singular."""
    score: np.ndarray
    """(M,) float64 [-]: its |t_k| (0 where ``worst`` is −1; +inf where the other anchors fit exactly)."""
    usable: np.ndarray
    """(M,) int64: usable (non-NaN) ranges."""


def score_residuals(anchors: np.ndarray, ranges: np.ndarray, positions: np.ndarray) -> Scores:
    """Each problem's anchor with the largest externally studentized residual, and its usable-anchor count.

    Parameters
    ----------
    anchors : (K, 3) array [m]
    ranges : (M, K) array [m]
        NaN masks an anchor.
    positions : (M, 3) array [m]
        The answers to score the residuals at.

    Returns
    -------
    Scores
    """
    n_problems = ranges.shape[0]
    scores = Scores(np.empty(n_problems, dtype=np.int64), np.empty(n_problems), np.empty(n_problems, dtype=np.int64))
    _score_kernel(
        np.ascontiguousarray(anchors[:, 0]),
        np.ascontiguousarray(anchors[:, 1]),
        np.ascontiguousarray(anchors[:, 2]),
        np.ascontiguousarray(ranges),
        np.ascontiguousarray(positions),
        *scores,
    )
    return scores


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
    huber = {"loss": "huber", "f_scale": f_scale, **options}
    plain = {"loss": "linear", "f_scale": f_scale, **options}
    n_anchors = anchors.shape[0]
    if threshold is not None:
        limit = np.full(n_anchors + 1, float(threshold))
    else:
        # One quantile per anchor count (at most K + 1 of them), not one scipy call per problem.
        # scipy.stats is imported here, not with the package: it costs ≈ 0.4 s of every
        # `anchorplan design` start-up, and only this solver needs it.
        from scipy.stats import t as student_t

        counts = np.arange(n_anchors + 1)
        limit = student_t.isf(significance / (2.0 * np.maximum(counts, 1)), np.maximum(counts - 4, 1))
    # Residuals are scored at a Huber answer: a least-squares answer is pulled towards a gross
    # outlier, which spreads its error over the other anchors and hides it.
    robust = solve_checked(anchors, flat, start, box, **huber)
    positions = robust.positions
    iterations = robust.iterations
    # The problems that drop an anchor (those of the first round; later rounds' are among them),
    # their ranges with the dropped anchors NaN, and where the current round's ones are in there.
    changed = masked = where = None
    subset = flat
    answers = positions
    # No round with K = 4 (a drop needs MIN_TO_REJECT usable anchors): no scoring pass either.
    for _ in range(n_anchors - MIN_USABLE_3D):
        with _threads_for(subset.shape[0]):
            scores = score_residuals(anchors, subset, answers)
        drop = (scores.worst >= 0) & (scores.score > limit[scores.usable])
        if not drop.any():
            break
        if changed is None:
            changed = np.flatnonzero(drop)
            masked = flat[changed]
            where = np.arange(changed.size)
        else:
            where = where[drop]
        masked[where, scores.worst[drop]] = np.nan
        subset = masked[where]
        with _threads_for(subset.shape[0]):
            # From the linear start without the dropped anchor (from the last answer, a dropped
            # outlier's pull lingers: 16 % of the planted 5 m outliers then end elsewhere, 2 % so).
            restart = initial_positions(anchors, subset, "linear", box)
            again = solve_checked(anchors, subset, restart, box, **huber)
        answers = again.positions
        positions[changed[where]] = answers
        iterations[changed[where]] += again.iterations
    # The answer: least squares on the anchors kept, from the robust answer. Every problem, also
    # where the Huber answer has all residuals within C (a least-squares stationary point too):
    # from there the least-squares solve still moves it by up to ~1e-7 m, and by decimetres
    # where the Huber solve stopped at a wall of the box. One solve of all problems on their
    # original ranges (no copy of them) and one of those that dropped an anchor on what they
    # kept, whose answers replace the first's (every problem's solve is independent of the others).
    final = solve_checked(anchors, flat, positions, box, **plain)
    if changed is not None:
        with _threads_for(changed.size):
            kept = solve_checked(anchors, masked, positions[changed], box, **plain)
        final.positions[changed] = kept.positions
        final.converged[changed] = kept.converged
        final.iterations[changed] = kept.iterations
        final.cost[changed] = kept.cost
        final.unlocalizable[changed] = kept.unlocalizable
    return LocateResult(final.positions, final.converged, final.iterations + iterations, final.cost,
                        final.unlocalizable)


levenberg_marquardt_reject.options_model = RejectOptions  # type: ignore[attr-defined]
