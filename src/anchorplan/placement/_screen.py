"""Analytic screen of anchor placements: range Fisher information → error bound → predicted errors.

For tag point t and anchor k at distance d_k, with u_k the unit vector from the anchor to the
tag, the R repeated ranges of the pair average to a range error of variance

    v_k = A²/3 + σ(d_k)²/R       ('per-pair': r_bias is drawn once per pair, so the uniform
                                   accuracy term does not average out over the repeats)
    v_k = (A²/3 + σ(d_k)²)/R     ('per-measurement': every repeat draws r_bias afresh)

(A²/3 is the variance of U(−A, A)). Linearised at the true position, the fused position error
(mean of the repeats' solutions, or solution of the mean ranges: the same to first order) is

    J = δI + Σ_k u_k u_kᵀ / v_k,    C = J⁻¹,    b = C Σ_k u_k β_k / v_k,    e ~ N(b, C),

where β_k = bias_offset + bias_scale · d_k is the device's systematic affine bias (the same for
every repeat, so it shifts the mean of e by its weighted least-squares projection b; zero for
every bundled preset) and δ = 1/prior_std² a weak prior (default prior_std: the diagonal of
the tag points' bounding box) that keeps J invertible for singular geometry. The predicted
mean error E‖e‖ and F(ε) = P(‖e‖ ≤ ε) come from the fixed sphere × χ₃ rules of
:mod:`anchorplan.placement._rules`:

    b = 0:   E‖e‖ = √(8/π) Σ_m w_m √(ω_mᵀ C ω_m)          (= √(8/π) R_G(λ₁, λ₂, λ₃), Carlson)
             F(ε) = Σ_m w_m F_χ₃(ε / √(ω_mᵀ C ω_m)),   F_χ₃(x) = erf(x/√2) − √(2/π) x e^{-x²/2}
    b ≠ 0:   along each ray e = b + r L ω_m, ‖e‖ ≤ ε holds for r in [r₋, r₊] (roots of a
             quadratic), so F(ε) = Σ_m w_m [F_χ₃(r₊) − F_χ₃(max(r₋, 0))]; E‖e‖ adds the χ₃
             Gauss rule over r.

Weak geometry: a tag whose bound has total variance tr C > prior_std²/2 (the ranges tell less
than the prior in some direction: collinear anchors, fewer than three) is counted ill-
conditioned; a tag on an anchor (d < 1 nm) gets no information from that anchor and is counted.
Coplanar anchors (thickness ≤ ``coplanar_tolerance``) leave a mirror image through their plane
that fits the ranges as well as the truth and that no bound shows: such placements are flagged
and penalised as if the solver returned the mirror image (error ≈ 2h for a tag at distance h
from the plane) half of the time: E‖e‖ → ½ E‖e‖ + ½ max(E‖e‖, 2h), F(ε) → ½ F(ε) (1 + [2h ≤ ε]).

In a site, per-pair effects (:class:`~anchorplan.placement._effects.PairEffects`) add a path bias
b_tk to β_k, an added σ s_tk in quadrature to σ(d_k) (v_k as above with σ² = σ(d_k)² + s_tk²),
and drop lost pairs from J; a tag with fewer than 4 usable anchors is a failed localization
(error +inf, 0 in F, left out of the mean; the search counts it at √(8/π)·prior_std), and a tag
that keeps only some anchors gets the mirror penalty of its own anchors' plane.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from anchorplan._errors import InputError
from anchorplan.models._device import DeviceModel
from anchorplan.placement._chi3 import MEAN_CHI3, chi3_table
from anchorplan.placement._effects import PairEffects, check_effects
from anchorplan.placement._kernel import BLOCK, screen_kernel
from anchorplan.placement._rules import (
    DEFAULT_FRACTION_ORDER,
    DEFAULT_SPHERE_ORDER,
    chi3_rule,
    half_sphere_rule,
    sphere_rule,
)
from anchorplan.placement._screen_inputs import PairTerms, ScreenSetup, make_setup, pair_terms


def failure_error(prior_std: float) -> float:
    """Error [m] a failed tag point counts with: the prior's mean error E‖e‖ = √(8/π)·prior_std.

    A tag with fewer than 4 usable ranges is not localized; "somewhere in the tag region" is
    what the prior δ = 1/prior_std² says, and its mean error is that of N(0, prior_std² I).
    """
    return MEAN_CHI3 * prior_std


@dataclass(frozen=True)
class ScreenResult:
    """Predicted localization quality of each placement (the analytic screen).

    Attributes
    ----------
    mean_error : (n_placements,) array [m]
        Predicted mean error ‖e‖ over the localized tag points (coplanar placements penalised;
        NaN when no tag point is localized).
    predicted_fraction : (n_placements, n_thresholds) array [-]
        Predicted F(ε_th): mean over all tag points of P(‖e‖ ≤ ε_th), a failed one counting 0
        (coplanar ones penalised).
    thresholds : (n_thresholds,) array [m]
    log_det : (n_placements,) array [-]
        Mean over tag points of log det(J + δI), J in [1/m²] (information volume; larger is better);
        a failed tag point counts with the prior's log det δ³.
    ill_conditioned : (n_placements,) int array
        Tag points whose bound has tr C > prior_std²/2.
    tag_on_anchor : (n_placements,) int array
        Tag points closer than 1 nm to an anchor.
    coplanar : (n_placements,) bool array
        Anchors on one plane (mirror ambiguity): flagged and penalised.
    planarity : (n_placements,) array [m]
        Smallest principal standard deviation of the anchors (0: coplanar).
    prior_std : float [m]
        Prior standard deviation behind δ = 1/prior_std² [1/m²].
    per_tag_mean_error : (n_placements, n_tags) array [m] or None
        Predicted mean error per tag point, when asked for (+inf for a failed one).
    failed : (n_placements,) int array or None
        Tag points with fewer than 4 usable anchors (failed localizations); None when the screen
        had no pair effects (then none can fail).
    n_tag_points : int
        Tag points screened.
    """

    mean_error: np.ndarray
    predicted_fraction: np.ndarray
    thresholds: np.ndarray
    log_det: np.ndarray
    ill_conditioned: np.ndarray
    tag_on_anchor: np.ndarray
    coplanar: np.ndarray
    planarity: np.ndarray
    prior_std: float
    per_tag_mean_error: np.ndarray | None = None
    failed: np.ndarray | None = None
    n_tag_points: int = 0

    def __len__(self) -> int:
        return len(self.mean_error)

    @property
    def localized_fraction(self) -> np.ndarray:
        """(n_placements,) [-]: share of the tag points with at least 4 usable anchors."""
        if self.failed is None:
            return np.ones(len(self))
        return 1.0 - self.failed / self.n_tag_points

    @property
    def penalised_mean_error(self) -> np.ndarray:
        """(n_placements,) [m]: the mean error with each failed tag point counted at the prior's
        mean error √(8/π)·prior_std (the search's mean-error key; the mean error itself when
        none fails)."""
        if self.failed is None or not self.failed.any():
            return self.mean_error
        localized = self.n_tag_points - self.failed
        total = np.where(localized > 0, self.mean_error * localized, 0.0)
        value = (total + self.failed * failure_error(self.prior_std)) / self.n_tag_points
        return np.where(self.failed > 0, value, self.mean_error)

    @property
    def flagged(self) -> np.ndarray:
        """(n_placements,) bool: coplanar, or any ill-conditioned tag, or a tag on an anchor."""
        return self.coplanar | (self.ill_conditioned > 0) | (self.tag_on_anchor > 0)


def screen_indexed(pairs: PairTerms, index_sets: np.ndarray, setup: ScreenSetup, per_tag: bool = False) -> ScreenResult:
    """Screen placements given as index sets into the anchors of ``pairs``.

    Parameters
    ----------
    pairs : PairTerms
        Terms of the anchors the sets index (e.g. all candidate places), for ``setup``'s tags.
    index_sets : (n_placements, n_chosen) int array
    setup : ScreenSetup
    per_tag : bool
        Also return the per-tag mean errors.
    """
    half_dirs, half_w = half_sphere_rule(setup.sphere_order)
    frac_dirs, frac_w = half_sphere_rule(setup.fraction_order)
    dirs, dirs_w = sphere_rule(setup.fraction_order)
    radii, radii_w = chi3_rule(setup.radial_nodes)
    has_mask = pairs.usable is not None
    usable = pairs.usable if has_mask else np.empty((0, 0))
    mean, frac, logdet, n_ill, n_on, coplanar, planarity, tag_mean, n_fail = screen_kernel(
        pairs.terms, pairs.positions, pairs.on_anchor, np.ascontiguousarray(index_sets, dtype=np.int64),
        setup.tag_positions, setup.delta, 0.5 * setup.prior_std**2, setup.coplanar_tolerance,
        half_dirs, half_w, frac_dirs, frac_w, dirs, dirs_w, radii, radii_w, setup.thresholds,
        setup.has_bias or pairs.has_bias, chi3_table(), per_tag, _block_size(len(index_sets)), usable, has_mask,
        setup.has_bias, setup.bounds if setup.bounds is not None else np.empty((0, 3)), setup.bounds is not None,
    )
    return ScreenResult(mean, frac, setup.thresholds, logdet, n_ill, n_on, coplanar, planarity,
                        setup.prior_std, tag_mean if per_tag else None, n_fail if has_mask else None,
                        len(setup.tag_positions))


def _block_size(n_placements: int) -> int:
    """Placements per kernel block: up to BLOCK, at least eight blocks per thread when possible."""
    from numba import get_num_threads

    return int(min(BLOCK, max(1, n_placements // (8 * get_num_threads()))))


def screen_placements(
    anchor_sets: np.ndarray,
    tag_positions: np.ndarray,
    device: DeviceModel,
    n_repeats: int,
    bias_mode: str = "per-pair",
    thresholds=None,
    *,
    per_tag: bool = False,
    prior_std: float | None = None,
    coplanar_tolerance: float = 1e-6,
    sphere_order: int = DEFAULT_SPHERE_ORDER,
    fraction_order: int = DEFAULT_FRACTION_ORDER,
    block: int = 8192,
    pair_effects=None,
    bounds=None,
) -> ScreenResult:
    """Predict the localization error of many anchor placements without simulating (module doc).

    Parameters
    ----------
    anchor_sets : (n_placements, n_anchors, 3) array [m]
        Anchor coordinates of each placement (a single (n_anchors, 3) set is accepted).
    tag_positions : (n_tags, 3) array [m]
    device : DeviceModel
        Accuracy A [m], σ per distance bin [m] (looked up with :meth:`DeviceModel.sigma_at`),
        affine bias (offset [m], scale [-]).
    n_repeats : int
        Repeated measurements R per anchor–tag pair, fused by averaging.
    bias_mode : {"per-pair", "per-measurement"}
        As in :func:`anchorplan.perturb_ranges`.
    thresholds : sequence of float [m], optional
        Error thresholds ε for the predicted F(ε).
    per_tag : bool
        Also return the (n_placements, n_tags) per-tag mean errors [m].
    prior_std : float [m], optional
        Prior standard deviation: δ = 1/prior_std² [1/m²] regularises J. Default: the diagonal
        of the tag points' bounding box (at least 1 m).
    coplanar_tolerance : float [m]
        Anchor sets thinner than this (smallest principal standard deviation) count as coplanar.
    sphere_order, fraction_order : int
        Orders of the Lebedev direction rules for the mean error and for F (3–131; larger is
        more exact and slower).
    block : int
        Placements per batch (bounds the memory of the pair terms of their distinct anchors).
    pair_effects : PairEffects, optional
        What the site adds to each pair (module doc of :mod:`anchorplan.placement._effects`),
        arrays (n_placements, n_tags, n_anchors) (or (n_tags, n_anchors) for a single set):
        path bias [m], added σ [m], usable (bool). Default: none (the empty room).
    bounds : (2, 3) array [m], optional
        The box a bounded solver keeps to (minimum, maximum corner): a coplanar set's mirror
        image outside it by more than the tag's predicted error is not penalised.

    Returns
    -------
    ScreenResult
    """
    setup = make_setup(tag_positions, device, n_repeats, bias_mode, thresholds, prior_std, coplanar_tolerance,
                       sphere_order, fraction_order, bounds)
    sets = np.asarray(anchor_sets, dtype=float)
    if sets.ndim == 2:
        sets = sets[None]
    if sets.ndim != 3 or sets.shape[2] != 3 or sets.shape[1] < 1:
        raise InputError("anchor_sets", None, f"must be an (n_placements, n_anchors, 3) array [m], got shape {sets.shape}")
    if not np.isfinite(sets).all():
        raise InputError("anchor_sets", None, "must be finite")
    if pair_effects is not None:
        return _screen_with_effects(sets, pair_effects, setup, device, int(n_repeats), bias_mode, per_tag, block)
    parts = []
    for start in range(0, max(len(sets), 1), block):
        chunk = sets[start:start + block]
        # Placements drawn from a candidate grid share few distinct anchors: compute each
        # anchor–tag pair term once per batch.
        unique, inverse = _unique_rows(chunk.reshape(-1, 3))
        pairs = pair_terms(unique, setup.tag_positions, device, int(n_repeats), bias_mode)
        parts.append(screen_indexed(pairs, inverse.reshape(chunk.shape[:2]), setup, per_tag))
    return _concatenate(parts)


def _screen_with_effects(sets: np.ndarray, pair_effects, setup: ScreenSetup, device: DeviceModel, n_repeats: int,
                        bias_mode: str, per_tag: bool, block: int) -> ScreenResult:
    """:func:`screen_placements` with per-pair effects: every placement's anchors are its own
    (the effects of one anchor place differ between placements only if its caller says so)."""
    n_p, n_k = sets.shape[:2]
    n_t = len(setup.tag_positions)
    arrays = {}
    for name in ("bias", "sigma", "usable"):
        value = np.asarray(getattr(pair_effects, name, None))
        if value.shape == (n_t, n_k) and n_p == 1:
            value = value[None]
        if value.shape != (n_p, n_t, n_k):
            raise InputError(f"pair_effects.{name}", None, f"must be an (n_placements, n_tags, n_anchors) = "
                             f"({n_p}, {n_t}, {n_k}) array, got {value.shape}")
        arrays[name] = value
    parts = []
    for start in range(0, n_p, block):
        chunk = sets[start:start + block]
        # (placements, tags, anchors) → (tags, placements · anchors): one column per anchor row.
        columns = PairEffects(*(arrays[name][start:start + block].transpose(1, 0, 2).reshape(n_t, -1)
                                for name in ("bias", "sigma", "usable")))
        effects = check_effects(columns, n_t, chunk.shape[0] * n_k)
        pairs = pair_terms(chunk.reshape(-1, 3), setup.tag_positions, device, n_repeats, bias_mode, effects)
        index = np.arange(chunk.shape[0] * n_k, dtype=np.int64).reshape(chunk.shape[:2])
        parts.append(screen_indexed(pairs, index, setup, per_tag))
    return _concatenate(parts)


def _unique_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distinct rows and the inverse index, like ``np.unique(axis=0)`` but many times faster.

    Rows are grouped by a fixed linear projection; the grouping is checked exactly, and the
    slow path taken if two distinct rows ever share a projection.
    """
    projection = rows @ np.array([0.7548776662466927, 0.5698402909980532, 0.3247179572447460])
    keys = np.unique(projection)
    inverse = np.searchsorted(keys, projection)
    unique = np.empty((len(keys), 3))
    unique[inverse] = rows
    if np.array_equal(unique[inverse], rows):
        return unique, inverse
    unique, inverse = np.unique(rows, axis=0, return_inverse=True)
    return unique, inverse.reshape(-1)


def _concatenate(parts: list[ScreenResult]) -> ScreenResult:
    if len(parts) == 1:
        return parts[0]
    first = parts[0]

    def join(name: str) -> np.ndarray:
        return np.concatenate([getattr(p, name) for p in parts])

    return ScreenResult(
        join("mean_error"), join("predicted_fraction"), first.thresholds, join("log_det"),
        join("ill_conditioned"), join("tag_on_anchor"), join("coplanar"), join("planarity"),
        first.prior_std, join("per_tag_mean_error") if first.per_tag_mean_error is not None else None,
        join("failed") if first.failed is not None else None, first.n_tag_points,
    )
