"""The planar refinement under the experiment's solver: its loss, or its residual rejection.

A planar experiment's solver only gives the start (``_solve``); the refinement in x, y
(``_planar.planar_least_squares``) must minimise what that solver minimises, or a robust
solver's answer is pulled back to the plain least-squares one. ``planar_objective`` reads
that from the positioning registry: the robust Levenberg–Marquardt solvers carry their
``loss`` (scipy's names) and take ``f_scale`` [m]; ``levenberg-marquardt-reject`` is the
rejection below; every other solver (plain LM, Gauss–Newton, Nelder–Mead, plug-ins)
minimises ``Σ e_k²``.

Rejection in the plane (``planar_reject``) is ``positioning._reject``'s rule with the planar
problem's two unknowns instead of three: after a Huber solve, with ``u_k`` the Jacobian row
``∂e_k/∂(x, y)``, ``h_k = u_kᵀ (Σ_j u_j u_jᵀ)⁻¹ u_k``, n usable anchors and ``S = Σ e_j²``,

    s_(k)² = (S − e_k²/(1 − h_k)) / (n − 3),     t_k = e_k / (s_(k) √(1 − h_k))   [-]

and the worst anchor is dropped while ``|t_k|`` exceeds the Bonferroni critical value
``t_{n−3}⁻¹(1 − significance/(2n))`` and n ≥ 4; then least squares on the anchors kept.
The 3-D rule cannot stand in for it: with z pinned its leverage counts a z column the solve
does not have and its ``n − 4`` degrees of freedom need five anchors, so on four anchors (the
DW1000 runs) the 3-D reject solve never drops one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import t as student_t

from anchorplan.positioning import SOLVERS, resolve_solver
from anchorplan.positioning._reject import LEVERAGE_CEILING, SIGNIFICANCE
from anchorplan.positioning._robust import F_SCALE
from anchorplan.validation._planar import planar_least_squares

PLANAR_UNKNOWNS = 2
"""Unknowns of a planar solve (x, y) [-]."""
MIN_TO_REJECT = PLANAR_UNKNOWNS + 2
"""Usable anchors a planar problem needs for one to be dropped (≥ 3 kept; ``s_(k)`` needs n > 3),
and for a robust loss to act: with 3 anchors a single outlier is not identifiable. On the DW1000
runs (LOS B3, Huber) the robust loss on 3-anchor epochs raised their mean error from 2.9 m to
3.7 m (a few epochs jumping 20 m to the mirror intersection), against 0.345 → 0.339 m on the
4-anchor epochs."""


@dataclass(frozen=True)
class PlanarObjective:
    """What the planar refinement minimises.

    Attributes
    ----------
    loss : str
        scipy's loss name ("linear", "huber", "soft_l1", "cauchy").
    f_scale : float
        Soft margin C [m] of a robust loss, or of the rejection's Huber solves.
    reject : bool
        Residual rejection (``levenberg-marquardt-reject``) instead of a loss.
    threshold : float or None
        Fixed |t| [-] above which the worst anchor is dropped; None: the Bonferroni value.
    significance : float
        False-rejection probability per round [-] that sets the default threshold.
    """

    loss: str = "linear"
    f_scale: float = F_SCALE
    reject: bool = False
    threshold: float | None = None
    significance: float = SIGNIFICANCE

    @property
    def plain(self) -> bool:
        """True for plain least squares (the refinement every non-robust solver gets)."""
        return self.loss == "linear" and not self.reject


def planar_objective(solver, options: dict) -> PlanarObjective:
    """The planar refinement's objective for a solver name (or callable) and its options.

    Parameters
    ----------
    solver : str or callable
        As ``positioning.resolve_solver``.
    options : dict
        The solver's options (``f_scale`` [m], ``threshold`` [-], ``significance`` [-] are read).

    Returns
    -------
    PlanarObjective
    """
    function = resolve_solver(solver)
    f_scale = float(options.get("f_scale", F_SCALE))
    if function is SOLVERS["levenberg-marquardt-reject"]:
        return PlanarObjective("linear", f_scale, True, options.get("threshold"),
                               float(options.get("significance", SIGNIFICANCE)))
    loss = getattr(function, "loss", "linear")
    return PlanarObjective(loss, f_scale if loss != "linear" else F_SCALE)


def worst_planar_anchors(anchors: np.ndarray, ranges: np.ndarray, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each planar problem's anchor with the largest externally studentized residual (2 unknowns).

    Parameters
    ----------
    anchors : (K, 3) array [m]
    ranges : (M, K) array [m]
        NaN masks an anchor.
    positions : (M, 3) array [m]
        The answers (z = tag height) to score the residuals at.

    Returns
    -------
    worst : (M,) int64 array
        Anchor index; −1 where fewer than ``MIN_TO_REJECT`` anchors are usable, the position is
        not finite or the geometry is singular.
    score : (M,) float64 array [-]
        Its |t_k| (0 where ``worst`` is −1; +inf where the other anchors fit exactly).
    """
    usable = ~np.isnan(ranges)
    delta = positions[:, None, :] - anchors[None, :, :]
    distance = np.linalg.norm(delta, axis=-1)
    residual = np.where(usable, distance - np.where(usable, ranges, 0.0), 0.0)
    u = np.where(usable[..., None], delta[..., :2] / distance[..., None], 0.0)
    a00, a01, a11 = (np.einsum("mk,mk->m", u[..., i], u[..., j]) for i, j in ((0, 0), (0, 1), (1, 1)))
    determinant = a00 * a11 - a01 * a01
    n = usable.sum(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        leverage = (a11[:, None] * u[..., 0] ** 2 - 2.0 * a01[:, None] * u[..., 0] * u[..., 1]
                    + a00[:, None] * u[..., 1] ** 2) / determinant[:, None]
        keep = 1.0 - leverage
        total = np.einsum("mk,mk->m", residual, residual)
        scatter = (total[:, None] - residual**2 / keep) / (n[:, None] - PLANAR_UNKNOWNS - 1)
        t = np.where(scatter > 0.0, np.abs(residual) / np.sqrt(scatter * keep), np.where(residual != 0.0, np.inf, 0.0))
    scored = (usable & (leverage < LEVERAGE_CEILING)
              & ((n >= MIN_TO_REJECT) & (determinant > 0.0) & np.isfinite(positions).all(axis=1))[:, None])
    t = np.where(scored, t, -np.inf)
    worst = np.argmax(t, axis=1)
    score = t[np.arange(t.shape[0]), worst]
    found = score > -np.inf
    return np.where(found, worst, -1), np.where(found, score, 0.0)


def planar_reject(
    anchor_positions: np.ndarray,
    ranges: np.ndarray,
    tag_height: float,
    initial: np.ndarray,
    xy_bounds: np.ndarray | None = None,
    *,
    threshold: float | None = None,
    significance: float = SIGNIFICANCE,
    f_scale: float = F_SCALE,
) -> tuple[np.ndarray, np.ndarray]:
    """Planar least squares after dropping, round by round, each problem's worst outlying anchor.

    Parameters
    ----------
    anchor_positions : (K, 3) array [m]
    ranges : (M, K) array [m]
        NaN masks an anchor.
    tag_height : float
        z of every tag [m].
    initial : (M, 2) or (M, 3) array [m]
        Start points (only x, y used).
    xy_bounds : (2, 2) array [m], optional
    threshold : float, optional
        Largest |t| [-] an anchor may keep; default the Bonferroni value for ``significance``.
    significance : float
        False-rejection probability per round [-].
    f_scale : float
        Soft margin C [m] of the Huber solves whose residuals are scored.

    Returns
    -------
    positions : (M, 3) array [m]
        Least squares on the anchors each problem kept; z equals ``tag_height``.
    kept : (M, K) bool array
        The anchors each problem kept (False also where the range was NaN).
    """
    anchors = np.asarray(anchor_positions, float)
    working = np.array(ranges, float, copy=True)
    # Scored at a Huber answer: least squares is pulled towards a gross outlier and hides it.
    positions, _ = planar_least_squares(anchors, working, tag_height, initial, xy_bounds, loss="huber", f_scale=f_scale)
    counts = np.arange(anchors.shape[0] + 1)
    # One quantile per anchor count, not one scipy call per problem.
    critical = student_t.isf(significance / (2.0 * np.maximum(counts, 1)),
                             np.maximum(counts - PLANAR_UNKNOWNS - 1, 1))
    active = np.arange(working.shape[0])
    for _ in range(anchors.shape[0] - MIN_TO_REJECT + 1):
        worst, score = worst_planar_anchors(anchors, working[active], positions[active])
        usable = np.count_nonzero(~np.isnan(working[active]), axis=1)
        limit = critical[usable] if threshold is None else threshold
        drop = (worst >= 0) & (score > limit)
        if not drop.any():
            break
        active = active[drop]
        working[active, worst[drop]] = np.nan
        positions[active], _ = planar_least_squares(anchors, working[active], tag_height, positions[active], xy_bounds,
                                                    loss="huber", f_scale=f_scale)
    final, _ = planar_least_squares(anchors, working, tag_height, positions, xy_bounds)
    return final, ~np.isnan(working)


def planar_refine(
    anchor_positions: np.ndarray,
    ranges: np.ndarray,
    tag_height: float,
    initial: np.ndarray,
    xy_bounds: np.ndarray | None,
    objective: PlanarObjective,
) -> np.ndarray:
    """Positions (M, 3) [m] at z = ``tag_height`` minimising ``objective`` from ``initial`` (see the module).

    A robust loss acts only on problems with at least ``MIN_TO_REJECT`` (4) usable ranges, as the
    rejection does; problems with 3 get plain least squares (see ``MIN_TO_REJECT``'s note below).
    """
    ranges, initial = np.asarray(ranges, float), np.asarray(initial, float)
    if objective.reject:
        positions, _ = planar_reject(anchor_positions, ranges, tag_height, initial, xy_bounds,
                                     threshold=objective.threshold, significance=objective.significance,
                                     f_scale=objective.f_scale)
        return positions
    if objective.loss == "linear":
        return planar_least_squares(anchor_positions, ranges, tag_height, initial, xy_bounds)[0]
    # One redundant range cannot tell an outlier from the geometry: any robust loss then prefers
    # fitting two of the three ranges exactly, at one of their two circle intersections (on the
    # DW1000 runs often the mirror image, metres off), over the least-squares compromise.
    robust = np.count_nonzero(~np.isnan(ranges), axis=1) >= MIN_TO_REJECT
    positions = np.empty((ranges.shape[0], 3))
    for rows, loss in ((robust, objective.loss), (~robust, "linear")):
        if rows.any():
            positions[rows], _ = planar_least_squares(anchor_positions, ranges[rows], tag_height, initial[rows], xy_bounds,
                                                      loss=loss, f_scale=objective.f_scale)
    return positions
