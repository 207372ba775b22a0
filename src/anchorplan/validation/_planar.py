"""Planar solve: tag positions at a known, fixed height, batched, under the solver's loss.

``locate`` with a zero-width z range in ``bounds`` does not give the 2-D minimum: its 3-D
steps are computed with the z coupling and then clipped, so the least-squares solvers stop
early (up to centimetres off) and the Nelder–Mead simplex degenerates. Here the range cost is
minimised over (x, y) only, with z = tag height, by Levenberg–Marquardt on the 2×2 normal
equations (Marquardt's diagonal scaling), all problems at once. Start points come from the
caller (the experiment's own solver).

The cost is that of ``scipy.optimize.least_squares(loss=..., f_scale=C)`` (times 2)::

    F(x, y) = Σ_k C² ρ(e_k² / C²),    e_k = ‖p − a_k‖ − r_k,  p = (x, y, tag height)   [m²]

with the positioning solvers' losses (``positioning._robust.loss_terms``, one implementation
with the lane kernel's; ``"linear"``: ρ(z) = z, the plain ``Σ e_k²``). Plain least squares on
complete problems keeps the Gauss–Newton matrix ``JᵀJ`` (its numbers are published in
``docs/validation.md`` and must not move). A robust
loss, or a NaN-masked anchor, takes the Newton step on the exact Hessian of ½F, whose weights
``w_k = ρ'(e_k²/C²)`` are re-evaluated at every point: gradient ``g = Σ w_k e_k J_k``, so the
fixed point is the robust minimum, and where that Hessian is not positive definite the IRLS
matrix ``Σ w_k J_k J_kᵀ`` (see ``_weighted_parts``). Either way Marquardt's scaled damping and
the rule "keep a step only if it lowers F" are those of the plain solve.
"""

from __future__ import annotations

import numpy as np

from anchorplan.positioning import loss_terms
from anchorplan.positioning._robust import F_SCALE

MAX_ITERATIONS = 100
XTOL = 1e-10
INITIAL_DAMPING = 1e-3


def _cost_parts(xy: np.ndarray, anchors: np.ndarray, height_offset: np.ndarray, ranges: np.ndarray):
    delta = xy[:, None, :] - anchors[None, :, :2]
    distance = np.sqrt(np.einsum("mkc,mkc->mk", delta, delta) + height_offset[None, :] ** 2)
    residual = distance - ranges
    return np.einsum("mk,mk->m", residual, residual), delta, distance, residual


def _plain_derivatives(state):
    """Gradient of ½F and the Gauss–Newton matrix JᵀJ of plain least squares, from ``_cost_parts``."""
    _, delta, distance, residual = state
    jacobian = delta / distance[..., None]  # ∂‖p − a_k‖ / ∂(x, y)
    return np.einsum("mkc,mk->mc", jacobian, residual), np.einsum("mkc,mkd->mcd", jacobian, jacobian)


def _weighted_parts(xy, anchors, height_offset, ranges, usable, loss, f_scale):
    """Cost F [m²], gradient of ½F [m] and its Hessian [-] under a loss, masked anchors (``~usable``) out.

    With ``u_k = ∇d_k`` (x, y part of the unit vector), ``∇²d_k = (I − u_k u_kᵀ)/d_k``, so the
    Hessian of ½F is ``Σ c_k u_k u_kᵀ + D I`` with ``c_k = α_k − ρ'_k e_k/d_k`` and
    ``D = Σ ρ'_k e_k/d_k``. Unlike the lane kernel, c is not clipped at 0: with four clustered
    anchors seen from tens of metres the valley is so flat that the clipped curvature (larger than
    the true one) left soft-L1 converging linearly, ~3 % per iteration, and 8 % of seeded problems
    unconverged after 100 iterations (none unclipped). Where the Hessian is not positive definite
    (far from a minimum) the IRLS matrix ``Σ ρ'_k u_k u_kᵀ`` is used instead, a descent direction
    always; Gauss–Newton's (or IRLS's) linear convergence on metres of outlier residual is what
    the exact Hessian avoids near the minimum.
    """
    delta = xy[:, None, :] - anchors[None, :, :2]
    distance = np.sqrt(np.einsum("mkc,mkc->mk", delta, delta) + height_offset[None, :] ** 2)
    # A masked anchor's residual is set to 0 (no cost term for any loss) and its weights to 0.
    residual = np.where(usable, distance - np.where(usable, ranges, 0.0), 0.0)
    terms, weights, curvatures = loss_terms(residual, loss, f_scale)
    weights = np.where(usable, weights, 0.0)
    curvatures = np.where(usable, curvatures, 0.0)
    jacobian = delta / distance[..., None]
    gradient = np.einsum("mkc,mk->mc", jacobian, weights * residual)
    pull = weights * residual / distance
    coefficient = curvatures - pull
    outer = jacobian[..., :, None] * jacobian[..., None, :]
    hessian = np.einsum("mk,mkcd->mcd", coefficient, outer) + pull.sum(axis=1)[:, None, None] * np.eye(2)
    definite = (hessian[:, 0, 0] > 0.0) & (hessian[:, 0, 0] * hessian[:, 1, 1] > hessian[:, 0, 1] ** 2)
    irls = np.einsum("mk,mkcd->mcd", weights, outer)
    hessian = np.where(definite[:, None, None], hessian, irls)
    return terms.sum(axis=1), gradient, hessian


def planar_least_squares(
    anchor_positions: np.ndarray,
    ranges: np.ndarray,
    tag_height: float,
    initial: np.ndarray,
    xy_bounds: np.ndarray | None = None,
    *,
    loss: str = "linear",
    f_scale: float = F_SCALE,
    max_iterations: int = MAX_ITERATIONS,
    xtol: float = XTOL,
) -> tuple[np.ndarray, np.ndarray]:
    """Minimise the range cost ``Σ_k C² ρ(e_k²/C²)`` over (x, y) at z = ``tag_height``.

    Parameters
    ----------
    anchor_positions : (K, 3) array [m]
    ranges : (M, K) array [m]
        NaN masks an anchor in that problem (a problem needs 3 usable ones).
    tag_height : float
        z of every tag [m].
    initial : (M, 2) or (M, 3) array [m]
        Start points (only x, y used).
    xy_bounds : (2, 2) array [m], optional
        Min and max corner in x, y; steps are clipped into it.
    loss : {"linear", "huber", "soft_l1", "cauchy"}
        scipy's loss names; ``"linear"``: plain least squares ``Σ e_k²``.
    f_scale : float
        Soft margin C [m] of a robust loss (> 0; unused by ``"linear"``).
    max_iterations : int
    xtol : float
        Converged when the accepted step is ≤ xtol · (1 + ‖p‖) [m] (dimensionless factor).

    Returns
    -------
    positions : (M, 3) array [m]
        z equals ``tag_height``.
    converged : (M,) bool array
    """
    anchors = np.asarray(anchor_positions, float)
    r = np.asarray(ranges, float)
    xy = np.array(np.asarray(initial, float)[:, :2], copy=True)
    if xy_bounds is not None:
        xy = np.clip(xy, xy_bounds[0], xy_bounds[1])
    height_offset = tag_height - anchors[:, 2]
    usable = ~np.isnan(r)
    # Plain least squares on complete problems keeps its own expressions, bit for bit (its
    # numbers are published); a loss or a mask goes through the weighted ones.
    if loss == "linear" and usable.all():
        def parts(point):
            return _cost_parts(point, anchors, height_offset, r)
        derivatives = _plain_derivatives
    else:
        def parts(point):
            return _weighted_parts(point, anchors, height_offset, r, usable, loss, f_scale)

        def derivatives(state):
            return state[1], state[2]

    state = list(parts(xy))
    damping = np.full(xy.shape[0], INITIAL_DAMPING)
    converged = np.zeros(xy.shape[0], dtype=bool)
    active = np.isfinite(state[0])
    for _ in range(max_iterations):
        if not active.any():
            break
        gradient, normal = derivatives(state)
        # Marquardt scaling; the tiny floor keeps a degenerate (all-collinear) problem finite.
        a = normal[:, 0, 0] * (1.0 + damping) + 1e-300
        d = normal[:, 1, 1] * (1.0 + damping) + 1e-300
        b = normal[:, 0, 1]
        determinant = a * d - b * b
        step = np.column_stack([-(d * gradient[:, 0] - b * gradient[:, 1]), -(a * gradient[:, 1] - b * gradient[:, 0])])
        step /= determinant[:, None]
        trial = xy + step
        if xy_bounds is not None:
            trial = np.clip(trial, xy_bounds[0], xy_bounds[1])
        trial_state = parts(trial)
        better = active & np.isfinite(trial_state[0]) & (trial_state[0] < state[0])
        small = np.linalg.norm(trial - xy, axis=1) <= xtol * (1.0 + np.linalg.norm(xy, axis=1))
        # A step too small to matter ends the search whether or not it lowered the cost.
        finished = active & small
        xy[better] = trial[better]
        for held, new in zip(state, trial_state):
            held[better] = new[better]
        damping = np.where(better, damping / 3.0, damping * 2.0)
        converged |= finished
        active &= ~finished
    positions = np.column_stack([xy, np.full(xy.shape[0], float(tag_height))])
    return positions, converged
