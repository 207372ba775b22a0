"""The screen's inputs: the checked setup of the tag points, and the information of each pair.

:func:`make_setup` checks what does not depend on the placements; :func:`pair_terms` gives each
anchor–tag pair its information u uᵀ/v [1/m²] and bias information u β/v [1/m] with

    v = A²/3 + σ(d)²/R ('per-pair'),   v = (A²/3 + σ(d)²)/R ('per-measurement'),

σ² adding a site's path σ in quadrature (formulas in :mod:`anchorplan.placement._screen`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from anchorplan._errors import InputError
from anchorplan.models._device import DeviceModel
from anchorplan.placement._effects import PairEffects
from anchorplan.placement._kernel import PAIR_FIELDS
from anchorplan.placement._rules import DEFAULT_FRACTION_ORDER, DEFAULT_RADIAL_NODES, DEFAULT_SPHERE_ORDER
from anchorplan.ranging._perturb import BIAS_MODES

#: Range variance floor [m²]: a device with A = σ = 0 would give infinite information.
MIN_VARIANCE = 1e-12
#: A tag this close to an anchor [m] gets no direction from it.
ON_ANCHOR = 1e-9


@dataclass(frozen=True)
class ScreenSetup:
    """The checked screen inputs that do not depend on the placements (plain data)."""

    tag_positions: np.ndarray
    thresholds: np.ndarray
    prior_std: float
    has_bias: bool
    coplanar_tolerance: float
    sphere_order: int = DEFAULT_SPHERE_ORDER
    fraction_order: int = DEFAULT_FRACTION_ORDER
    radial_nodes: int = DEFAULT_RADIAL_NODES
    bounds: np.ndarray | None = None

    @property
    def delta(self) -> float:
        """Prior information δ = 1/prior_std² [1/m²]."""
        return 1.0 / self.prior_std**2


def range_variance(distance: np.ndarray, device: DeviceModel, n_repeats: int, bias_mode: str,
                   added_sigma: np.ndarray | None = None) -> np.ndarray:
    """Variance [m²] of the repeat-averaged range error at each ideal range ``distance`` [m].

    v = A²/3 + σ²/R ('per-pair') or (A²/3 + σ²)/R ('per-measurement'), floored at 1e-12 m²,
    with σ² = σ(d)² + s², s the ``added_sigma`` [m] of the path (same shape as ``distance``).
    """
    accuracy_var = device.accuracy**2 / 3.0
    sigma2 = device.sigma_at(distance) ** 2
    if added_sigma is not None:
        sigma2 = sigma2 + added_sigma**2
    if bias_mode == "per-pair":
        variance = accuracy_var + sigma2 / n_repeats
    else:
        variance = (accuracy_var + sigma2) / n_repeats
    return np.maximum(variance, MIN_VARIANCE)


@dataclass(frozen=True)
class PairTerms:
    """Information of every anchor–tag pair of a set of anchors, summed per placement.

    Attributes
    ----------
    positions : (n_anchors, 3) array [m]
    terms : (n_anchors, 9, n_tags) array
        u uᵀ/v (xx, yy, zz, xy, xz, yz) [1/m²] and u β/v (x, y, z) [1/m].
    on_anchor : (n_anchors,) int array
        Tag points closer than 1 nm to each anchor (they get no direction from it).
    usable : (n_anchors, n_tags) float array [-] or None
        1 where the pair gives a range, 0 where it is lost (then its terms are zero); None when
        every pair is usable and no effects were given (the screen's unmasked path).
    has_bias : bool
        Some usable pair carries a path bias (the biased formulas are needed even for a device
        without an affine bias).
    """

    positions: np.ndarray
    terms: np.ndarray
    on_anchor: np.ndarray
    usable: np.ndarray | None = None
    has_bias: bool = False


def pair_terms(anchor_positions: np.ndarray, tag_positions: np.ndarray, device: DeviceModel,
               n_repeats: int, bias_mode: str, effects: PairEffects | None = None) -> PairTerms:
    """The :class:`PairTerms` of ``anchor_positions`` (n_anchors, 3) [m] and ``tag_positions`` (n_tags, 3) [m].

    ``effects`` (checked by :func:`check_effects`, arrays (n_tags, n_anchors)) add their bias
    to β, their σ in quadrature to σ(d), and zero the terms of lost pairs.
    """
    anchors = np.ascontiguousarray(anchor_positions, dtype=float)
    diff = tag_positions[None, :, :] - anchors[:, None, :]
    distance = np.sqrt(np.einsum("atd,atd->at", diff, diff))
    on_anchor = distance < ON_ANCHOR
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.where(on_anchor[..., None], 0.0, diff / distance[..., None])
    beta = device.bias_offset + device.bias_scale * distance
    usable = None
    if effects is None:
        weight = 1.0 / range_variance(distance, device, n_repeats, bias_mode)
    else:
        weight = 1.0 / range_variance(distance, device, n_repeats, bias_mode, effects.sigma.T)
        weight = np.where(effects.usable.T, weight, 0.0)
        beta = beta + effects.bias.T
        usable = np.ascontiguousarray(effects.usable.T, dtype=float)
    ux, uy, uz = unit[..., 0], unit[..., 1], unit[..., 2]
    terms = np.stack([
        weight * ux * ux, weight * uy * uy, weight * uz * uz,
        weight * ux * uy, weight * ux * uz, weight * uy * uz,
        weight * beta * ux, weight * beta * uy, weight * beta * uz,
    ], axis=1)
    assert terms.shape[1] == PAIR_FIELDS
    has_bias = effects is not None and bool((effects.bias != 0.0).any())
    return PairTerms(anchors, np.ascontiguousarray(terms), on_anchor.sum(axis=1).astype(np.int64), usable, has_bias)


def make_setup(tag_positions: np.ndarray, device: DeviceModel, n_repeats: int, bias_mode: str,
               thresholds, prior_std: float | None = None, coplanar_tolerance: float = 1e-6,
               sphere_order: int = DEFAULT_SPHERE_ORDER, fraction_order: int = DEFAULT_FRACTION_ORDER,
               bounds=None) -> ScreenSetup:
    """Check the screen inputs that do not depend on the placements (raises :class:`InputError`)."""
    tags = np.ascontiguousarray(tag_positions, dtype=float)
    if tags.ndim != 2 or tags.shape[1] != 3 or len(tags) == 0:
        raise InputError("tag_positions", None, f"must be a non-empty (n_tags, 3) array [m], got shape {tags.shape}")
    if not np.isfinite(tags).all():
        raise InputError("tag_positions", None, "must be finite")
    if int(n_repeats) != n_repeats or n_repeats < 1:
        raise InputError("n_repeats", n_repeats, "must be a whole number ≥ 1")
    if bias_mode not in BIAS_MODES:
        raise InputError("bias_mode", bias_mode, f"must be one of {', '.join(BIAS_MODES)}")
    levels = np.ascontiguousarray(np.atleast_1d(np.asarray(() if thresholds is None else thresholds, float)))
    if levels.ndim != 1 or not (np.isfinite(levels) & (levels > 0)).all():
        raise InputError("thresholds", thresholds, "must be positive distances [m]")
    if prior_std is None:
        prior_std = max(float(np.linalg.norm(tags.max(axis=0) - tags.min(axis=0))), 1.0)
    elif not prior_std > 0:
        raise InputError("prior_std", prior_std, "must be a positive distance [m]")
    if not coplanar_tolerance >= 0:
        raise InputError("coplanar_tolerance", coplanar_tolerance, "must be ≥ 0 m")
    has_bias = device.bias_offset != 0.0 or device.bias_scale != 0.0
    if bounds is not None:
        bounds = np.array(bounds, dtype=float)
        if bounds.shape != (2, 3) or not np.isfinite(bounds).all() or (bounds[0] > bounds[1]).any():
            raise InputError("bounds", None, "must be a finite (2, 3) array [m]: minimum corner, maximum corner")
        bounds.setflags(write=False)
    levels.setflags(write=False)
    tags.setflags(write=False)
    return ScreenSetup(tags, levels, float(prior_std), has_bias, float(coplanar_tolerance), int(sphere_order),
                       int(fraction_order), bounds=bounds)
