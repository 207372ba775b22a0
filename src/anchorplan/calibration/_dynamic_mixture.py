"""The residual mixture of a moving tag's ranges, fitted by weighted EM: pure functions on arrays.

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
log-likelihood over a grid of latencies (:func:`latency_profile`).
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
    group_means : tuple of float
        Core mean μ_g of each group (anchor) [m]; ``mean`` is their core-weighted average.
    """

    mean: float
    sigma: float
    positive_probability: float
    positive_scale: float
    negative_probability: float
    negative_scale: float
    log_likelihood: float
    group_means: tuple[float, ...] = ()

    @property
    def outlier_probability(self) -> float:
        """π_+ + π_− [-]."""
        return self.positive_probability + self.negative_probability

    @classmethod
    def from_array(cls, values: np.ndarray) -> "Mixture":
        """From the (8 + K,) EM output (μ̄, σ, π_c, π_+, s_+, π_−, s_−, log-likelihood, μ_g …)."""
        mu, sigma, _, pp, sp, pn, sn, ll = (float(v) for v in values[:8])
        return cls(mu, sigma, pp, sp if pp > 0 else float("nan"), pn, sn if pn > 0 else float("nan"), ll,
                   tuple(float(v) for v in values[8:]))

    def as_array(self) -> np.ndarray:
        """The (7 + K,) EM parameter vector (μ̄, σ, π_c, π_+, s_+, π_−, s_−, μ_g …): a start for further fits."""
        scale = lambda s: s if np.isfinite(s) else 10 * self.sigma  # noqa: E731
        return np.array([self.mean, self.sigma, 1.0 - self.outlier_probability, self.positive_probability,
                         scale(self.positive_scale), self.negative_probability, scale(self.negative_scale),
                         *(self.group_means or (self.mean,))])


@njit(cache=True)
def _log_components(e: float, mu: float, p: np.ndarray) -> tuple[float, float, float]:
    sigma, pc, pp, sp, pn, sn = p[1], p[2], p[3], p[4], p[5], p[6]
    z = (e - mu) / sigma
    core = np.log(pc) - np.log(sigma) - 0.5 * _LOG_2PI - 0.5 * z * z
    pos = -np.inf
    neg = -np.inf
    if pp > 0.0 and e > mu:
        pos = np.log(pp) - np.log(sp) - (e - mu) / sp
    if pn > 0.0 and e < mu:
        neg = np.log(pn) - np.log(sn) - (mu - e) / sn
    return core, pos, neg


@njit(cache=True, error_model="numpy")
def _em(e: np.ndarray, group: np.ndarray, w: np.ndarray, start: np.ndarray, iterations: int, tolerance: float) -> np.ndarray:
    """EM from ``start``; returns (μ̄, σ, π_c, π_+, s_+, π_−, s_−, log-likelihood, μ_0 … μ_(K−1)).

    ``start`` is (7 + K,): the 7 shared parameters, then the core mean of each group (anchor);
    μ̄ is the core-weighted mean of the μ_g. One pass per iteration: the M-step's sums about
    the new μ_g follow from Σ r e and Σ r e² (a tail's distances use the new μ_g on the side
    of the old one, a generalised EM step).
    """
    n_groups = start.size - 7
    p = start[:7].copy()
    mus = start[7:].copy()
    out = np.empty(8 + n_groups)
    previous = -np.inf
    total = 0.0
    for i in range(e.size):
        total += w[i]
    wc_g = np.zeros(n_groups)
    wce_g = np.zeros(n_groups)
    wp_g = np.zeros(n_groups)
    wn_g = np.zeros(n_groups)
    for it in range(iterations):
        wc_g[:] = 0.0
        wce_g[:] = 0.0
        wp_g[:] = 0.0
        wn_g[:] = 0.0
        wce2 = 0.0
        wp = 0.0
        wpe = 0.0
        wn = 0.0
        wne = 0.0
        wpm = 0.0
        wnm = 0.0
        ll = 0.0
        for i in range(e.size):
            if w[i] == 0.0:
                continue
            g = group[i]
            c, a, b = _log_components(e[i], mus[g], p)
            top = max(c, max(a, b))
            ec, ea, eb = np.exp(c - top), np.exp(a - top), np.exp(b - top)
            norm = ec + ea + eb
            ll += w[i] * (top + np.log(norm))
            rc = w[i] * ec / norm
            rp = w[i] * ea / norm
            rn = w[i] * eb / norm
            wc_g[g] += rc
            wce_g[g] += rc * e[i]
            wce2 += rc * e[i] * e[i]
            wp += rp
            wpe += rp * e[i]
            wn += rn
            wne += rn * e[i]
            wp_g[g] += rp
            wn_g[g] += rn
        if not ll > -np.inf:
            break  # no residual near the core: nothing to update
        wc = 0.0
        sum_mu2 = 0.0
        mean = 0.0
        for g in range(n_groups):
            if wc_g[g] > 0.0:
                mus[g] = wce_g[g] / wc_g[g]
            wc += wc_g[g]
            sum_mu2 += wc_g[g] * mus[g] * mus[g]
            mean += wc_g[g] * mus[g]
        if not wc > 0.0:
            break
        # Tails' distances from the new μ_g: Σ r (e − μ_g) = Σ r e − Σ_g μ_g Σ_(i in g) r.
        for g in range(n_groups):
            wpm += wp_g[g] * mus[g]
            wnm += wn_g[g] * mus[g]
        sigma = max(np.sqrt(max((wce2 - sum_mu2) / wc, 0.0)), SIGMA_FLOOR)
        p[0] = mean / wc
        p[1] = sigma
        p[2] = wc / total
        if p[3] > 0.0:
            p[3] = max(wp / total, 1e-12)
            p[4] = max((wpe - wpm) / wp if wp > 0.0 else 0.0, TAIL_FLOOR * sigma)
        if p[5] > 0.0:
            p[5] = max(wn / total, 1e-12)
            p[6] = max((wnm - wne) / wn if wn > 0.0 else 0.0, TAIL_FLOOR * sigma)
        share = p[2] + p[3] + p[5]
        p[2] /= share
        p[3] /= share
        p[5] /= share
        if abs(ll - previous) <= tolerance * (1.0 + abs(ll)):
            break
        previous = ll
    out[:7] = p
    out[7] = _log_likelihood(e, group, w, p, mus)
    out[8:] = mus
    return out


@njit(cache=True)
def _log_likelihood(e: np.ndarray, group: np.ndarray, w: np.ndarray, p: np.ndarray, mus: np.ndarray) -> float:
    ll = 0.0
    for i in range(e.size):
        if w[i] == 0.0:
            continue
        c, a, b = _log_components(e[i], mus[group[i]], p)
        top = max(c, max(a, b))
        ll += w[i] * (top + np.log(np.exp(c - top) + np.exp(a - top) + np.exp(b - top)))
    return ll


@njit(cache=True)
def _profile(residuals: np.ndarray, group: np.ndarray, w: np.ndarray, starts: np.ndarray, iterations: int,
             tolerance: float) -> np.ndarray:
    out = np.empty((residuals.shape[0], starts.shape[1] + 1))
    for g in range(residuals.shape[0]):
        out[g] = _em(residuals[g], group, w, starts[g], iterations, tolerance)
    return out


def _weighted_median(e: np.ndarray, w: np.ndarray) -> float:
    order = np.argsort(e)
    cumulative = np.cumsum(w[order])
    return float(e[order][np.searchsorted(cumulative, 0.5 * cumulative[-1])])


def _groups(group: np.ndarray | None, n: int) -> tuple[np.ndarray, int]:
    if group is None:
        return np.zeros(n, dtype=np.int64), 1
    g = np.ascontiguousarray(group, dtype=np.int64)
    return g, int(g.max()) + 1 if g.size else 1


def start_values(
    residual: np.ndarray, weights: np.ndarray | None = None, tails: str = "both", group: np.ndarray | None = None
) -> np.ndarray:
    """Robust starting point of the EM: medians (overall, per group), 1.4826 × MAD, 1 % in each
    tail, s = 10 σ; (7 + K,) as :func:`fit_mixture` takes it.

    ``tails``: ``"both"``, ``"positive"``, ``"negative"`` or ``"none"``.
    """
    e = np.asarray(residual, float)
    w = np.ones_like(e) if weights is None else np.asarray(weights, float)
    g, n_groups = _groups(group, e.size)
    mu = _weighted_median(e, w)
    mus = np.array([_weighted_median(e[g == k], w[g == k]) if np.any((g == k) & (w > 0)) else mu for k in range(n_groups)])
    sigma = max(1.4826 * _weighted_median(np.abs(e - mus[g]), w), 10 * SIGMA_FLOOR)
    pp = _START_SHARE if tails in ("both", "positive") else 0.0
    pn = _START_SHARE if tails in ("both", "negative") else 0.0
    return np.concatenate([[mu, sigma, 1.0 - pp - pn, pp, 10 * sigma, pn, 10 * sigma], mus])


def _check_tails(tails: str) -> None:
    if tails not in ("both", "positive", "negative", "none"):
        raise ValueError(f"tails must be both, positive, negative or none, not {tails!r}")


def fit_mixture(
    residual: np.ndarray,
    weights: np.ndarray | None = None,
    *,
    group: np.ndarray | None = None,
    tails: str = "both",
    start: np.ndarray | None = None,
    iterations: int = 500,
    tolerance: float = 1e-10,
) -> Mixture:
    """Maximum-likelihood mixture (core + exponential tails) of residuals, by EM.

    Parameters
    ----------
    residual : (n,) array [m]
    weights : (n,) array [-] or None
        Multiplicity of each residual (a bootstrap replicate); None: all 1.
    group : (n,) int array or None
        Group (anchor) of each residual: each has its own core mean μ_g [m], the shared σ is
        the scatter within groups (a per-anchor offset is the simulator's per-pair accuracy
        term, not scatter). None: one group.
    tails : {"both", "positive", "negative", "none"}
        Which tails the model has.
    start : (7 + K,) array or None
        EM start (:meth:`Mixture.as_array`); None: :func:`start_values`.

    Returns
    -------
    Mixture
    """
    return Mixture.from_array(latency_profile(residual[None, :], weights, group=group, tails=tails, start=start,
                                              iterations=iterations, tolerance=tolerance)[0])


def latency_profile(
    residuals: np.ndarray,
    weights: np.ndarray | None = None,
    *,
    group: np.ndarray | None = None,
    tails: str = "both",
    start: np.ndarray | None = None,
    iterations: int = 500,
    tolerance: float = 1e-10,
) -> np.ndarray:
    """Mixture fits (:func:`fit_mixture`) of the same ranges' residuals at each latency of a grid.

    Parameters
    ----------
    residuals : (G, n) array [m]
        Residuals of the same ranges for G latencies.
    weights, group, tails : as :func:`fit_mixture`
    start : (7 + K,) array or None
        Common EM start (e.g. the full-data fit); None: robust start per latency.

    Returns
    -------
    (G, 8 + K) array
        μ̄ [m], σ [m], π_c, π_+ [-], s_+ [m], π_− [-], s_− [m], log-likelihood [-], μ_g [m] per latency.
    """
    _check_tails(tails)
    e = np.ascontiguousarray(residuals, dtype=np.float64)
    w = np.ones(e.shape[1]) if weights is None else np.ascontiguousarray(weights, dtype=np.float64)
    g, _ = _groups(group, e.shape[1])
    if start is None:
        starts = np.array([start_values(row, w, tails, g) for row in e])
    else:
        starts = np.repeat(np.asarray(start, float)[None, :], e.shape[0], axis=0)
    return _profile(e, g, w, np.ascontiguousarray(starts), iterations, tolerance)


def core_responsibility(residual: np.ndarray, mixture: Mixture, group: np.ndarray | None = None) -> np.ndarray:
    """Posterior probability [-] that each residual belongs to the Gaussian core."""
    e = np.asarray(residual, float)
    g, _ = _groups(group, e.size)
    d = e - np.asarray(mixture.group_means)[g]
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
