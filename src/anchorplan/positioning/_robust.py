"""Robust Levenberg–Marquardt: Huber, soft-L1 and Cauchy losses in the same lane kernel.

The objective is ``Σ_k C² ρ(e_k² / C²)`` [m²] with scipy's losses and ``C = f_scale`` [m], as
``scipy.optimize.least_squares(loss=..., f_scale=C)`` minimises (scipy reports half of it):

* Huber: ``ρ(z) = z`` for ``z ≤ 1``, else ``2√z − 1`` (quadratic within C, linear beyond);
* soft-L1: ``ρ(z) = 2(√(1 + z) − 1)`` (a smooth Huber);
* Cauchy: ``ρ(z) = ln(1 + z)`` (bounded influence: far outliers barely pull).

The lane kernel (``_lm_lanes._lm_kernel``) takes the loss code and weights every residual's
gradient and Hessian terms by ``ρ'(z_k)`` (iteratively reweighted least squares inside the one
kernel: the weights are re-evaluated at every trial point, the gradient is exact, so the fixed
point is the robust minimum). Damping, trust radius, bounds, masks (NaN ranges) and the
stopping rule are those of plain ``levenberg_marquardt``; ``LocateResult.cost`` is the robust
objective. The start is the same linear (unweighted) trilateration.
"""

from __future__ import annotations

from typing import Annotated

import numpy as np
from numba import njit
from pydantic import BaseModel, ConfigDict, Field, Strict

from anchorplan.positioning._least_squares import run_kernel
from anchorplan.positioning._lm_evaluate import _robust_terms
from anchorplan.positioning._lsq_common import CAUCHY, GTOL, LINEAR, LOSS_CODES, MAX_ITERATIONS, XTOL
from anchorplan.positioning._multistart import mirror_multistart
from anchorplan.positioning._result import LocateResult
from anchorplan.positioning._validate import MAX_OPTION_INTEGER, as_flat_problems

F_SCALE = 0.2
"""Default soft margin C [m]: a few times the DW1000's line-of-sight range σ (≈ 0.05–0.1 m), so
Gaussian scatter stays (nearly) quadratic and NLOS / multipath errors of metres are down-weighted."""

StrictFloat = Annotated[float, Strict()]
StrictInt = Annotated[int, Strict()]


class LevenbergMarquardtOptions(BaseModel):
    """Options every Levenberg–Marquardt variant takes."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    max_iterations: StrictInt = Field(
        MAX_ITERATIONS, ge=0, le=MAX_OPTION_INTEGER, description="Iteration budget per solve [-] (rejected steps count)."
    )
    xtol: StrictFloat = Field(XTOL, ge=0.0, description="Relative step tolerance [-] (times √(1 + ‖p‖²) [m]).")
    gtol: StrictFloat = Field(GTOL, ge=0.0, description="Tolerance on the gradient of ½ · robust cost [m].")
    multistart: Annotated[bool, Strict()] = Field(
        False, description="Also start from the mirror image across the anchors' best-fit plane (keep the lower cost)."
    )


class RobustOptions(LevenbergMarquardtOptions):
    """Options of the robust-loss Levenberg–Marquardt solvers."""

    f_scale: StrictFloat = Field(
        F_SCALE, gt=0.0, description="Soft margin C [m] between inlier and outlier residuals (scipy's f_scale)."
    )


@njit(cache=True, error_model="numpy")
def _loss_terms_kernel(residuals, loss, f_scale, terms, weights, curvatures):
    c2 = f_scale * f_scale
    for i in range(residuals.shape[0]):
        e = residuals[i]
        if loss == LINEAR:
            terms[i] = e * e
            weights[i] = 1.0
            curvatures[i] = 1.0
            continue
        term, weight, curvature = _robust_terms(e, loss, f_scale)
        # The kernel's Cauchy term is z (its lanes take one logarithm per group of anchors).
        terms[i] = c2 * np.log1p(term) if loss == CAUCHY else term
        weights[i] = weight
        curvatures[i] = curvature


def loss_terms(
    residuals: np.ndarray, loss: str, f_scale: float = F_SCALE
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cost terms ``C² ρ(z)``, weights ``ρ'(z)`` and curvature weights of residuals e, ``z = e²/C²``.

    The same ρ as ``robust_levenberg_marquardt`` (one implementation, ``_lm_evaluate._robust_terms``),
    element by element, for callers outside the kernel (the planar refinement of ``validation``).

    Parameters
    ----------
    residuals : array [m]
        Any shape.
    loss : {"linear", "huber", "soft_l1", "cauchy"}
    f_scale : float
        Soft margin C [m] (> 0).

    Returns
    -------
    terms : array [m²]
        ``C² ρ(e²/C²)`` (``e²`` for ``"linear"``), shape of ``residuals``.
    weights : array [-]
        ``ρ'(z)`` in (0, 1] (1 for ``"linear"``); ``Σ ρ'_k e_k ∇e_k`` is the gradient of ``½ Σ terms``.
    curvatures : array [-]
        ``α = max(ρ' + 2zρ'', 0)`` (1 for ``"linear"``); ``Σ α_k ∇e_k ∇e_kᵀ + ρ'_k e_k ∇²e_k`` is the
        Hessian of ``½ Σ terms`` (α clipped as scipy does).
    """
    if loss not in LOSS_CODES:
        raise ValueError(f"loss must be one of {sorted(LOSS_CODES)}, got {loss!r}")
    if not (np.isfinite(f_scale) and f_scale > 0.0):
        raise ValueError(f"f_scale must be a positive number of metres, got {f_scale!r}")
    e = np.ascontiguousarray(residuals, dtype=float)
    terms, weights, curvatures = np.empty(e.size), np.empty(e.size), np.empty(e.size)
    _loss_terms_kernel(e.reshape(-1), LOSS_CODES[loss], float(f_scale), terms, weights, curvatures)
    return terms.reshape(e.shape), weights.reshape(e.shape), curvatures.reshape(e.shape)


def robust_levenberg_marquardt(
    anchor_positions: np.ndarray,
    ranges: np.ndarray,
    initial: np.ndarray,
    bounds: np.ndarray | None = None,
    *,
    loss: str = "huber",
    f_scale: float = F_SCALE,
    max_iterations: int = MAX_ITERATIONS,
    xtol: float = XTOL,
    gtol: float = GTOL,
    multistart: bool = False,
) -> LocateResult:
    """Levenberg–Marquardt on ``Σ C² ρ(e_k²/C²)`` with a robust loss, batched and compiled.

    Parameters
    ----------
    anchor_positions : (K, 3) array [m]
    ranges : (M, K) array [m]
        NaN masks an anchor (see ``locate``).
    initial : (M, 3) array [m]
    bounds : (2, 3) array [m], optional
    loss : {"huber", "soft_l1", "cauchy", "linear"}
        scipy's loss names; ``"linear"`` is plain ``levenberg_marquardt``.
    f_scale : float
        Soft margin C [m] (> 0).
    max_iterations, xtol, gtol, multistart
        As ``levenberg_marquardt``.

    Returns
    -------
    LocateResult
        Flat ``(M,)``; ``cost`` [m²] is the robust objective ``Σ C² ρ(e_k²/C²)``.
    """
    if loss not in LOSS_CODES:
        raise ValueError(f"loss must be one of {sorted(LOSS_CODES)}, got {loss!r}")
    if not (np.isfinite(f_scale) and f_scale > 0.0):
        raise ValueError(f"f_scale must be a positive number of metres, got {f_scale!r}")
    anchors, flat, start, box = as_flat_problems(anchor_positions, ranges, initial, bounds)
    return solve_checked(anchors, flat, start, box, loss=loss, f_scale=f_scale, max_iterations=max_iterations,
                         xtol=xtol, gtol=gtol, multistart=multistart)


def solve_checked(
    anchors: np.ndarray,
    ranges: np.ndarray,
    initial: np.ndarray,
    bounds: np.ndarray | None,
    *,
    loss: str,
    f_scale: float,
    max_iterations: int,
    xtol: float,
    gtol: float,
    multistart: bool,
) -> LocateResult:
    """``robust_levenberg_marquardt`` on arguments already checked and coerced (``as_flat_problems``).

    For a caller that solves the same problems several times (``_reject``): the checks scan
    every range for ±inf, a pass as long as a fifth of a solve. ``loss="linear"`` is plain
    ``levenberg_marquardt``, bit for bit (the same kernel and arguments).
    """
    options = {"loss": loss, "f_scale": f_scale, "max_iterations": max_iterations, "xtol": xtol, "gtol": gtol}
    if multistart:
        return mirror_multistart(robust_levenberg_marquardt, anchors, ranges, initial, bounds, **options)
    return run_kernel(True, anchors, ranges, initial, bounds, max_iterations, xtol, gtol, LOSS_CODES[loss], f_scale)


def _registered(loss: str, title: str):
    def solver(
        anchor_positions: np.ndarray,
        ranges: np.ndarray,
        initial: np.ndarray,
        bounds: np.ndarray | None = None,
        *,
        f_scale: float = F_SCALE,
        max_iterations: int = MAX_ITERATIONS,
        xtol: float = XTOL,
        gtol: float = GTOL,
        multistart: bool = False,
    ) -> LocateResult:
        return robust_levenberg_marquardt(
            anchor_positions, ranges, initial, bounds, loss=loss, f_scale=f_scale,
            max_iterations=max_iterations, xtol=xtol, gtol=gtol, multistart=multistart,
        )

    solver.__name__ = solver.__qualname__ = f"levenberg_marquardt_{loss}"
    solver.__doc__ = (
        f"{title}\n\n    ``robust_levenberg_marquardt`` with ``loss={loss!r}``; options: ``RobustOptions``"
        " (f_scale [m], max_iterations, xtol, gtol, multistart)."
    )
    solver.options_model = RobustOptions  # type: ignore[attr-defined]
    solver.loss = loss  # type: ignore[attr-defined]  (read by validation's planar refinement)
    return solver


levenberg_marquardt_huber = _registered(
    "huber", "Levenberg–Marquardt with the Huber loss: quadratic within f_scale [m], linear beyond."
)
levenberg_marquardt_soft_l1 = _registered(
    "soft_l1", "Levenberg–Marquardt with the soft-L1 loss 2C²(√(1 + e²/C²) − 1), C = f_scale [m]."
)
levenberg_marquardt_cauchy = _registered(
    "cauchy", "Levenberg–Marquardt with the Cauchy loss C² ln(1 + e²/C²), C = f_scale [m]: far outliers barely pull."
)
