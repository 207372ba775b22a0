"""The core residuals of a moving tag split into a part common to an epoch's anchors and an
independent part, with the independent part's lag-1 autocorrelation and its σ by distance."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from anchorplan.calibration._dynamic_mixture import Mixture, core_responsibility
from anchorplan.calibration._dynamic_runs import RunRanges
from anchorplan.calibration._dynamic_serial import lag1_correlation
from anchorplan.models._device import DeviceModel


@dataclass(frozen=True)
class CoreSplit:
    """Core residuals split into a part common to an epoch's anchors and an independent part."""

    c: np.ndarray  # residual about its anchor's core mean [m]
    r: np.ndarray  # posterior core probability [-]
    epoch_sum: np.ndarray  # Σ r c per epoch [m]
    epoch_weight: np.ndarray  # Σ r per epoch [-]
    common: float  # σ_cm² [m²]
    independent: float  # σ_ind² [m²]


def split_core(e: np.ndarray, anchor: np.ndarray, epoch: np.ndarray, mixture: Mixture, weights: np.ndarray | None) -> CoreSplit:
    """σ_cm² and σ_ind² of the core, from cross-products within epochs.

    With c_i = e_i − μ_(anchor i) and r_i the posterior core probability, the covariance of
    two different anchors' c in one epoch is the common part's variance,

        σ_cm² = Σ_i r_i c_i (S_e − r_i c_i) / Σ_i r_i (R_e − r_i),   S_e = Σ_(epoch) r c, R_e = Σ r,

    and σ_ind² = σ² − σ_cm² (σ the mixture's core σ). A part shared by every anchor of the
    epoch — an error of the truth (RTK, lever arm, tag height), which with a compact anchor
    cluster and a far tag projects nearly equally onto all ranges — moves the position little,
    unlike independent range errors, which the geometry amplifies. Cross-products are not
    inflated by an outlier hiding in the core (its excess is independent of the other anchors).
    """
    w = np.ones(e.size) if weights is None else weights
    r = core_responsibility(e, mixture, anchor)
    c = e - np.asarray(mixture.group_means)[anchor]
    n_epochs = int(epoch.max()) + 1 if epoch.size else 0
    epoch_sum = np.bincount(epoch, r * c, n_epochs)
    epoch_weight = np.bincount(epoch, r, n_epochs)
    # Each range i against the other core ranges of its epoch, weighted by i's bootstrap weight.
    cross = float(np.sum(w * r * c * (epoch_sum[epoch] - r * c)))
    pairs = float(np.sum(w * r * (epoch_weight[epoch] - r)))
    common = max(cross / pairs, 0.0) if pairs > 0 else 0.0
    common = min(common, mixture.sigma**2)
    return CoreSplit(c, r, epoch_sum, epoch_weight, common, mixture.sigma**2 - common)


def independent_rho(split: CoreSplit, epoch: np.ndarray, first: np.ndarray, second: np.ndarray, weights: np.ndarray | None = None) -> float:
    """ρ₁ of the independent part over consecutive pairs (i, j) of an anchor.

        ρ₁ = (A₁ − B₁) / σ_ind²,   A₁ = ⟨c_i c_j⟩,   B₁ = ⟨c_i c_k⟩ over the other anchors k of j's epoch

    A₁ holds both parts' lag-1 covariance, B₁ the common part's alone. Pairs weighted
    r_i r_j (× the pair's bootstrap weight). The denominator is the model variance, not the
    sample variance of the pairs (see ``_dynamic_serial.lag1_correlation``).
    """
    c, r = split.c, split.r
    w = r[first] * r[second] * (1.0 if weights is None else weights)
    if not np.any(w > 0) or split.independent <= 0:
        return float("nan")
    a1 = lag1_correlation(c, 0.0, first, second, w, 1.0)
    others = split.epoch_sum[epoch[second]] - r[second] * c[second]
    other_weight = split.epoch_weight[epoch[second]] - r[second]
    pair_w = r[first] * (1.0 if weights is None else weights)
    denominator = float(np.sum(pair_w * other_weight))
    b1 = float(np.sum(pair_w * c[first] * others) / denominator) if denominator > 0 else 0.0
    return (a1 - b1) / split.independent


MIN_BIN_RANGES = 200
"""Fewest usable ranges for a distance bin's own independent σ [-]; fewer: the overall value."""


def independent_bins(data: RunRanges, device: DeviceModel, latency: float, e: np.ndarray, epoch: np.ndarray,
                      mixture: Mixture) -> tuple[tuple[float, float, int, float], ...]:
    """σ_ind [m] per distance bin of the device (the last bin takes the ranges beyond it):
    the bin's core σ² less its own common part, both as in :func:`split_core`."""
    split = split_core(e, data.anchor, epoch, mixture, None)
    distance = data.distances(latency)[0]
    edges = device.sigma_bin_edges
    index = np.clip(np.searchsorted(edges, distance, side="right") - 1, 0, len(edges) - 2)
    counts, values = [], []
    for b in range(len(edges) - 1):
        use = index == b
        r, c = split.r[use], split.c[use]
        weight = float(np.sum(r))
        counts.append(int(use.sum()))
        # The bin's core σ² (soft weights, as the EM's σ) less its own common part: the
        # cross-products of its ranges with the other anchors of their epochs.
        others = split.epoch_sum[epoch[use]] - r * c
        partners = float(np.sum(r * (split.epoch_weight[epoch[use]] - r)))
        common = max(float(np.sum(r * c * others)) / partners, 0.0) if partners > 0 else split.common
        values.append(float(np.sqrt(max(np.sum(r * c * c) / weight - common, 0.0))) if weight > 0 else float("nan"))
    # A bin with too few ranges borrows from the nearest bin with enough (the scatter changes
    # with distance: the run's overall value would misstate the far bins, which the geometry
    # multiplies most); none with enough: the overall value.
    good = [b for b, n in enumerate(counts) if n >= MIN_BIN_RANGES]
    out = []
    for b in range(len(edges) - 1):
        if b in good:
            value = values[b]
        elif good:
            value = values[min(good, key=lambda g: (abs(g - b), g))]
        else:
            value = float(np.sqrt(split.independent))
        out.append((float(edges[b]), float(edges[b + 1]), counts[b], value))
    return tuple(out)


def anchor_spread(mixture: Mixture, anchor: np.ndarray, weights: np.ndarray | None = None) -> float:
    """Standard deviation [m] of the anchors' core means (those with ranges), ddof 1."""
    present = np.bincount(anchor, weights=weights, minlength=len(mixture.group_means)) > 0
    means = np.asarray(mixture.group_means)[present]
    return float(np.std(means, ddof=1)) if means.size > 1 else float("nan")
