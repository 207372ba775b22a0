"""Motion terms of a device fitted from a dynamic run with ground truth (``calibrate --dynamic``).

Input: a dynamic experiment (the file ``validate`` reads: anchors, a trajectory, ranges with
times, optionally ``tag_height``) and its device, whose static bias line and σ are taken as
known. The residual of a range stamped t to anchor a_k is

    e(L) = r − [d(t − L) + bias_offset + bias_scale · d(t − L)],   d(t) = ‖p(t) − a_k‖,

p(t) the truth interpolated linearly (z = tag height when planar). Only ranges taken while the
tag moves (true speed ≥ ``min_speed``) are used: at rest latency is invisible and the device
has no motion terms to show.

Fit (the pieces: the mixture :mod:`._dynamic_mixture`, serial correlation :mod:`._dynamic_serial`,
the core's split :mod:`._dynamic_split`, bootstrap blocks :mod:`._dynamic_blocks`, intervals
:mod:`._dynamic_intervals`):

* latency L̂ [s]: the maximum of the mixture log-likelihood over a latency grid, refined by
  golden-section search between the grid neighbours of the best grid point;
* mixture at L̂ (EM): a Gaussian core with one mean μ_k per anchor (μ, their average, is the
  bias in motion beyond the static line; their spread about their run's mean,
  :func:`~._dynamic_split.anchor_spread`, is the per-pair accuracy term) and one
  σ, plus exponential tails of long and short ranges; each tail's weight and scale (and, with
  ``outlier_shape``, its Weibull shape) are then re-estimated beyond 10 σ
  (:func:`~._dynamic_tails.far_tails`), where only outliers lie;
* the core σ split (:func:`~._dynamic_split.split_core`) into a part common to the anchors of an epoch (ranges
  grouped into epochs as ``validate`` does) — with a compact anchor cluster and a far tag an
  error of the truth projects nearly equally onto every range and moves the position little
  — and the independent part σ_ind² = σ² / (1 − f) − σ_cm² (f the share of σ² that the
  anchors' fitted means take, :func:`~._dynamic_split.independent_variance`);
  σ_in_motion = √max(σ_ind² − v_static, 0), v_static the
  static σ(d)² of the same ranges (:func:`~._dynamic_runs.static_variance`); σ_ind also per distance bin;
* burst length of each tail's outliers [ranges] (:mod:`~._dynamic_outliers`): the Markov
  on → on share of consecutive ranges of one anchor beyond 10 σ, corrected for the outliers
  inside 10 σ;
* correlation time τ [s] = −Δt / ln ρ, ρ = γ₂ / γ₁ the AR(1) coefficient of the independent
  part from its autocovariances at one and two update intervals (consecutive ranges of one
  anchor ≤ 1.5 Δt apart, :func:`~._dynamic_split.independent_rho`), Δt the update interval
  (median such gap).

Intervals: moving-block bootstrap over the ranges in time order (errors are serially
correlated, so resampling single ranges would be far too narrow). Blocks last
``max(block_factor × τ̂, min_block)`` seconds; each replicate repeats the whole fit — latency
by Gauss–Newton steps from L̂ with the mixture refitted (EM warm-started from the full-data
fit), ρ on the pairs inside the replicate's blocks — and the interval is a normal interval
about the estimate with the replicates' (robust) standard deviation and a t quantile for
the few blocks of a run; in √θ for the tails' probabilities, ln θ for their scales, through
ρ for τ (:mod:`._dynamic_intervals`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from anchorplan.calibration._dynamic_blocks import block_starts, pair_weights, weights_from_starts
from anchorplan.calibration._dynamic_intervals import motion_intervals
from anchorplan.calibration._dynamic_mixture import Mixture, core_responsibility, fit_mixture, latency_profile
from anchorplan.calibration._dynamic_outliers import tail_burst_lengths
from anchorplan.calibration._dynamic_tails import FAR_TAIL, far_tails, incomplete_epochs, tail_probabilities_by_epochs
from anchorplan.calibration._dynamic_runs import RunRanges, combine_runs, residuals, static_variance
from anchorplan.calibration._dynamic_serial import (
    chained_pairs,
    consecutive_pairs,
    correlation_time,
    mean_variance_share,
    update_interval,
)
from anchorplan.calibration._dynamic_split import (
    anchor_spread,
    independent_bins,
    independent_rho,
    independent_variance,
    split_core,
)
from anchorplan.calibration._fit import Estimate
from anchorplan.validation._epochs import epoch_labels
from anchorplan.validation._measured import TimedRanges
from anchorplan.models._device import DeviceModel

DEFAULT_LATENCY_GRID = (-0.2, 0.5, 0.01)
"""Latency grid: first, last, step [s]."""
DEFAULT_MIN_SPEED = 0.2
"""Ranges with a true speed below this [m/s] are left out of the fit."""
DEFAULT_REPLICATES = 200
"""Block-bootstrap replicates [-]."""
BLOCK_FACTOR = 10.0
"""Bootstrap blocks last this many correlation times [-] ..."""
MIN_BLOCK = 2.0
"""... and at least this long [s]."""
PAIR_GAP = 1.5
"""Consecutive ranges of an anchor count as one AR(1) step when at most this many update intervals apart [-]."""
_BOOT_ITERATIONS = 60
_NEWTON_STEPS = 2
_DERIVATIVE_STEP = 1e-3  # [s]
_BOOT_TOLERANCE = 1e-8


@dataclass(frozen=True)
class MotionFit:
    """Motion terms fitted to one run (or the runs of one condition), with intervals.

    Every :class:`Estimate` holds the value and its block-bootstrap interval at
    ``confidence``. Units: latency, correlation_time, update_interval [s]; mean, anchor_spread,
    sigma, sigma_in_motion, scales [m]; probabilities, shapes, rho [-]. ``mean`` is the core mean of
    the residuals (the bias in motion beyond the static line), ``anchor_spread`` the standard
    deviation of the anchors' core means about their run's mean (compare A/√3), ``sigma`` the core scatter within an
    anchor, split into the part common to an epoch's anchors (``sigma_common``) and the
    independent part (``sigma_independent``, of which ``sigma_in_motion`` is what the static
    σ does not explain). ``by_epochs`` (with ``outlier_incomplete``): each tail's probability
    in complete epochs and in epochs lacking a range, ``{side}_probability_complete`` /
    ``_incomplete``.
    """

    latency: Estimate
    mean: Estimate
    anchor_spread: Estimate
    sigma: Estimate
    sigma_common: Estimate
    sigma_independent: Estimate
    sigma_in_motion: Estimate
    positive_probability: Estimate
    positive_scale: Estimate
    negative_probability: Estimate
    negative_scale: Estimate
    positive_shape: Estimate
    negative_shape: Estimate
    positive_burst_length: Estimate
    negative_burst_length: Estimate
    rho: Estimate
    correlation_time: Estimate
    update_interval: float
    static_sigma: float
    n_ranges: int
    duration: float
    block_length: float
    n_replicates: int
    confidence: float
    tails: str
    profile: tuple[np.ndarray, np.ndarray] = field(repr=False)
    independent_bins: tuple[tuple[float, float, int, float], ...] = ()
    by_epochs: dict[str, Estimate] = field(default_factory=dict)

    @property
    def outlier_probability(self) -> Estimate:
        """Both tails together [-] (the value; the interval of the larger tail's probability widened by the other's value)."""
        p, n = self.positive_probability, self.negative_probability
        return Estimate(p.value + n.value, p.low + n.low, p.high + n.high)

    def dominant_tail(self) -> str:
        """``"positive"`` or ``"negative"``: the tail with the larger mean excess per range, π · λ Γ(1 + 1/k)
        — the outlier process that moves positions most often; not a handful of huge records
        (π·2s², the variance, would pick 0.02 % of ranges 45 m long over 0.6 % 6 m short on
        the DW1000 LOS runs)."""
        def moment(p: Estimate, s: Estimate, k: Estimate) -> float:
            shape = k.value if np.isfinite(k.value) and k.value > 0 else 1.0
            return p.value * s.value * math.gamma(1.0 + 1.0 / shape) if p.value > 0 and np.isfinite(s.value) else 0.0

        positive = moment(self.positive_probability, self.positive_scale, self.positive_shape)
        negative = moment(self.negative_probability, self.negative_scale, self.negative_shape)
        return "negative" if negative > positive else "positive"

    def estimates(self) -> dict[str, Estimate]:
        """Name → estimate, in report order."""
        return {
            "latency": self.latency, "mean": self.mean, "anchor_spread": self.anchor_spread, "sigma": self.sigma,
            "sigma_common": self.sigma_common, "sigma_independent": self.sigma_independent, "sigma_in_motion": self.sigma_in_motion,
            "positive_probability": self.positive_probability, "positive_scale": self.positive_scale,
            "negative_probability": self.negative_probability, "negative_scale": self.negative_scale,
            "positive_shape": self.positive_shape, "negative_shape": self.negative_shape,
            "positive_burst_length": self.positive_burst_length, "negative_burst_length": self.negative_burst_length,
            "rho": self.rho, "correlation_time": self.correlation_time,
            **self.by_epochs,
        }

    def report(self) -> dict[str, Any]:
        """Plain-YAML report: every estimate with its interval, and how it was fitted."""
        out: dict[str, Any] = {name: e.as_dict() for name, e in self.estimates().items()}
        out.update({
            "update_interval": self.update_interval, "static_sigma": self.static_sigma, "n_ranges": self.n_ranges,
            "duration": self.duration, "block_length": self.block_length, "n_replicates": self.n_replicates,
            "confidence": self.confidence, "tails": self.tails,
            "sigma_independent_by_distance": [
                {"bin": [low, high], "n_ranges": n, "value": None if not np.isfinite(v) else v}
                for low, high, n, v in self.independent_bins
            ],
        })
        return out


def _golden(objective, low: float, high: float, tolerance: float) -> float:
    ratio = (np.sqrt(5.0) - 1.0) / 2.0
    a, b = low, high
    c, d = b - ratio * (b - a), a + ratio * (b - a)
    fc, fd = objective(c), objective(d)
    while b - a > tolerance:
        if fc > fd:
            b, d, fd = d, c, fc
            c = b - ratio * (b - a)
            fc = objective(c)
        else:
            a, c, fc = c, d, fd
            d = a + ratio * (b - a)
            fd = objective(d)
    return 0.5 * (a + b)


def _point_fit(data: RunRanges, device: DeviceModel, grid: np.ndarray, tails: str) -> tuple[float, Mixture, np.ndarray]:
    profile = latency_profile(residuals(data, device, grid), group=data.anchor, tails=tails, iterations=200, tolerance=1e-9)
    best = int(np.argmax(profile[:, 7]))
    step = grid[1] - grid[0] if grid.size > 1 else 0.0
    if step > 0:
        def objective(latency: float) -> float:
            return fit_mixture(residuals(data, device, latency)[0], group=data.anchor, tails=tails).log_likelihood

        latency = _golden(objective, grid[max(best - 1, 0)], grid[min(best + 1, grid.size - 1)], 1e-4)
    else:
        latency = float(grid[best])
    return latency, fit_mixture(residuals(data, device, latency)[0], group=data.anchor, tails=tails), profile[:, 7]


def _replicate_latency(
    data: RunRanges, device: DeviceModel, latency: float, weights: np.ndarray, start: np.ndarray, tails: str,
    span: tuple[float, float],
) -> tuple[float, np.ndarray, Mixture]:
    """Latency, residuals and mixture of one bootstrap replicate, from the full-data latency.

    Gauss–Newton steps on the core: with g = ∂e/∂L (central difference, 1 ms), the core's
    weighted least squares of e(L̂) = μ − ΔL · g gives ΔL; the mixture is refitted at the new
    latency (EM warm-started) and the step repeated (``_NEWTON_STEPS`` times). A full grid
    search per replicate would give the same maximum at many times the cost.
    """
    lat = latency
    e = residuals(data, device, lat)[0]
    mix = _warm_mixture(e, data.anchor, weights, start, tails)
    n_anchors = data.anchors.shape[0]
    for _ in range(_NEWTON_STEPS):
        around = residuals(data, device, np.array([lat - _DERIVATIVE_STEP, lat + _DERIVATIVE_STEP]))
        g = (around[1] - around[0]) / (2 * _DERIVATIVE_STEP)
        w = weights * core_responsibility(e, mix, data.anchor)
        # e = μ_anchor − ΔL · g: one intercept per anchor, one common slope (within-anchor WLS).
        total = np.maximum(np.bincount(data.anchor, w, n_anchors), 1e-300)
        g_c = g - (np.bincount(data.anchor, w * g, n_anchors) / total)[data.anchor]
        e_c = e - (np.bincount(data.anchor, w * e, n_anchors) / total)[data.anchor]
        information = float(np.sum(w * g_c * g_c))
        if not information > 0:
            break
        # A step is kept within the latency grid's span (a window with little radial motion
        # has a flat likelihood).
        lat = float(np.clip(lat - np.sum(w * g_c * e_c) / information, *span))
        e = residuals(data, device, lat)[0]
        mix = _warm_mixture(e, data.anchor, weights, mix.as_array(), tails)
    return lat, e, mix


def _warm_mixture(e: np.ndarray, group: np.ndarray, weights: np.ndarray, start: np.ndarray, tails: str) -> Mixture:
    return fit_mixture(e, weights, group=group, tails=tails, start=start, iterations=_BOOT_ITERATIONS,
                       tolerance=_BOOT_TOLERANCE)


def fit_motion(
    data: RunRanges | Sequence[RunRanges],
    device: DeviceModel,
    *,
    latency_grid: tuple[float, float, float] = DEFAULT_LATENCY_GRID,
    min_speed: float = DEFAULT_MIN_SPEED,
    n_replicates: int = DEFAULT_REPLICATES,
    block_length: float | None = None,
    confidence: float = 0.95,
    tails: str = "both",
    bias_mode: str = "per-pair",
    epoch_window: float = 0.05,
    seed: int = 0,
    outlier_shape: bool = False,
    outlier_incomplete: bool = False,
) -> MotionFit:
    """Fit latency, core σ and mean, outlier tails and correlation time to a moving tag's ranges.

    Parameters
    ----------
    data : RunRanges or sequence of RunRanges
        One run, or several fitted together (:func:`combine_runs`).
    device : DeviceModel
        Static model: its bias line is subtracted, its σ and A are the static variance.
    latency_grid : (first, last, step) [s]
    min_speed : float [m/s]
        Ranges of a slower tag are left out.
    n_replicates : int
        Block-bootstrap replicates (0: no intervals, NaN bounds).
    block_length : float [s] or None
        Bootstrap block duration; None: max(BLOCK_FACTOR × τ̂, MIN_BLOCK).
    confidence : float
        Level of the intervals.
    tails : {"both", "positive", "negative", "none"}
    bias_mode : {"per-pair", "per-measurement"}
        How the simulation draws the accuracy term (:func:`~._dynamic_runs.static_variance`).
    epoch_window : float [s]
        Ranges grouped into epochs as ``validate`` does (``validation._epochs``), for the
        common part of an epoch's errors.
    seed : int
        Seed of the bootstrap.
    outlier_shape : bool
        Fit each tail's Weibull shape k (:mod:`._dynamic_tails`); False: exponential tails (k = 1).
    outlier_incomplete : bool
        Also split each tail's probability by epochs with and without a missing range
        (:func:`~._dynamic_tails.tail_probabilities_by_epochs`; epochs as for the common part).

    Returns
    -------
    MotionFit
    """
    from anchorplan._errors import InputError

    first_l, last_l, step = latency_grid
    data = combine_runs([data] if isinstance(data, RunRanges) else list(data), (first_l, last_l))
    moving = data.speed() >= min_speed
    if moving.sum() < 20:
        raise InputError("ranges", int(moving.sum()), f"too few ranges taken while moving (true speed ≥ {min_speed:g} m/s) to fit motion terms")
    sub = data.select(moving)
    grid = np.arange(first_l, last_l + 0.5 * step, step)
    latency, mixture, loglik = _point_fit(sub, device, grid, tails)
    interval = update_interval(sub.time, sub.anchor)
    first, second = consecutive_pairs(sub.time, sub.anchor, PAIR_GAP * interval)
    first2, second2 = chained_pairs(first, second, sub.time.size)
    v_static = static_variance(sub, device, bias_mode)
    epoch = epoch_labels(TimedRanges(sub.time, sub.anchor, sub.range), sub.anchors.shape[0], epoch_window)
    incomplete = incomplete_epochs(sub.anchor, epoch, sub.anchor_run, sub.anchors.shape[0]) if outlier_incomplete else None
    n_group = np.bincount(sub.anchor)
    n_group = n_group[n_group > 0]

    def centring(rho: float) -> float:
        # σ² is the scatter about each anchor's fitted mean, short by Var(μ̂_k): serially
        # correlated ranges make that share about (1 + ρ)/(1 − ρ) times 1/n_k; undone.
        return float(np.sum(n_group * mean_variance_share(n_group, rho)) / np.sum(n_group))

    def summary(lat: float, e: np.ndarray, mix: Mixture, weights: np.ndarray | None,
                pair_w: tuple[np.ndarray, np.ndarray] | None) -> dict[str, float]:
        split = split_core(e, sub.anchor, epoch, mix, weights)
        rho = independent_rho(split, epoch, (first, second), (first2, second2), pair_w)
        independent = independent_variance(mix.sigma**2, split.common, centring(rho))
        tails = far_tails(split.c, mix.sigma, weights, outlier_shape)
        if incomplete is not None:
            tails.update(tail_probabilities_by_epochs(split.c, mix.sigma, weights, incomplete, tails))
        return {
            "latency": lat, "mean": mix.mean, "anchor_spread": anchor_spread(mix, sub.anchor, weights, sub.anchor_run),
            "sigma": mix.sigma, "sigma_common": float(np.sqrt(max(split.common, 0.0))),
            "sigma_independent": float(np.sqrt(independent)),
            "sigma_in_motion": float(np.sqrt(max(independent - v_static, 0.0))),
            **tails, **tail_burst_lengths(split.c, FAR_TAIL * mix.sigma, tails, first, second, None if pair_w is None else pair_w[0]),
            "rho": rho, "correlation_time": correlation_time(rho, interval),
        }

    e_hat = residuals(sub, device, latency)[0]
    values = summary(latency, e_hat, mixture, None, None)
    bins = independent_bins(sub, device, latency, e_hat, epoch, mixture, centring(values["rho"]))
    tau = values["correlation_time"]
    duration = float(sub.time[-1] - sub.time[0])
    n = sub.time.size
    block_s = block_length if block_length is not None else max(BLOCK_FACTOR * (tau if np.isfinite(tau) else 0.0), MIN_BLOCK)
    block = int(min(max(round(block_s * n / max(duration, 1e-9)), 1), n))
    replicates = {k: np.full(n_replicates, np.nan) for k in values}
    if n_replicates > 0:
        start = mixture.as_array()
        starts = block_starts(n, block, n_replicates, np.random.default_rng(seed))
        for r in range(n_replicates):
            w = weights_from_starts(starts[r], block)
            lat, e, mix = _replicate_latency(sub, device, latency, w, start, tails, (first_l, last_l))
            pair_w = (pair_weights(starts[r], first, second, block), pair_weights(starts[r], first2, second2, block))
            for k, v in summary(lat, e, mix, w, pair_w).items():
                replicates[k][r] = v
    n_blocks = -(-n // block)
    bounds = motion_intervals(values, replicates, confidence, n_blocks, interval)
    estimates = {k: Estimate(v, *bounds[k]) for k, v in values.items()}
    by_epochs = {k: estimates.pop(k) for k in list(estimates) if k.endswith(("_complete", "_incomplete"))}
    return MotionFit(
        **estimates, by_epochs=by_epochs, update_interval=interval, static_sigma=float(np.sqrt(v_static)), n_ranges=int(n),
        duration=duration, block_length=float(block * duration / max(n, 1)), n_replicates=int(n_replicates),
        confidence=float(confidence), tails=tails, profile=(grid, loglik), independent_bins=bins,
    )
