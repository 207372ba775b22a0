"""Shape of a dynamic run's outliers: how long one anchor's bursts of outliers last.

Real ranges do not go wrong one at a time: on the DW1000 runs a short-range outlier (a stale
or corrupt record, 3–8 m short) is followed by another of the same anchor about twice in
three cases. The simulator models that as a two-state Markov chain per anchor
(:class:`~anchorplan.models.MotionTerms`, ``outlier_burst_length`` b): on → on with
probability 1 − 1/b, so bursts are geometric with mean b ranges.

Estimate. A range of anchor k is *seen* as an outlier of a tail when its residual about the
anchor's core mean is beyond T = FAR_TAIL · σ on that side (the ranges the tail's
probability and scale are fitted from, ``_dynamic._far_tails``). Over the pairs (i, j) of
consecutive ranges of one anchor (``consecutive_pairs``: at most 1.5 update intervals apart)
whose first range is seen,

    P̂_seen = Σ w_ij [j seen] / Σ w_ij,

w the pairs' bootstrap weights (1 for the full data). An outlier is seen only when its
excess exceeds T; with exponential excesses of scale s that is δ = e^(−T/s) of them,
independently of the burst, so P̂_seen = (1 − 1/b) δ and

    b̂ = 1 / (1 − min(P̂_seen / δ, 1 − ε)).

Independent outliers (b = 1) give P̂_seen ≈ p δ ≈ 0 and b̂ ≈ 1.
"""

from __future__ import annotations

import numpy as np

MAX_BURST_LENGTH = 1.0e3
"""b̂ [ranges] when every seen outlier is followed by another (P̂ ≥ 1 − 1/MAX_BURST_LENGTH)."""


def burst_length(
    seen: np.ndarray, first: np.ndarray, second: np.ndarray, detected: float, weights: np.ndarray | None = None
) -> float:
    """Mean burst length b̂ [ranges] of one tail's outliers (module docstring).

    Parameters
    ----------
    seen : (n,) bool array
        Ranges seen as outliers of the tail.
    first, second : (m,) int arrays
        Consecutive ranges of one anchor (i, j).
    detected : float
        δ [-], the share of the tail's outliers that are seen (e^(−T/s)).
    weights : (m,) array, optional
        Pair weights (bootstrap); default 1.

    Returns
    -------
    float
        b̂ ≥ 1; NaN when no pair starts at a seen outlier.
    """
    w = np.ones(first.size) if weights is None else np.asarray(weights, float)
    starts = seen[first]
    total = float(np.sum(w[starts]))
    if total <= 0.0 or not detected > 0.0:
        return float("nan")
    stay = float(np.sum(w[starts & seen[second]])) / total / detected
    return float(1.0 / (1.0 - min(stay, 1.0 - 1.0 / MAX_BURST_LENGTH)))


def tail_burst_lengths(
    c: np.ndarray, threshold: float, tails: dict[str, float], first: np.ndarray, second: np.ndarray,
    weights: np.ndarray | None = None,
) -> dict[str, float]:
    """b̂ [ranges] of the long (``positive``) and short (``negative``) tails.

    Parameters
    ----------
    c : (n,) array [m]
        Residuals about their anchor's core mean.
    threshold : float [m]
        T: ranges beyond ±T are seen as outliers.
    tails : dict
        ``{side}_probability`` [-] and ``{side}_scale`` [m] of each tail (``_far_tails``): the
        scale gives δ = e^(−T/s).
    first, second : (m,) int arrays
        Consecutive ranges of one anchor.
    weights : (m,) array, optional
        Pair weights.
    """
    out = {}
    for side, seen in (("positive", c > threshold), ("negative", c < -threshold)):
        scale = tails.get(f"{side}_scale", float("nan"))
        detected = float(np.exp(-threshold / scale)) if np.isfinite(scale) and scale > 0 else float("nan")
        out[f"{side}_burst_length"] = burst_length(seen, first, second, detected, weights)
    return out
