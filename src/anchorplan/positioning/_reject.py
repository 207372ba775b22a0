"""Levenberg–Marquardt with residual-based outlier rejection, compiled and batched.

Each problem's anchors are scored by their externally studentized residual at a robust answer
(a least-squares answer pulled towards a gross outlier hides it): with ``e_k`` the residual
[m], ``u_k = (p − a_k)/d_k`` the Jacobian row, ``h_k = u_kᵀ (Σ_j u_j u_jᵀ)⁻¹ u_k`` its leverage,
``n`` usable anchors and ``S = Σ e_j²``,

    s_(k)² = (S − e_k² / (1 − h_k)) / (n − 4),     t_k = e_k / (s_(k) √(1 − h_k))   [-]

(the scatter estimated without anchor k; unlike the internally studentized residual, bounded
by √(n − 3), it grows without limit for a gross outlier). The robust answer is the Huber
minimum (``_robust``, C = f_scale). Where every residual at the least-squares answer is within
C (and that answer is off the box's walls), the Huber objective equals the least-squares one
around it, so that answer *is* a Huber minimum and is scored as it is; the Huber solve (from
the linear start) runs only on the other problems, ~1 % of clean ones. Where the largest |t_k|
exceeds the threshold and at least ``MIN_TO_REJECT`` anchors are usable, that anchor is masked
(its range set to NaN) and the problem re-solved (Huber, from the linear start without it);
rounds repeat until no problem drops an anchor; the answer is least squares on the anchors
kept, from the Huber answer (the least-squares answer itself where no Huber solve was needed).
Each round is one compiled scoring pass (``score_and_step``, problems in SIMD lanes, which also
takes the least-squares solve's first iteration, where nearly all of them stop) and one batched
solve of the problems that dropped one, from their linear starts without it (one parallel pass
for all their mask patterns); a Python loop per round, at most ``K − 4`` rounds, never one per
problem.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Annotated

import numba
import numpy as np
from pydantic import Field, Strict

from anchorplan.positioning._lsq_common import CHUNK, GTOL, MAX_ITERATIONS, XTOL
from anchorplan.positioning._mask import MIN_USABLE_3D
from anchorplan.positioning._result import LocateResult
from anchorplan.positioning._robust import F_SCALE, LevenbergMarquardtOptions, solve_checked
from anchorplan.positioning._score_pass import (  # noqa: F401 (the scores and their constants: this module's interface too)
    LEVERAGE_CEILING,
    MIN_TO_REJECT,
    Scores,
    _fields,
    score_and_step,
    score_residuals,
)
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
        Soft margin C [m] of the Huber solves whose residuals are scored, and the residual bound
        [m] below which the least-squares answer counts as a Huber minimum.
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
    # Residuals are scored at a robust answer: a least-squares answer is pulled towards a gross
    # outlier, which spreads its error over the other anchors and hides it. But where every
    # residual at the least-squares answer is within C, the Huber objective equals the
    # least-squares one around it (same value, gradient and Hessian), so that answer is a
    # Huber minimum too and the Huber solve is needed only for the other problems (1–3 % of
    # clean ones): one least-squares solve of all, one scoring pass, the Huber solves of the few.
    first = solve_checked(anchors, flat, start, box, **plain)
    steps = {"max_iterations": max_iterations, "xtol": xtol, "gtol": gtol, "thresholds": limit, "f_scale": f_scale}
    look = score_and_step(anchors, flat, first.positions, box, with_step=False, **steps)
    final = first
    positions = first.positions.copy()
    # Iterations of every solve of a problem whose answer is not the first solve's.
    iterations = first.iterations.copy()
    running = np.zeros(flat.shape[0], dtype=np.bool_)
    scores, drop = look.scores, look.drop
    suspect = np.flatnonzero(~(look.inside & first.converged))
    if suspect.size:
        # The Huber answer, and least squares on all anchors from it (begun in the scoring pass,
        # ``score_and_step``: one start evaluation serves the scores and the solve; the few
        # still running after one iteration are solved on at the end). Every one of them: also
        # where all residuals at the Huber answer are within C, the least-squares solve from
        # there moves it by up to ~1e-7 m (the Huber solve stops once its predicted decrease is
        # within the cost's rounding noise), by decimetres where it stopped at a wall of the box.
        with _threads_for(suspect.size):
            robust = solve_checked(anchors, flat[suspect], start[suspect], box, **huber)
            step = score_and_step(anchors, flat[suspect], robust.positions, box, **steps)
        positions[suspect] = robust.positions
        iterations[suspect] += robust.iterations
        for field, value in zip(_fields(final), _fields(step.result)):
            field[suspect] = value
        running[suspect] = step.running
        scores.worst[suspect] = step.scores.worst
        drop[suspect] = step.drop
    # The problems that drop an anchor (those of the first round; later rounds' are among them),
    # their ranges with the dropped anchors NaN, and where the current round's ones are in there.
    changed = masked = where = None
    # No round with K = 4 (a drop needs MIN_TO_REJECT usable anchors).
    for _ in range(n_anchors - MIN_USABLE_3D):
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
        rows = changed[where]
        with _threads_for(subset.shape[0]):
            # From the linear start without the dropped anchor (from the last answer, a dropped
            # outlier's pull lingers: 16 % of the planted 5 m outliers then end elsewhere, 2 % so).
            restart = initial_positions(anchors, subset, "linear", box)
            again = solve_checked(anchors, subset, restart, box, **huber)
            step = score_and_step(anchors, subset, again.positions, box, **steps)
        positions[rows] = again.positions
        iterations[rows] += again.iterations
        for field, value in zip(_fields(final), _fields(step.result)):
            field[rows] = value
        running[rows] = step.running
        scores, drop = step.scores, step.drop
    if multistart:
        # The mirror restart needs the whole least-squares solve: of the suspects and of those
        # that dropped an anchor (on what they kept), from their robust answers.
        running[:] = False
        running[suspect] = True
        if changed is not None:
            running[changed] = True
    if running.any():
        rest = np.flatnonzero(running)
        kept_ranges = flat[rest]
        if changed is not None:
            # ``changed`` is sorted: where each of ``rest`` would be in it, and whether it is.
            row = np.minimum(np.searchsorted(changed, rest), changed.size - 1)
            dropped = changed[row] == rest
            kept_ranges[dropped] = masked[row[dropped]]
        with _threads_for(rest.size):
            solved = solve_checked(anchors, kept_ranges, positions[rest], box, **plain)
        for field, value in zip(_fields(final), _fields(solved)):
            field[rest] = value
    replaced = suspect if changed is None else np.union1d(suspect, changed)
    final.iterations[replaced] += iterations[replaced]
    return final


levenberg_marquardt_reject.options_model = RejectOptions  # type: ignore[attr-defined]
