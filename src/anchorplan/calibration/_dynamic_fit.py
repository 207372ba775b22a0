"""Fitting the motion terms to range residuals of a moving tag: pure functions on arrays.

A residual is ``e = range − (d(t − L) + bias(d))``: the measured range minus the true distance
at the stamped time ``t`` less the latency ``L`` [s], less the static bias line. Its model is a
mixture of a Gaussian core and exponential tails anchored at the core's mean μ:

    f(e) = π_c · N(e; μ, σ²)
         + π_+ · Exp(e − μ; s_+)    (e > μ: late, long ranges — multipath)
         + π_− · Exp(μ − e; s_−)    (e < μ: short ranges — stale or corrupt records)

with Exp(x; s) = exp(−x/s)/s. Either tail can be switched off. The tails start at μ rather
than being convolved with the core (an ex-Gaussian): with s ≥ 3σ, which the fit enforces (a
narrower "tail" is the core's own shoulder), the two differ by less than the core's width.

Fitted by expectation–maximisation with weights (a block-bootstrap replicate is a weight
vector, so no array is copied per replicate); the latency by maximising the mixture's
log-likelihood over a grid of latencies (:func:`latency_profile`). The serial correlation of
the core residuals: ρ₁ over consecutive ranges of one anchor, τ = −Δt / ln ρ₁ (AR(1) at the
update interval Δt).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

TAIL_FLOOR = 3.0
"""Smallest tail scale in units of the core σ [-]."""
SIGMA_FLOOR = 1e-4
"""Smallest core σ [m] (ranges are quantised, e.g. 1.88 cm steps on a DW1000)."""
_LOG_2PI = float(np.log(2.0 * np.pi))
_START_SHARE = 0.01  # initial weight of each tail [-]


@dataclass(frozen=True)
class Mixture:
    """Parameters of the residual mixture.

    Attributes
    ----------
    mean, sigma : float
        Core mean μ and standard deviation σ [m].
    positive_probability, positive_scale : float
        Weight π_+ [-] and scale s_+ [m] of the tail of long ranges (0 and NaN when off).
    negative_probability, negative_scale : float
        Weight π_− [-] and scale s_− [m] of the tail of short ranges (0 and NaN when off).
    log_likelihood : float
        Σ wᵢ log f(eᵢ) [-].
    """

    mean: float
    sigma: float
    positive_probability: float
    positive_scale: float
    negative_probability: float
    negative_scale: float
    log_likelihood: float

    @property
    def outlier_probability(self) -> float:
        """π_+ + π_− [-]."""
        return self.positive_probability + self.negative_probability

    @classmethod
    def from_array(cls, values: np.ndarray) -> "Mixture":
        """From the (8,) EM output (μ, σ, π_c, π_+, s_+, π_−, s_−, log-likelihood)."""
        mu, sigma, _, pp, sp, pn, sn, ll = (float(v) for v in values)
        return cls(mu, sigma, pp, sp if pp > 0 else float("nan"), pn, sn if pn > 0 else float("nan"), ll)

    def as_array(self) -> np.ndarray:
        """The (7,) EM parameter vector (μ, σ, π_c, π_+, s_+, π_−, s_−): a start for further fits."""
        scale = lambda s: s if np.isfinite(s) else 10 * self.sigma  # noqa: E731
        return np.array([self.mean, self.sigma, 1.0 - self.outlier_probability, self.positive_probability,
                         scale(self.positive_scale), self.negative_probability, scale(self.negative_scale)])


@njit(cache=True)
def _log_components(e: float, p: np.ndarray) -> tuple[float, float, float]:
    mu, sigma, pc, pp, sp, pn, sn = p[0], p[1], p[2], p[3], p[4], p[5], p[6]
    z = (e - mu) / sigma
    core = np.log(pc) - np.log(sigma) - 0.5 * _LOG_2PI - 0.5 * z * z
    pos = -np.inf
    neg = -np.inf
    if pp > 0.0 and e > mu:
        pos = np.log(pp) - np.log(sp) - (e - mu) / sp
    if pn > 0.0 and e < mu:
        neg = np.log(pn) - np.log(sn) - (mu - e) / sn
    return core, pos, neg


@njit(cache=True)
def _em(e: np.ndarray, w: np.ndarray, start: np.ndarray, iterations: int, tolerance: float) -> np.ndarray:
    """EM from ``start``; returns (μ, σ, π_c, π_+, s_+, π_−, s_−, log-likelihood).

    One pass per iteration: the M-step's sums about the new μ follow from Σ r e and Σ r e²
    (a tail's distances use the new μ on the side of the old one, a generalised EM step).
    """
    p = start.copy()
    out = np.empty(8)
    previous = -np.inf
    total = 0.0
    for i in range(e.size):
        total += w[i]
    for it in range(iterations):
        wc = 0.0
        wce = 0.0
        wce2 = 0.0
        wp = 0.0
        wpe = 0.0
        wn = 0.0
        wne = 0.0
        ll = 0.0
        for i in range(e.size):
            if w[i] == 0.0:
                continue
            c, a, b = _log_components(e[i], p)
            top = max(c, max(a, b))
            ec, ea, eb = np.exp(c - top), np.exp(a - top), np.exp(b - top)
            norm = ec + ea + eb
            ll += w[i] * (top + np.log(norm))
            rc = w[i] * ec / norm
            rp = w[i] * ea / norm
            rn = w[i] * eb / norm
            wc += rc
            wce += rc * e[i]
            wce2 += rc * e[i] * e[i]
            wp += rp
            wpe += rp * e[i]
            wn += rn
            wne += rn * e[i]
        mu = wce / wc
        sigma = max(np.sqrt(max(wce2 / wc - mu * mu, 0.0)), SIGMA_FLOOR)
        p[0] = mu
        p[1] = sigma
        p[2] = wc / total
        if p[3] > 0.0:
            p[3] = max(wp / total, 1e-12)
            p[4] = max((wpe - mu * wp) / wp if wp > 0.0 else 0.0, TAIL_FLOOR * sigma)
        if p[5] > 0.0:
            p[5] = max(wn / total, 1e-12)
            p[6] = max((mu * wn - wne) / wn if wn > 0.0 else 0.0, TAIL_FLOOR * sigma)
        share = p[2] + p[3] + p[5]
        p[2] /= share
        p[3] /= share
        p[5] /= share
        if abs(ll - previous) <= tolerance * (1.0 + abs(ll)):
            break
        previous = ll
    out[:7] = p
    out[7] = _log_likelihood(e, w, p)
    return out


@njit(cache=True)
def _log_likelihood(e: np.ndarray, w: np.ndarray, p: np.ndarray) -> float:
    ll = 0.0
    for i in range(e.size):
        if w[i] == 0.0:
            continue
        c, a, b = _log_components(e[i], p)
        top = max(c, max(a, b))
        ll += w[i] * (top + np.log(np.exp(c - top) + np.exp(a - top) + np.exp(b - top)))
    return ll


@njit(cache=True)
def _profile(residuals: np.ndarray, w: np.ndarray, starts: np.ndarray, iterations: int, tolerance: float) -> np.ndarray:
    out = np.empty((residuals.shape[0], 8))
    for g in range(residuals.shape[0]):
        out[g] = _em(residuals[g], w, starts[g], iterations, tolerance)
    return out


def _weighted_median(e: np.ndarray, w: np.ndarray) -> float:
    order = np.argsort(e)
    cumulative = np.cumsum(w[order])
    return float(e[order][np.searchsorted(cumulative, 0.5 * cumulative[-1])])


def start_values(residual: np.ndarray, weights: np.ndarray | None = None, tails: str = "both") -> np.ndarray:
    """Robust starting point of the EM: median, 1.4826 × MAD, 1 % in each tail, s = 10 σ.

    ``tails``: ``"both"``, ``"positive"``, ``"negative"`` or ``"none"``.
    """
    e = np.asarray(residual, float)
    w = np.ones_like(e) if weights is None else np.asarray(weights, float)
    mu = _weighted_median(e, w)
    sigma = max(1.4826 * _weighted_median(np.abs(e - mu), w), 10 * SIGMA_FLOOR)
    pp = _START_SHARE if tails in ("both", "positive") else 0.0
    pn = _START_SHARE if tails in ("both", "negative") else 0.0
    return np.array([mu, sigma, 1.0 - pp - pn, pp, 10 * sigma, pn, 10 * sigma])


def fit_mixture(
    residual: np.ndarray,
    weights: np.ndarray | None = None,
    *,
    tails: str = "both",
    iterations: int = 500,
    tolerance: float = 1e-10,
) -> Mixture:
    """Maximum-likelihood mixture (core + exponential tails) of residuals, by EM.

    Parameters
    ----------
    residual : (n,) array [m]
    weights : (n,) array [-] or None
        Multiplicity of each residual (a bootstrap replicate); None: all 1.
    tails : {"both", "positive", "negative", "none"}
        Which tails the model has.

    Returns
    -------
    Mixture
    """
    if tails not in ("both", "positive", "negative", "none"):
        raise ValueError(f"tails must be both, positive, negative or none, not {tails!r}")
    e = np.ascontiguousarray(residual, dtype=np.float64)
    w = np.ones_like(e) if weights is None else np.ascontiguousarray(weights, dtype=np.float64)
    return Mixture.from_array(_em(e, w, start_values(e, w, tails), iterations, tolerance))


def latency_profile(
    residuals: np.ndarray,
    weights: np.ndarray | None = None,
    *,
    tails: str = "both",
    start: np.ndarray | None = None,
    iterations: int = 500,
    tolerance: float = 1e-10,
) -> np.ndarray:
    """Mixture fits of residuals at each latency of a grid.

    Parameters
    ----------
    residuals : (G, n) array [m]
        Residuals of the same ranges for G latencies.
    weights : (n,) array [-] or None
    start : (7,) array or None
        Common EM start (e.g. the full-data fit); None: robust start per latency.

    Returns
    -------
    (G, 8) array
        μ [m], σ [m], π_c, π_+ [-], s_+ [m], π_− [-], s_− [m], log-likelihood per latency.
    """
    e = np.ascontiguousarray(residuals, dtype=np.float64)
    w = np.ones(e.shape[1]) if weights is None else np.ascontiguousarray(weights, dtype=np.float64)
    if start is None:
        starts = np.array([start_values(row, w, tails) for row in e])
    else:
        starts = np.repeat(np.asarray(start, float)[None, :], e.shape[0], axis=0)
    return _profile(e, w, starts, iterations, tolerance)


def core_responsibility(residual: np.ndarray, mixture: Mixture) -> np.ndarray:
    """Posterior probability [-] that each residual belongs to the Gaussian core."""
    e = np.asarray(residual, float)
    d = e - mixture.mean
    logs = [np.log(max(1.0 - mixture.outlier_probability, 1e-300)) - np.log(mixture.sigma) - 0.5 * _LOG_2PI
            - 0.5 * (d / mixture.sigma) ** 2]
    with np.errstate(divide="ignore"):
        if mixture.positive_probability > 0:
            logs.append(np.where(d > 0, np.log(mixture.positive_probability) - np.log(mixture.positive_scale)
                                 - d / mixture.positive_scale, -np.inf))
        if mixture.negative_probability > 0:
            logs.append(np.where(d < 0, np.log(mixture.negative_probability) - np.log(mixture.negative_scale)
                                 + d / mixture.negative_scale, -np.inf))
    stacked = np.stack(logs)
    return np.exp(stacked[0] - np.logaddexp.reduce(stacked, axis=0))


def consecutive_pairs(time: np.ndarray, anchor: np.ndarray, max_gap: float) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (i, j) of consecutive ranges of the same anchor at most ``max_gap`` [s] apart.

    ``time`` [s] sorted (non-decreasing), ``anchor`` (n,) int. Returns two (m,) int arrays, i < j.
    """
    order = np.lexsort((np.arange(time.size), anchor))  # by anchor, time order kept within
    same = anchor[order][1:] == anchor[order][:-1]
    close = np.diff(time[order]) <= max_gap
    keep = same & close
    return order[:-1][keep], order[1:][keep]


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
    residual: np.ndarray, mean: float, first: np.ndarray, second: np.ndarray, weights: np.ndarray | None = None
) -> float:
    """Lag-1 autocorrelation ρ₁ [-] of residuals over pairs (first, second).

        ρ₁ = Σ w (e_i − μ)(e_j − μ) / Σ w ½((e_i − μ)² + (e_j − μ)²)

    (the symmetric denominator keeps |ρ₁| ≤ 1 for any weights).
    """
    w = np.ones(first.size) if weights is None else np.asarray(weights, float)
    a, b = residual[first] - mean, residual[second] - mean
    denominator = float(np.sum(w * 0.5 * (a * a + b * b)))
    return float(np.sum(w * a * b) / denominator) if denominator > 0 else float("nan")


def correlation_time(rho: float, interval: float) -> float:
    """τ = −Δt / ln ρ₁ [s]; 0 when ρ₁ ≤ 0 (no correlation at the update interval), inf at ρ₁ ≥ 1."""
    if not np.isfinite(rho):
        return float("nan")
    if rho <= 0.0:
        return 0.0
    if rho >= 1.0:
        return float("inf")
    return float(-interval / np.log(rho))


def pair_weights(starts_count: np.ndarray, first: np.ndarray, second: np.ndarray, block: int) -> np.ndarray:
    """Weight of each pair in a block replicate: the blocks covering both of its items.

    ``starts_count`` (n,) is how many drawn blocks start at each item; a block starting at s
    covers s … s + block − 1, so the pair (i, j), i < j, needs j − block + 1 ≤ s ≤ i.
    """
    cumulative = np.concatenate([[0.0], np.cumsum(starts_count)])
    low = np.maximum(second - block + 1, 0)
    high = first
    return np.where(high >= low, cumulative[high + 1] - cumulative[low], 0.0)


def block_starts(n: int, block: int, n_replicates: int, rng: np.random.Generator) -> np.ndarray:
    """Start counts per item of moving-block replicates: (n_replicates, n) float array.

    ⌈n / block⌉ blocks per replicate, starts uniform in [0, n − block]; see :func:`weights_from_starts`.
    """
    block = int(min(max(block, 1), n))
    k = -(-n // block)
    starts = rng.integers(0, n - block + 1, size=(n_replicates, k))
    counts = np.zeros((n_replicates, n))
    np.add.at(counts, (np.repeat(np.arange(n_replicates), k), starts.ravel()), 1.0)
    return counts


def weights_from_starts(starts_count: np.ndarray, block: int) -> np.ndarray:
    """Item weights (…, n) of block replicates: Σ of the start counts over the last ``block`` items."""
    cumulative = np.cumsum(starts_count, axis=-1)
    shifted = np.zeros_like(cumulative)
    shifted[..., block:] = cumulative[..., :-block]
    return cumulative - shifted
