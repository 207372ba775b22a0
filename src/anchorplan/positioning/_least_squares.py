"""Gauss–Newton and Levenberg–Marquardt on the range residuals: the batched, compiled solvers.

Levenberg–Marquardt runs in a structure-of-arrays kernel that advances ``BLOCK`` problems at
once, one per SIMD lane (``_lm_lanes``); Gauss–Newton, with its variable-length step-halving
line search, keeps a scalar kernel that advances one problem at a time (``_gauss_newton``).
Shared constants and symbols: ``_lsq_common``.
"""

from __future__ import annotations

import numpy as np

from anchorplan.positioning._gauss_newton import _gauss_newton_kernel
from anchorplan.positioning._lm_lanes import _lm_kernel
from anchorplan.positioning._lsq_common import (  # noqa: F401 (the constants are part of this module's interface)
    DAMPING_FLOOR,
    GTOL,
    INITIAL_DAMPING,
    LINEAR,
    MAX_ITERATIONS,
    NOISE_FACTOR,
    STEP_BACK,
    TRUST_GROW,
    TRUST_RADIUS,
    TRUST_SHRINK,
    XTOL,
)
from anchorplan.positioning._mask import required_anchors
from anchorplan.positioning._multistart import mirror_multistart
from anchorplan.positioning._result import LocateResult
from anchorplan.positioning._validate import as_flat_problems


def run_kernel(exact_hessian, anchors, ranges, initial, bounds, max_iterations, xtol, gtol, loss=LINEAR, f_scale=1.0):
    """Run the LM lane kernel (with ``loss``, a code of ``LOSS_CODES``, and ``f_scale`` [m]) or the GN kernel."""
    n_problems = ranges.shape[0]
    unlocalizable = np.zeros(n_problems, dtype=np.bool_)
    positions = np.empty((n_problems, 3))
    converged = np.empty(n_problems, dtype=np.bool_)
    iterations = np.empty(n_problems, dtype=np.int64)
    costs = np.empty(n_problems)
    has_bounds = bounds is not None
    box = bounds if has_bounds else np.zeros((2, 3))
    # Levenberg–Marquardt: the vectorised kernel; Gauss–Newton: the scalar one.
    arguments = (
        np.ascontiguousarray(anchors[:, 0]),
        np.ascontiguousarray(anchors[:, 1]),
        np.ascontiguousarray(anchors[:, 2]),
        ranges,
        initial,
        box[0].copy(),
        box[1].copy(),
        has_bounds,
        int(max_iterations),
        float(xtol),
        float(gtol),
    )
    outputs = (required_anchors(bounds), positions, converged, iterations, costs, unlocalizable)
    if exact_hessian:
        _lm_kernel(*arguments, int(loss), float(f_scale), *outputs)
    else:
        _gauss_newton_kernel(*arguments, *outputs)
    return LocateResult(positions, converged, iterations, costs, unlocalizable)


def levenberg_marquardt(
    anchor_positions: np.ndarray,
    ranges: np.ndarray,
    initial: np.ndarray,
    bounds: np.ndarray | None = None,
    *,
    max_iterations: int = MAX_ITERATIONS,
    xtol: float = XTOL,
    gtol: float = GTOL,
    multistart: bool = False,
) -> LocateResult:
    """Levenberg–Marquardt with the exact Hessian of the range residuals, batched and compiled.

    The model Hessian is ``JᵀJ + Σ e_k ∇²e_k`` (not ``JᵀJ``), so convergence stays quadratic
    when one coordinate is weakly observable (e.g. wall anchors in a 3 m high room), where
    Gauss–Newton slows to linear. Damping follows Nielsen: start ``μ = INITIAL_DAMPING · max
    diag H`` (1e-6); on an accepted step (actual and predicted decrease both positive) ``μ ← μ ·
    max(f, 1 − (2ρ − 1)³)``, ``ν ← 2``, with ``f = DAMPING_FLOOR`` (0.1) where ``D ≥ 0`` at the
    new point (``H = P + D·I`` with ``P`` semidefinite is then definite for any ``μ ≥ 0``) and
    Nielsen's ``f = 1/3`` elsewhere; otherwise (or when ``H + μI`` is not positive definite)
    ``μ ← μν``, ``ν ← 2ν``.

    Trust-region rule: the damped step ``s = −(H + μI)⁻¹ g`` is scaled down to max-norm ``Δ``
    when ``‖s‖∞ > Δ`` (before the box cut below; the max norm lets the kernel fold the cap into
    the solve's one division). ``Δ₀ = TRUST_RADIUS · (diagonal of the anchors' bounding box)``
    (0.1, ≈ 2 m in a 15 × 15 × 3 m room; 1 m for coincident anchors). A rejected step sets ``Δ ←
    TRUST_SHRINK · ‖s‖∞`` (¼ of its, possibly capped, length) and leaves ``μ``, ``ν`` unchanged if
    the step was capped (the length was wrong, not the damping); an accepted capped step with
    ``ρ > 0.75`` sets ``Δ ← TRUST_GROW · Δ`` (2). This stops the near-flat z curvature of wall
    anchors from producing metre-long first steps that are rejected one iteration at a time.

    Stopping rule: converged when ``max|g| ≤ gtol`` (gradient of ``½ cost`` [m]) or when the
    step is ``≤ xtol · √(1 + ‖p‖²)`` [m] (that last step is not taken); not converged after
    ``max_iterations`` iterations (rejected steps count) or when the start cost is not finite.
    Also converged after an accepted step whose predicted decrease is within the cost's rounding
    noise (``NOISE_FACTOR``; the next step would be quadratically smaller, and telling its
    decrease from noise used to take 1–3 rejected iterations). The step in the xtol test is the
    one after the trust-region cap, so repeated rejections that shrink ``Δ`` to the step
    tolerance also end the solve as converged (as growing μ did before).

    Parameters
    ----------
    anchor_positions : (K, 3) array [m]
    ranges : (M, K) array [m]
    initial : (M, 3) array [m]
        Start points (clipped into ``bounds``).
    bounds : (2, 3) array [m], optional
        Box (min corner, max corner). A step that would leave it is cut to ``STEP_BACK`` (90 %)
        of the way to the wall; from a point already at a wall the step is projected onto the box.
    max_iterations : int
    xtol : float
        Relative step tolerance (dimensionless; multiplies ``√(1 + ‖p‖²)`` [m]).
    gtol : float
        Gradient tolerance [m].
    multistart : bool
        Also start from the mirror image of the first answer across the anchors' best-fit plane
        and keep the lower cost (see ``mirror_multistart``).

    Returns
    -------
    LocateResult
        Flat ``(M,)`` diagnostics, positions ``(M, 3)`` [m].
    """
    anchors, flat, start, box = as_flat_problems(anchor_positions, ranges, initial, bounds)
    if multistart:
        return mirror_multistart(
            levenberg_marquardt, anchors, flat, start, box, max_iterations=max_iterations, xtol=xtol, gtol=gtol
        )
    return run_kernel(True, anchors, flat, start, box, max_iterations, xtol, gtol)


def gauss_newton(
    anchor_positions: np.ndarray,
    ranges: np.ndarray,
    initial: np.ndarray,
    bounds: np.ndarray | None = None,
    *,
    max_iterations: int = MAX_ITERATIONS,
    xtol: float = XTOL,
    gtol: float = GTOL,
    multistart: bool = False,
) -> LocateResult:
    """Plain Gauss–Newton on the range residuals with a step-halving line search.

    Each iteration solves ``JᵀJ s = −g`` and tries ``p + s, p + s/2, …`` (each kept in
    ``bounds``) until the cost decreases. Stopping rule: converged when ``max|g| ≤ gtol`` [m],
    when the full step is ``≤ xtol · √(1 + ‖p‖²)`` [m], or when halving reaches that size without a
    decrease (a rounding-level optimum); not converged after ``max_iterations`` or when ``JᵀJ`` is
    singular. Converges only linearly where a coordinate is weakly observable.

    Parameters and returns as ``levenberg_marquardt``.
    """
    anchors, flat, start, box = as_flat_problems(anchor_positions, ranges, initial, bounds)
    if multistart:
        return mirror_multistart(
            gauss_newton, anchors, flat, start, box, max_iterations=max_iterations, xtol=xtol, gtol=gtol
        )
    return run_kernel(False, anchors, flat, start, box, max_iterations, xtol, gtol)
