"""Serial correlation of a moving tag's range errors: consecutive ranges of one anchor, the
update interval Δt, the lag-1 autocorrelation ρ₁ and the correlation time τ = −Δt / ln ρ₁
(AR(1) at the update interval)."""

from __future__ import annotations

import numpy as np


def consecutive_pairs(time: np.ndarray, anchor: np.ndarray, max_gap: float) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (i, j) of consecutive ranges of the same anchor at most ``max_gap`` [s] apart.

    ``time`` [s] sorted (non-decreasing), ``anchor`` (n,) int. Returns two (m,) int arrays, i < j.
    """
    order = np.lexsort((np.arange(time.size), anchor))  # by anchor, time order kept within
    same = anchor[order][1:] == anchor[order][:-1]
    close = np.diff(time[order]) <= max_gap
    keep = same & close
    return order[:-1][keep], order[1:][keep]


def chained_pairs(first: np.ndarray, second: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (i, k) two steps apart: (i, j) and (j, k) both among the pairs (first, second).

    ``first``, ``second``: (m,) int pairs of :func:`consecutive_pairs` over ``n`` items. Returns
    two int arrays, i < k: the lag-2 pairs of the same anchor (a gap breaks the chain).
    """
    following = np.full(n, -1, dtype=np.int64)
    following[first] = second
    chained = following[second] >= 0
    return first[chained], following[second[chained]]


def update_interval(time: np.ndarray, anchor: np.ndarray) -> float:
    """Median time [s] between consecutive ranges of one anchor: the update interval Δt."""
    order = np.lexsort((np.arange(time.size), anchor))
    same = anchor[order][1:] == anchor[order][:-1]
    gaps = np.diff(time[order])[same]
    gaps = gaps[gaps > 0]
    if gaps.size == 0:
        raise ValueError("no anchor has two ranges at different times: the update interval is unknown")
    return float(np.median(gaps))


def lag1_correlation(
    residual: np.ndarray,
    mean: np.ndarray | float,
    first: np.ndarray,
    second: np.ndarray,
    weights: np.ndarray | None = None,
    variance: float | None = None,
) -> float:
    """Lag-1 autocorrelation ρ₁ [-] of residuals over pairs (first, second).

        ρ₁ = Σ w (e_i − μ_i)(e_j − μ_j) / (V Σ w)

    ``mean``: μ [m], one value or one per residual (its anchor's core mean). ``variance`` V
    [m²]: the core's σ² when given — an outlier that hides in the core adds variance but no
    covariance (its excess is independent of its neighbours), so the sample variance would
    bias ρ₁ low by the outliers' share of it; None: the sample variance of the pairs,
    Σ w ½((e_i − μ_i)² + (e_j − μ_j)²) / Σ w.
    """
    w = np.ones(first.size) if weights is None else np.asarray(weights, float)
    centred = residual - mean
    a, b = centred[first], centred[second]
    total = float(np.sum(w))
    if variance is None:
        variance = float(np.sum(w * 0.5 * (a * a + b * b))) / total if total > 0 else 0.0
    return float(np.sum(w * a * b) / (variance * total)) if total > 0 and variance > 0 else float("nan")


def correlation_time(rho: float, interval: float) -> float:
    """τ = −Δt / ln ρ₁ [s]; 0 when ρ₁ ≤ 0 (no correlation at the update interval), inf at ρ₁ ≥ 1."""
    if not np.isfinite(rho):
        return float("nan")
    if rho <= 0.0:
        return 0.0
    if rho >= 1.0:
        return float("inf")
    return float(-interval / np.log(rho))


def mean_variance_share(n: np.ndarray | int, rho: float) -> np.ndarray:
    """Var(x̄) / σ² [-] of the mean of n consecutive steps of an AR(1) process with coefficient ρ:

        Var(x̄) / σ² = (1/n²) Σ_ij ρ^|i−j| = [(1 + ρ)/(1 − ρ) − 2ρ (1 − ρⁿ) / (n (1 − ρ)²)] / n

    (1/n for ρ = 0). The variance about a fitted mean is short by this share of σ²: with
    n = 1200 ranges of an anchor and ρ = 0.9 by 1.6 %. ρ is taken in [0, 0.999].
    """
    n = np.maximum(np.asarray(n, float), 1.0)
    r = float(min(max(rho, 0.0), 0.999)) if np.isfinite(rho) else 0.0
    return ((1 + r) / (1 - r) - 2 * r * (1 - r**n) / (n * (1 - r) ** 2)) / n
