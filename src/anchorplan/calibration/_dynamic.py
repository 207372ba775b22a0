"""Motion terms of a device fitted from a dynamic run with ground truth (``calibrate --dynamic``).

Input: a dynamic experiment (the file ``validate`` reads: anchors, a trajectory, ranges with
times, optionally ``tag_height``) and its device, whose static bias line and σ are taken as
known. The residual of a range stamped t to anchor a_k is

    e(L) = r − [d(t − L) + bias_offset + bias_scale · d(t − L)],   d(t) = ‖p(t) − a_k‖,

p(t) the truth interpolated linearly (z = tag height when planar). Only ranges taken while the
tag moves (true speed ≥ ``min_speed``) are used: at rest latency is invisible and the device
has no motion terms to show.

Fit (:mod:`anchorplan.calibration._dynamic_fit` for the pieces):

* latency L̂ [s]: the maximum of the mixture log-likelihood over a latency grid, refined by
  golden-section search between the grid neighbours of the best grid point;
* mixture at L̂: core mean μ (the bias in motion, beyond the static line) and σ, outlier
  tails (weight, scale); σ_in_motion = √max(σ² − v_static, 0), v_static the mean static
  variance of the same ranges under the device (σ(d)² + A²/3);
* correlation time τ [s] = −Δt / ln ρ₁, ρ₁ the lag-1 autocovariance of the core residuals
  (about their anchor's core mean) over the core variance σ²
  (clear outliers, posterior core probability < ``CORE_SHARE``, left out) over consecutive ranges of one anchor ≤ 1.5 Δt apart,
  Δt the update interval (median such gap).

Intervals: moving-block bootstrap over the ranges in time order (errors are serially
correlated, so resampling single ranges would be far too narrow). Blocks last
``max(block_factor × τ̂, min_block)`` seconds; each replicate repeats the whole fit — latency
by Gauss–Newton steps from L̂ with the mixture refitted (EM warm-started from the full-data
fit), ρ₁ on the pairs inside the replicate's blocks — and the interval is the
percentile interval of the replicates.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from anchorplan.calibration._dynamic_fit import (
    Mixture,
    block_starts,
    consecutive_pairs,
    core_responsibility,
    correlation_time,
    fit_mixture,
    lag1_correlation,
    latency_profile,
    pair_weights,
    update_interval,
    weights_from_starts,
)
from anchorplan.calibration._fit import Estimate
from anchorplan.validation._epochs import epoch_labels
from anchorplan.validation._measured import TimedRanges
from anchorplan.models._device import DeviceModel, MotionTerms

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
CORE_SHARE = 0.01
"""A range enters the AR(1) estimate unless its posterior core probability is below this [-]:
only clear outliers are left out; a stricter cut (½) would also drop the core's own far
values and bias ρ₁ low (a truncated AR(1) is less correlated)."""
_BOOT_ITERATIONS = 60
_NEWTON_STEPS = 2
_DERIVATIVE_STEP = 1e-3  # [s]
_BOOT_TOLERANCE = 1e-8


@dataclass(frozen=True)
class RunRanges:
    """Ranges of one dynamic run with the geometry to compute their true distances.

    Attributes
    ----------
    time : (n,) array [s]
        Stamp of each range, non-decreasing.
    anchor : (n,) int array
        Anchor index of each range.
    range : (n,) array [m]
    anchors : (K, 3) array [m]
    truth_time : (m,) array [s], strictly increasing
    truth : (m, 3) array [m]
        Ground truth; z replaced by the tag height in a planar run.
    """

    time: np.ndarray
    anchor: np.ndarray
    range: np.ndarray
    anchors: np.ndarray
    truth_time: np.ndarray
    truth: np.ndarray

    def positions(self, times: np.ndarray) -> np.ndarray:
        """Truth (…, 3) [m] linearly interpolated at ``times`` [s] (held at the ends)."""
        t = np.asarray(times, float)
        return np.stack([np.interp(t, self.truth_time, self.truth[:, i]) for i in range(3)], axis=-1)

    def distances(self, latency: np.ndarray | float) -> np.ndarray:
        """True distances (G, n) [m] at t − L for each latency L [s] of ``latency`` (G,)."""
        lat = np.atleast_1d(np.asarray(latency, float))
        where = self.positions(self.time[None, :] - lat[:, None])
        return np.linalg.norm(where - self.anchors[self.anchor][None, :, :], axis=-1)

    def speed(self) -> np.ndarray:
        """True speed (n,) [m/s] at each range's stamp (finite differences of the truth)."""
        velocity = np.gradient(self.truth, self.truth_time, axis=0)
        return np.linalg.norm(np.stack([np.interp(self.time, self.truth_time, velocity[:, i]) for i in range(3)], axis=-1), axis=-1)

    def select(self, keep: np.ndarray) -> "RunRanges":
        """The ranges where ``keep`` (n,) is true; the truth unchanged."""
        return RunRanges(self.time[keep], self.anchor[keep], self.range[keep], self.anchors, self.truth_time, self.truth)


RUN_GAP = 100.0
"""Gap [s] put between runs fitted together (longer than any latency or AR(1) step)."""


def combine_runs(runs: Sequence[RunRanges], latency_span: tuple[float, float]) -> RunRanges:
    """Several runs as one: each trimmed to the ranges whose t − L stays inside its truth for
    every L in ``latency_span`` (first, last) [s], then placed one after another in time
    (``RUN_GAP`` apart) with their own anchors (an anchor of two runs is two groups: the
    per-pair accuracy term is drawn per run)."""
    low, high = latency_span
    offset, first_anchor = 0.0, 0
    times, anchors, ranges, anchor_positions, truth_time, truth = [], [], [], [], [], []
    for run in runs:
        keep = (run.time - high >= run.truth_time[0]) & (run.time - low <= run.truth_time[-1])
        shift = offset - run.truth_time[0]
        times.append(run.time[keep] + shift)
        anchors.append(run.anchor[keep] + first_anchor)
        ranges.append(run.range[keep])
        anchor_positions.append(run.anchors)
        truth_time.append(run.truth_time + shift)
        truth.append(run.truth)
        first_anchor += run.anchors.shape[0]
        offset = float(truth_time[-1][-1]) + RUN_GAP
    return RunRanges(np.concatenate(times), np.concatenate(anchors), np.concatenate(ranges),
                     np.concatenate(anchor_positions), np.concatenate(truth_time), np.concatenate(truth))


def run_ranges_from_experiment(experiment: Any, *, drop_invalid: bool = False) -> RunRanges:
    """:class:`RunRanges` of a measured dynamic :class:`~anchorplan.validation.Experiment`."""
    from anchorplan._errors import InputError
    from anchorplan.validation._measured import read_timed_ranges, read_trajectory

    dynamic = experiment.dynamic
    if dynamic is None or dynamic.measurements is None or dynamic.trajectory is None:
        raise InputError("dynamic", None, "the experiment needs a dynamic part with trajectory and measurements files")
    trajectory = read_trajectory(dynamic.trajectory)
    timed = read_timed_ranges(dynamic.measurements, list(experiment.anchors), drop_invalid=drop_invalid)
    truth = trajectory.positions.copy()
    if experiment.tag_height is not None:
        truth[:, 2] = experiment.tag_height
    inside = (timed.time >= trajectory.time[0]) & (timed.time <= trajectory.time[-1])
    return RunRanges(
        timed.time[inside], timed.anchor_index[inside], timed.range[inside],
        np.array(list(experiment.anchors.values()), float), trajectory.time, truth,
    )


@dataclass(frozen=True)
class MotionFit:
    """Motion terms fitted to one run (or the runs of one condition), with intervals.

    Every :class:`Estimate` holds the value and its block-bootstrap percentile interval at
    ``confidence``. Units: latency, correlation_time, update_interval [s]; mean, anchor_spread,
    sigma, sigma_in_motion, scales [m]; probabilities, rho [-]. ``mean`` is the core mean of
    the residuals (the bias in motion beyond the static line), ``anchor_spread`` the standard
    deviation of the anchors' core means (compare A/√3), ``sigma`` the core scatter within an
    anchor, split into the part common to an epoch's anchors (``sigma_common``) and the
    independent part (``sigma_independent``, of which ``sigma_in_motion`` is what the static
    σ does not explain).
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

    @property
    def outlier_probability(self) -> Estimate:
        """Both tails together [-] (the value; the interval of the larger tail's probability widened by the other's value)."""
        p, n = self.positive_probability, self.negative_probability
        return Estimate(p.value + n.value, p.low + n.low, p.high + n.high)

    def dominant_tail(self) -> str:
        """``"positive"`` or ``"negative"``: the tail adding more variance, π · 2s² (an
        exponential's second moment is 2s²) — the outlier process that moves positions most,
        not a wide shoulder of the core with many ranges but a small scale."""
        def moment(p: Estimate, s: Estimate) -> float:
            return p.value * 2 * s.value**2 if p.value > 0 and np.isfinite(s.value) else 0.0

        positive = moment(self.positive_probability, self.positive_scale)
        return "negative" if moment(self.negative_probability, self.negative_scale) > positive else "positive"

    def estimates(self) -> dict[str, Estimate]:
        """Name → estimate, in report order."""
        return {
            "latency": self.latency, "mean": self.mean, "anchor_spread": self.anchor_spread, "sigma": self.sigma,
            "sigma_common": self.sigma_common, "sigma_independent": self.sigma_independent, "sigma_in_motion": self.sigma_in_motion,
            "positive_probability": self.positive_probability, "positive_scale": self.positive_scale,
            "negative_probability": self.negative_probability, "negative_scale": self.negative_scale,
            "rho": self.rho, "correlation_time": self.correlation_time,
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


def residuals(data: RunRanges, device: DeviceModel, latency: np.ndarray | float) -> np.ndarray:
    """Residuals (G, n) [m] of the ranges against the device's static bias line, for each latency [s]."""
    return data.range[None, :] - device.biased(data.distances(latency))


def static_variance(data: RunRanges, device: DeviceModel, bias_mode: str = "per-pair") -> float:
    """Mean range variance [m²] about each anchor's mean that the static device already gives.

    σ(d)² always; plus the accuracy term's variance (A²/3, the same for 'normal'; the samples'
    variance for 'empirical') in 'per-measurement' mode only: 'per-pair' draws it once per
    anchor for a whole run (``ranging.motion_ranges``), an offset of the anchor's mean, which
    the fit's per-anchor core means absorb.
    """
    d = data.distances(0.0)[0]
    variance = float(np.mean(device.sigma_at(d) ** 2))
    if bias_mode == "per-measurement":
        if device.accuracy_distribution == "empirical" and device.accuracy_samples:
            variance += float(np.var(device.accuracy_samples))
        else:
            variance += device.accuracy**2 / 3.0
    return variance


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


@dataclass(frozen=True)
class _Split:
    """Core residuals split into a part common to an epoch's anchors and an independent part."""

    c: np.ndarray  # residual about its anchor's core mean [m]
    r: np.ndarray  # posterior core probability [-]
    epoch_sum: np.ndarray  # Σ r c per epoch [m]
    epoch_weight: np.ndarray  # Σ r per epoch [-]
    common: float  # σ_cm² [m²]
    independent: float  # σ_ind² [m²]


def _split(e: np.ndarray, anchor: np.ndarray, epoch: np.ndarray, mixture: Mixture, weights: np.ndarray | None) -> _Split:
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
    return _Split(c, r, epoch_sum, epoch_weight, common, mixture.sigma**2 - common)


def _rho(split: _Split, epoch: np.ndarray, first: np.ndarray, second: np.ndarray, weights: np.ndarray | None = None) -> float:
    """ρ₁ of the independent part over consecutive pairs (i, j) of an anchor.

        ρ₁ = (A₁ − B₁) / σ_ind²,   A₁ = ⟨c_i c_j⟩,   B₁ = ⟨c_i c_k⟩ over the other anchors k of j's epoch

    A₁ holds both parts' lag-1 covariance, B₁ the common part's alone. Pairs weighted
    r_i r_j (× the pair's bootstrap weight). The denominator is the model variance, not the
    sample variance of the pairs (see ``lag1_correlation``).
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


def _independent_bins(data: RunRanges, device: DeviceModel, latency: float, e: np.ndarray, epoch: np.ndarray,
                      mixture: Mixture) -> tuple[tuple[float, float, int, float], ...]:
    """σ_ind [m] per distance bin of the device (the last bin takes the ranges beyond it)."""
    split = _split(e, data.anchor, epoch, mixture, None)
    distance = data.distances(latency)[0]
    edges = device.sigma_bin_edges
    index = np.clip(np.searchsorted(edges, distance, side="right") - 1, 0, len(edges) - 2)
    out = []
    for b in range(len(edges) - 1):
        use = index == b
        weight = float(np.sum(split.r[use]))
        n = int(use.sum())
        # σ² of the bin's core (soft weights, as the EM's σ) less the common part.
        value = (float(np.sqrt(max(np.sum(split.r[use] * split.c[use] ** 2) / weight - split.common, 0.0)))
                 if n >= MIN_BIN_RANGES and weight > 0 else float(np.sqrt(split.independent)))
        out.append((float(edges[b]), float(edges[b + 1]), n, value))
    return tuple(out)


def _anchor_spread(mixture: Mixture, anchor: np.ndarray, weights: np.ndarray | None = None) -> float:
    """Standard deviation [m] of the anchors' core means (those with ranges), ddof 1."""
    present = np.bincount(anchor, weights=weights, minlength=len(mixture.group_means)) > 0
    means = np.asarray(mixture.group_means)[present]
    return float(np.std(means, ddof=1)) if means.size > 1 else float("nan")


def _interval(values: np.ndarray, confidence: float) -> tuple[float, float]:
    """Percentile interval of replicates; an infinite τ (ρ₁ ≥ 1) is a valid, largest value."""
    known = values[~np.isnan(values)]
    if known.size == 0:
        return float("nan"), float("nan")
    tail = 0.5 * (1.0 - confidence)
    low, high = np.quantile(known, [tail, 1.0 - tail], method="inverted_cdf")
    return float(low), float(high)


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
        Level of the percentile intervals.
    tails : {"both", "positive", "negative", "none"}
    bias_mode : {"per-pair", "per-measurement"}
        How the simulation draws the accuracy term (:func:`static_variance`).
    epoch_window : float [s]
        Ranges grouped into epochs as ``validate`` does (``validation._epochs``), for the
        common part of an epoch's errors.
    seed : int
        Seed of the bootstrap.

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
    v_static = static_variance(sub, device, bias_mode)
    epoch = epoch_labels(TimedRanges(sub.time, sub.anchor, sub.range), sub.anchors.shape[0], epoch_window)

    def summary(lat: float, e: np.ndarray, mix: Mixture, weights: np.ndarray | None, pair_w: np.ndarray | None) -> dict[str, float]:
        split = _split(e, sub.anchor, epoch, mix, weights)
        independent = split.independent
        rho = _rho(split, epoch, first, second, pair_w)
        return {
            "latency": lat, "mean": mix.mean, "anchor_spread": _anchor_spread(mix, sub.anchor, weights),
            "sigma": mix.sigma, "sigma_common": float(np.sqrt(split.common)),
            "sigma_independent": float(np.sqrt(independent)),
            "sigma_in_motion": float(np.sqrt(max(independent - v_static, 0.0))),
            "positive_probability": mix.positive_probability, "positive_scale": mix.positive_scale,
            "negative_probability": mix.negative_probability, "negative_scale": mix.negative_scale,
            "rho": rho, "correlation_time": correlation_time(rho, interval),
        }

    e_hat = residuals(sub, device, latency)[0]
    values = summary(latency, e_hat, mixture, None, None)
    bins = _independent_bins(sub, device, latency, e_hat, epoch, mixture)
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
            for k, v in summary(lat, e, mix, w, pair_weights(starts[r], first, second, block)).items():
                replicates[k][r] = v
    estimates = {k: Estimate(v, *_interval(replicates[k], confidence)) for k, v in values.items()}
    return MotionFit(
        **estimates, update_interval=interval, static_sigma=float(np.sqrt(v_static)), n_ranges=int(n),
        duration=duration, block_length=float(block * duration / max(n, 1)), n_replicates=int(n_replicates),
        confidence=float(confidence), tails=tails, profile=(grid, loglik), independent_bins=bins,
    )


MAX_CORRELATION_TIME = 3600.0
"""A correlation time [s] written to a device file when ρ₁ ≥ 1 (errors that do not decorrelate within the run)."""


def motion_terms(fit: MotionFit) -> MotionTerms:
    """The fit as the simulator's :class:`~anchorplan.models.MotionTerms`.

    latency clipped at 0 s (the simulator's range); sigma_in_motion as fitted (the
    independent part beyond the static σ); correlation time as fitted (ρ₁ ≥ 1:
    ``MAX_CORRELATION_TIME``). Outliers: the simulator has one outlier process, exponential
    excess of one sign, so the device gets the *dominant* tail (:meth:`MotionFit.dominant_tail`,
    the one adding more variance) with its probability and scale; the other tail's share stays
    in the fit report. The simulated excess is always a long range: a dominant tail of short
    ranges is simulated with its size but the opposite sign (with a far, compact anchor
    cluster the position error of a range off by ±x has about the same size).
    """
    tail = fit.dominant_tail()
    p = getattr(fit, f"{tail}_probability").value
    scale = getattr(fit, f"{tail}_scale").value
    tau = fit.correlation_time.value
    return MotionTerms(
        latency=max(float(fit.latency.value), 0.0),
        sigma_in_motion=float(np.nan_to_num(fit.sigma_in_motion.value)),
        outlier_probability=float(min(p, 1.0)) if p > 0 and np.isfinite(scale) else 0.0,
        outlier_distribution="exponential",
        outlier_scale=float(scale) if p > 0 and np.isfinite(scale) else 0.0,
        correlation_time=float(min(tau, MAX_CORRELATION_TIME)) if not np.isnan(tau) else 0.0,
    )


def motion_device(fit: MotionFit, device: DeviceModel, name: str, source: str = "") -> DeviceModel:
    """``device`` with the fitted motion terms, and the bias in motion folded into its offset.

    bias_offset ← bias_offset + μ (the residuals' core mean: how much longer, or shorter, than
    the static line the ranges read in motion); accuracy ← √3 × the spread of the anchors'
    core means (the per-pair accuracy term is one offset per anchor and run, uniform on ± A,
    standard deviation A/√3 — what the anchors' means scatter by in motion; kept when the
    fit has fewer than two anchors), with ``accuracy_distribution`` 'uniform'; σ per bin ←
    the independent scatter in motion of that bin (``MotionFit.independent_bins``, at least
    the static σ) and ``motion.sigma_in_motion`` ← 0, because the scatter in motion depends on
    distance (on the DW1000 runs 7.7 cm within 5 m of an anchor, 3.4–3.8 cm beyond 30 m) and
    MotionTerms has one value. The bias scale stays the static calibration's. The fit report
    goes into ``calibration.motion``, the static A and σ into ``static_accuracy`` and
    ``static_sigma`` there.
    """
    data = device.model_dump()
    calibration = dict(device.calibration or {})
    calibration["motion"] = fit.report()
    spread = fit.anchor_spread.value
    calibration["motion"]["static_accuracy"] = float(device.accuracy)
    calibration["motion"]["static_sigma"] = [float(v) for v in device.sigma]
    terms = motion_terms(fit).model_dump()
    sigma = device.sigma
    if fit.independent_bins:
        # The motion scatter depends on distance (larger near the anchors); MotionTerms has one
        # σ_m, so it goes into the device's σ per bin instead and sigma_in_motion is 0.
        sigma = tuple(max(float(v), float(s)) for (_, _, _, v), s in zip(fit.independent_bins, device.sigma))
        terms["sigma_in_motion"] = 0.0
    data.update(
        sigma=sigma,
        accuracy=float(np.sqrt(3.0) * spread) if np.isfinite(spread) else device.accuracy,
        accuracy_distribution="uniform",
        accuracy_samples=None,
        name=name,
        description=(f"{device.description} Motion terms fitted by `anchorplan calibrate --dynamic` to "
                     f"{fit.n_ranges} ranges in motion ({fit.duration:.0f} s).").strip(),
        bias_offset=float(device.bias_offset + fit.mean.value),
        motion=terms,
        source=source or device.source,
        calibration=calibration,
    )
    return DeviceModel.model_validate(data)
