"""The core residuals of a moving tag split into a part common to an epoch's anchors and an
independent part, with the independent part's AR(1) coefficient and its σ by distance."""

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
    common: float  # σ_cm² [m²], the moment estimate: negative when the noise says so


def split_core(e: np.ndarray, anchor: np.ndarray, epoch: np.ndarray, mixture: Mixture, weights: np.ndarray | None) -> CoreSplit:
    """σ_cm² of the core, from cross-products within epochs (σ_ind²: :func:`independent_variance`).

    With c_i = e_i − μ_(anchor i) and r_i the posterior core probability, the covariance of
    two different anchors' c in one epoch is the common part's variance,

        σ_cm² = Σ_i r_i c_i (S_e − r_i c_i) / Σ_i r_i (R_e − r_i),   S_e = Σ_(epoch) r c, R_e = Σ r,

    and σ_ind² = σ² − σ_cm² (σ the mixture's core σ). A part shared by every anchor of the
    epoch — an error of the truth (RTK, lever arm, tag height), which with a compact anchor
    cluster and a far tag projects nearly equally onto all ranges — moves the position little,
    unlike independent range errors, which the geometry amplifies. Cross-products are not
    inflated by an outlier hiding in the core (its excess is independent of the other anchors).

    σ_cm² is the moment estimate itself, not clipped at 0 (only at σ²): with no common part
    it is negative half the time, and clipping it would bias σ_ind² low and make σ_ind and ρ₁
    kinks of the data at exactly that point — where the block bootstrap's spread then no
    longer follows the estimator's (on synthetic runs without a common part, ρ₁'s bootstrap
    sd was half as large in the runs whose σ_cm² came out positive, and the intervals of τ
    covered in 85 %). ``sigma_common`` reports √max(σ_cm², 0).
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
    common = min(cross / pairs, mixture.sigma**2) if pairs > 0 else 0.0
    return CoreSplit(c, r, epoch_sum, epoch_weight, common)


def independent_variance(sigma2: float, common: float, centring: float = 0.0) -> float:
    """σ_ind² = σ² / (1 − f) − σ_cm² [m²]: ``sigma2`` σ² [m²] the core variance about the
    anchors' fitted means, short by the share f = ``centring`` [-] that the means take
    (:func:`~._dynamic_serial.mean_variance_share`); ``common`` σ_cm² [m²]."""
    return sigma2 / (1.0 - centring) - common


def independent_covariance(split: CoreSplit, epoch: np.ndarray, first: np.ndarray, second: np.ndarray,
                           weights: np.ndarray | None = None) -> float:
    """Autocovariance [m²] of the independent part over pairs (i, j) of an anchor (one lag).

        γ = A − B,   A = ⟨c_i c_j⟩,   B = ⟨c_i c_k⟩ over the other anchors k of j's epoch

    A holds both parts' covariance at the pairs' lag, B the common part's alone. A pairs
    weighted r_i r_j, B r_i r_k (× the pair's bootstrap weight); NaN without a weighted pair.
    """
    c, r = split.c, split.r
    w = r[first] * r[second] * (1.0 if weights is None else weights)
    if not np.any(w > 0):
        return float("nan")
    a = lag1_correlation(c, 0.0, first, second, w, 1.0)
    others = split.epoch_sum[epoch[second]] - r[second] * c[second]
    other_weight = split.epoch_weight[epoch[second]] - r[second]
    pair_w = r[first] * (1.0 if weights is None else weights)
    denominator = float(np.sum(pair_w * other_weight))
    b = float(np.sum(pair_w * c[first] * others) / denominator) if denominator > 0 else 0.0
    return a - b


def independent_rho(split: CoreSplit, epoch: np.ndarray, lag1: tuple[np.ndarray, np.ndarray],
                    lag2: tuple[np.ndarray, np.ndarray], weights: tuple[np.ndarray, np.ndarray] | None = None) -> float:
    """AR(1) coefficient ρ [-] of the independent part per update interval: ρ = γ₂ / γ₁.

    γ₁, γ₂ the autocovariances at one and two update intervals (:func:`independent_covariance`;
    ``lag1``, ``lag2`` their pairs, ``weights`` the pairs' bootstrap weights). For an AR(1)
    process γ_k = σ² ρ^k, and white additions — outliers with an excess small enough to pass
    for core ranges, a Gaussian core's shoulders down-weighted by the tail — add to the
    variance but to no γ_k (k ≥ 1): γ₁ / σ² is biased low by them (ρ 0.889 for 0.905 on the
    synthetic runs of ``benchmarks/dynamic_fit_recovery.py``, τ 15 % short), γ₂ / γ₁ is not.
    On data with such a white part the simulator's single AR(1) with this ρ over-states the
    lag-1 correlation but keeps the long-run variance, which sets how errors average along a
    path (the white part adds σ_w² to it, the AR part σ_AR² (1 + ρ)/(1 − ρ)): on the DW1000 LOS
    runs γ₁/σ² = 0.86, γ₂/γ₁ = 0.90, and the AR(1) matching their long-run variance has about 0.895.
    0 when γ₁ ≤ 0 (no correlation at the update interval).
    """
    w1, w2 = (None, None) if weights is None else weights
    g1 = independent_covariance(split, epoch, *lag1, w1)
    g2 = independent_covariance(split, epoch, *lag2, w2)
    if not (np.isfinite(g1) and np.isfinite(g2)):
        return float("nan")
    return float(g2 / g1) if g1 > 0 else 0.0


MIN_BIN_RANGES = 200
"""Fewest usable ranges for a distance bin's own independent σ [-]; fewer: the overall value."""


def independent_bins(data: RunRanges, device: DeviceModel, latency: float, e: np.ndarray, epoch: np.ndarray,
                      mixture: Mixture, centring: float = 0.0) -> tuple[tuple[float, float, int, float], ...]:
    """σ_ind [m] per distance bin of the device (the last bin takes the ranges beyond it):
    the bin's core σ² / (1 − ``centring``) less its own common part, both as in
    :func:`split_core`; ``centring`` [-] the share of σ² lost to the fitted anchor means
    (:func:`~._dynamic_serial.mean_variance_share`)."""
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
        common = float(np.sum(r * c * others)) / partners if partners > 0 else split.common
        values.append(float(np.sqrt(max(independent_variance(np.sum(r * c * c) / weight, common, centring), 0.0)))
                      if weight > 0 else float("nan"))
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
            value = float(np.sqrt(max(independent_variance(mixture.sigma**2, split.common, centring), 0.0)))
        out.append((float(edges[b]), float(edges[b + 1]), counts[b], value))
    return tuple(out)


def anchor_spread(mixture: Mixture, anchor: np.ndarray, weights: np.ndarray | None = None,
                  anchor_run: np.ndarray | None = None) -> float:
    """Standard deviation [m] of the anchors' core means (those with ranges) about their run's mean.

    With runs fitted together (``anchor_run`` (K,) the run of each anchor group) the pooled
    within-run value, s² = Σ_runs Σ_k (μ_k − μ̄_run)² / Σ_runs (n_run − 1): an offset shared by all
    anchors of a run (DW1000 LOS: run means −5.8 … +3.6 cm, anchors within a run 0.7–3.0 cm) is
    common-mode, which moves a position little, while the per-pair accuracy term it would
    otherwise enter is independent per anchor and multiplied by the geometry. One run: ddof 1.
    """
    present = np.bincount(anchor, weights=weights, minlength=len(mixture.group_means)) > 0
    means = np.asarray(mixture.group_means)
    runs = np.zeros(means.size, dtype=np.int64) if anchor_run is None else np.asarray(anchor_run, dtype=np.int64)
    runs, means = runs[present], means[present]
    n_runs = int(runs.max()) + 1 if runs.size else 0
    counts = np.bincount(runs, minlength=n_runs)
    centre = np.bincount(runs, means, minlength=n_runs) / np.maximum(counts, 1)
    dof = int(np.sum(np.maximum(counts - 1, 0)))
    return float(np.sqrt(np.sum((means - centre[runs]) ** 2) / dof)) if dof > 0 else float("nan")
