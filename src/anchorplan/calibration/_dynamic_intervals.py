"""Confidence intervals of the motion terms from their block-bootstrap replicates.

Each interval is a normal interval about the estimate, on the scale on which the estimator is
close to normal, with the bootstrap's standard deviation and a t quantile for the few blocks a
run holds:

    g(θ̂) ± t_(k−1) √(k / (k − 1)) · sd(g(θ*)),   θ = g⁻¹ of both ends,

sd(·) = (q_84.13 − q_15.87) / 2 of the replicates, the standard deviation for a normal
distribution and not moved by a few wild replicates (a 60-s window with a dozen outliers beyond
the far-tail threshold has replicates whose tail probability comes out 10 × the estimate);

θ* the replicates, k = n / block the blocks of the run; g the identity for latency, means and
σ's, the variance-stabilising transforms for the outlier terms — g = √ for the probabilities
(a count's variance grows as its mean), g = ln for the scales (an exponential mean's sd is
the mean) and the Weibull shapes — and the correlation time from the interval of ρ (τ = −Δt / ln ρ
is monotone in ρ and far from normal: a ρ of 0.9 ± 0.01 is τ = 1 s +0.10 / −0.09, ρ → 1 is
τ → ∞).

Why not the percentile interval of the replicates: on synthetic runs drawn by the simulator
(``benchmarks/dynamic_fit_recovery.py``) the replicates of σ in motion and ρ lay 0.4 of their
standard deviation below the estimate on average while the estimates themselves were within
0.2 sd of the truth; the percentile interval inherits that shift (covered 85–88 %), the
basic interval (reflected about θ̂) turns it into the opposite error (78 %). Their spread,
not their centre, is what the replicates measure well.

Why the t factor: the replicates' spread estimates the estimator's from only k
independent-ish blocks, like a standard deviation from k values with k − 1 degrees of
freedom (1.17 × the normal quantile for k = 12, → 1 for long runs).
"""

from __future__ import annotations

import numpy as np
from scipy import stats

from anchorplan.calibration._dynamic_serial import correlation_time

SIGNED = frozenset({"latency", "mean"})
"""Terms that may be negative; the others' intervals stop at 0."""
SQRT_SCALE = frozenset({"positive_probability", "negative_probability", "positive_probability_complete",
                        "negative_probability_complete", "positive_probability_incomplete", "negative_probability_incomplete"})
"""Terms whose interval is normal in √θ."""
LOG_SCALE = frozenset({"positive_scale", "negative_scale", "positive_shape", "negative_shape"})
"""Terms whose interval is normal in ln θ."""


def t_factor(confidence: float, n_blocks: int) -> float:
    """t_(k−1) √(k / (k − 1)) [-] at two-sided ``confidence`` for k = ``n_blocks`` (≥ 2) blocks."""
    k = max(int(n_blocks), 2)
    return float(stats.t.ppf(0.5 + 0.5 * confidence, k - 1) * np.sqrt(k / (k - 1)))


def robust_sd(values: np.ndarray) -> float:
    """Half the distance between the 15.87 and 84.13 % quantiles [unit of ``values``]: σ for a normal sample."""
    low, high = np.quantile(values, [stats.norm.cdf(-1.0), stats.norm.cdf(1.0)])
    return 0.5 * float(high - low)


def normal_interval(value: float, replicates: np.ndarray, confidence: float, n_blocks: int, scale: str
                    ) -> tuple[float, float]:
    """Interval (low, high) of one term (module docstring); NaN without a finite replicate.

    ``scale``: ``"signed"`` (identity), ``"positive"`` (identity, low end ≥ 0), ``"sqrt"``
    (normal in √θ, low end ≥ 0; identity when θ̂ or a replicate is < 0) or ``"log"`` (normal
    in ln θ; identity with the low end ≥ 0 when θ̂ or a replicate is ≤ 0).
    """
    known = replicates[np.isfinite(replicates)]
    if known.size < 2 or not np.isfinite(value):
        return float("nan"), float("nan")
    half = t_factor(confidence, n_blocks)
    if scale == "log" and value > 0 and np.all(known > 0):
        spread = half * robust_sd(np.log(known))
        return float(value * np.exp(-spread)), float(value * np.exp(spread))
    if scale == "sqrt" and value >= 0 and np.all(known >= 0):
        spread = half * robust_sd(np.sqrt(known))
        root = float(np.sqrt(value))
        return max(root - spread, 0.0) ** 2, (root + spread) ** 2
    spread = half * robust_sd(known)
    low, high = value - spread, value + spread
    return (float(low) if scale == "signed" else max(float(low), 0.0)), float(high)


def motion_intervals(values: dict[str, float], replicates: dict[str, np.ndarray], confidence: float, n_blocks: int,
                     interval: float) -> dict[str, tuple[float, float]]:
    """Intervals of every term of a motion fit; ``interval``: the update interval Δt [s] of τ.

    ``correlation_time`` takes the ends of ``rho``'s interval through τ = −Δt / ln ρ (0 at
    ρ ≤ 0, ∞ at ρ ≥ 1).
    """
    out = {}
    for name, value in values.items():
        if name == "correlation_time":
            continue
        scale = ("signed" if name in SIGNED else "sqrt" if name in SQRT_SCALE else "log" if name in LOG_SCALE
                 else "positive")
        out[name] = normal_interval(value, replicates[name], confidence, n_blocks, scale)
    if "correlation_time" in values:
        low, high = out["rho"]
        out["correlation_time"] = (correlation_time(low, interval), correlation_time(high, interval))
    return out
