"""Fitting the device model of paper Fig. 3 (plus the affine bias) to ranges of one condition.

The model, for the ranges of one measurement point (one anchor–tag setup at true distance d):

    range = d + bias_offset + bias_scale · d + u + ε,    u ~ U(−A, A) per point,  ε ~ N(0, σ(d)²)

which is exactly what the simulator draws (``anchorplan.ranging.perturb_ranges``, per-pair).

* **Bias** — ordinary least squares of the point means ē_g (mean error, measured − true) on
  the point distances d_g, one equation per point. Fitting point means rather than single
  ranges makes the residual scatter the between-point scatter u, so the t intervals of
  offset and scale account for it.
* **Accuracy A** — the point means scatter about the line with variance S² = Var(u) +
  mean(σ²/n_g); for a uniform u, Var(u) = A²/3, so A = √(3 · max(S² − mean(σ²/n_g), 0)). Its
  interval is the χ² interval of S² (ν = n_points − 2), carried through the same formula; it
  treats u as Gaussian, which for a uniform u (lighter tails) errs on the wide side.
* **Repeatability σ per distance bin** — pooled within-point standard deviation of the points
  whose true distance falls in the bin (the last bin also takes the points beyond its upper
  edge, as the simulator does), with the χ² interval on ν = Σ (n_g − 1) degrees of freedom.
  Successive ranges of a device are often correlated, so the effective ν can be smaller
  and the interval too narrow. A bin without repeated ranges borrows the σ of the nearest bin
  with data (recorded as ``filled_from_bin``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import stats

from anchorplan._errors import InputError
from anchorplan.calibration._accuracy_gof import AccuracyFit, accuracy_goodness_of_fit
from anchorplan.calibration._measurements import RangeMeasurements
from anchorplan.calibration._outliers import DEFAULT_THRESHOLD, OutlierReport, reject_outliers

DEFAULT_BIN_WIDTH = 5.0
"""Default σ bin width [m]: the 5-m distance intervals of Ruiz & Granja used by the paper."""
DEFAULT_CONFIDENCE = 0.95
MIN_POINTS = 3


@dataclass(frozen=True)
class Estimate:
    """A fitted value with its confidence interval (same unit as the value)."""

    value: float
    low: float
    high: float

    def as_dict(self) -> dict[str, float | list[float | None] | None]:
        """``{"value": v, "interval": [low, high]}`` with plain floats; unknown values become None."""

        def plain(x: float) -> float | None:
            return float(x) if np.isfinite(x) else None

        return {"value": plain(self.value), "interval": [plain(self.low), plain(self.high)]}


@dataclass(frozen=True)
class SigmaBin:
    """Repeatability fitted in one distance bin.

    Attributes
    ----------
    low, high : float
        Bin edges [m]; the last bin also holds points beyond ``high``.
    sigma : Estimate
        Pooled within-point standard deviation [m] and its χ² interval.
    n_ranges, n_points, dof : int
        Ranges, measurement points and degrees of freedom (Σ (n_g − 1)) in the bin.
    filled_from_bin : int or None
        Index of the bin whose σ this one borrows (no repeated ranges here), else None.
    """

    low: float
    high: float
    sigma: Estimate
    n_ranges: int
    n_points: int
    dof: int
    filled_from_bin: int | None = None


@dataclass(frozen=True)
class ConditionFit:
    """Calibration of one propagation condition.

    Attributes
    ----------
    condition : str
        Condition label (``"all"`` when the file has no condition column).
    n_ranges : int
        Ranges used, after outlier rejection.
    n_points : int
        Measurement points (distinct anchor and true distance).
    outliers : OutlierReport
        What the outlier rule dropped.
    bias_offset : Estimate
        Affine bias offset [m].
    bias_scale : Estimate
        Affine bias scale [-].
    bias_covariance : (2, 2) array
        Covariance of (offset [m], scale [-]) from the fit.
    bias_dof : int
        Residual degrees of freedom of the bias fit (n_points − 2).
    accuracy : Estimate
        Uniform half-width A [m] of the between-point scatter about the bias line.
    sigma_bins : tuple of SigmaBin
        Repeatability per distance bin.
    distance_span : tuple of float
        Smallest and largest true distance [m].
    confidence : float
        Confidence level of every interval [-].
    point_residuals : (n_points,) array [m]
        Point means minus the bias line: the accuracy term plus the repeatability left in
        each mean.
    noise_of_means : float
        Variance of that repeatability, mean(σ(d_g)² / n_g) [m²].
    """

    condition: str
    n_ranges: int
    n_points: int
    outliers: OutlierReport
    bias_offset: Estimate
    bias_scale: Estimate
    bias_covariance: np.ndarray
    bias_dof: int
    accuracy: Estimate
    sigma_bins: tuple[SigmaBin, ...]
    distance_span: tuple[float, float]
    confidence: float
    point_residuals: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    noise_of_means: float = 0.0

    @property
    def accuracy_fit(self) -> AccuracyFit:
        """Which accuracy distribution fits the point means (``calibration._accuracy_gof``)."""
        return accuracy_goodness_of_fit(self.point_residuals, self.accuracy.value, math.sqrt(self.noise_of_means))

    @property
    def accuracy_samples(self) -> tuple[float, ...]:
        """Samples [m] for ``accuracy_distribution: empirical``: the point residuals x_g scaled
        by sqrt((A²/3) / mean(x_g²)), so that their mean square is the accuracy variance A²/3
        (as for 'uniform' and 'normal'): like A they leave out the repeatability left in the
        means (``noise_of_means``), which the simulator adds itself. Rounded to 10 µm."""
        x = np.asarray(self.point_residuals, dtype=float)
        total = float(np.mean(x**2)) if x.size else 0.0
        target = self.accuracy.value**2 / 3.0
        shrink = math.sqrt(target / total) if total > 0.0 and np.isfinite(target) else 0.0
        return tuple(float(v) for v in np.round(x * shrink, 5))

    @property
    def bin_edges(self) -> tuple[float, ...]:
        """σ bin edges [m]."""
        return tuple(b.low for b in self.sigma_bins) + (self.sigma_bins[-1].high,)

    @property
    def sigma(self) -> np.ndarray:
        """σ per bin [m]."""
        return np.array([b.sigma.value for b in self.sigma_bins])

    def bias_at(self, distance: np.ndarray) -> np.ndarray:
        """Fitted systematic error offset + scale · d [m] at distances ``distance`` [m]."""
        return self.bias_offset.value + self.bias_scale.value * np.asarray(distance, float)

    def bias_band(self, distance: np.ndarray) -> np.ndarray:
        """Half-width [m] of the confidence band of the bias line at ``distance`` [m]."""
        d = np.asarray(distance, float)
        c = self.bias_covariance
        variance = c[0, 0] + 2.0 * d * c[0, 1] + d * d * c[1, 1]
        t = stats.t.ppf(0.5 + self.confidence / 2.0, self.bias_dof) if self.bias_dof > 0 else np.nan
        return t * np.sqrt(np.maximum(variance, 0.0))


def default_bin_edges(max_distance: float, width: float = DEFAULT_BIN_WIDTH) -> tuple[float, ...]:
    """Edges 0, width, 2·width, … up to the first edge beyond ``max_distance`` [m]."""
    count = max(1, int(math.floor(max_distance / width)) + 1)
    return tuple(float(width * i) for i in range(count + 1))


def _chi2_interval(variance: float, dof: int, confidence: float) -> tuple[float, float]:
    """Two-sided χ² confidence interval of a variance with ``dof`` degrees of freedom."""
    if dof <= 0 or not np.isfinite(variance):
        return float("nan"), float("nan")
    alpha = 1.0 - confidence
    return (
        dof * variance / stats.chi2.ppf(1.0 - alpha / 2.0, dof),
        dof * variance / stats.chi2.ppf(alpha / 2.0, dof),
    )


@dataclass(frozen=True)
class _Points:
    """Per measurement point: true distance [m], mean error [m], error variance [m²] (ddof 1), size."""

    distance: np.ndarray
    mean: np.ndarray
    var: np.ndarray
    n: np.ndarray


def _point_table(distance: np.ndarray, error: np.ndarray, groups: np.ndarray) -> _Points:
    _, compact = np.unique(groups, return_inverse=True)
    compact = compact.ravel()
    n = np.bincount(compact)
    first = np.zeros(n.size, dtype=np.int64)
    first[compact[::-1]] = np.arange(compact.size)[::-1]
    mean = np.bincount(compact, weights=error) / n
    centred = error - mean[compact]
    with np.errstate(invalid="ignore", divide="ignore"):
        var = np.bincount(compact, weights=centred * centred) / (n - 1)
    return _Points(distance[first], mean, np.where(n >= 2, var, np.nan), n)


def _sigma_bins(points: _Points, edges: tuple[float, ...], confidence: float, condition: str, source: str) -> tuple[SigmaBin, ...]:
    n_bins = len(edges) - 1
    index = np.clip(np.searchsorted(np.asarray(edges), points.distance, side="right") - 1, 0, n_bins - 1)
    repeated = points.n >= 2
    dof_each = np.where(repeated, points.n - 1, 0)
    squares = np.where(repeated, np.nan_to_num(points.var) * dof_each, 0.0)
    dof = np.bincount(index, weights=dof_each, minlength=n_bins).astype(int)
    sum_squares = np.bincount(index, weights=squares, minlength=n_bins)
    n_ranges = np.bincount(index, weights=points.n, minlength=n_bins).astype(int)
    n_points = np.bincount(index, minlength=n_bins)
    with_data = np.flatnonzero(dof > 0)
    if with_data.size == 0:
        raise InputError(
            "range", None,
            f"condition {condition!r}: no measurement point has two or more ranges; the repeatability σ "
            "needs repeated ranges at the same true distance",
            source,
        )
    bins = []
    for i in range(n_bins):
        if dof[i] > 0:
            variance = sum_squares[i] / dof[i]
            low, high = _chi2_interval(variance, int(dof[i]), confidence)
            estimate, filled = Estimate(math.sqrt(variance), math.sqrt(low), math.sqrt(high)), None
        else:
            # Nearest bin with data; on a tie the shorter-distance one (argmin takes the first).
            filled = int(with_data[np.argmin(np.abs(with_data - i))])
            donor = math.sqrt(sum_squares[filled] / dof[filled])
            estimate = Estimate(donor, float("nan"), float("nan"))
        bins.append(SigmaBin(edges[i], edges[i + 1], estimate, int(n_ranges[i]), int(n_points[i]), int(dof[i]), filled))
    return tuple(bins)


def fit_condition(
    measurements: RangeMeasurements,
    bin_edges: tuple[float, ...],
    *,
    condition: str = "all",
    confidence: float = DEFAULT_CONFIDENCE,
    outlier_threshold: float = DEFAULT_THRESHOLD,
    groups: np.ndarray | None = None,
) -> ConditionFit:
    """Fit bias, accuracy and per-bin repeatability to the ranges of one condition.

    Parameters
    ----------
    measurements : RangeMeasurements
        Ranges of this condition only.
    bin_edges : tuple of float
        σ bin edges [m], starting at 0, increasing.
    condition : str
        Label for the result and messages.
    confidence : float
        Confidence level of every interval [-].
    outlier_threshold : float
        Robust standard deviations beyond which a range is dropped [-].
    groups : (n,) int array, optional
        Measurement point of each range, when already known (subsets reuse their parent's);
        default ``measurements.group_ids()``.

    Returns
    -------
    ConditionFit

    Raises
    ------
    InputError
        Fewer than 3 measurement points or 2 distinct distances (no bias line with an
        interval), or no repeated ranges (no σ).
    """
    source = measurements.source
    groups = measurements.group_ids() if groups is None else np.unique(groups, return_inverse=True)[1].ravel()
    outliers = reject_outliers(measurements.error, groups, outlier_threshold)
    kept = measurements.subset(outliers.keep)
    points = _point_table(kept.true_distance, kept.error, groups[outliers.keep])
    n_points = points.n.size
    distances = points.distance
    if n_points < MIN_POINTS or np.unique(distances).size < 2:
        raise InputError(
            "true_distance", None,
            f"condition {condition!r}: ranges at {np.unique(distances).size} distinct true distance(s) "
            f"({n_points} measurement point(s)); the offset + scale bias fit needs at least {MIN_POINTS} "
            "points at 2 or more distances",
            source,
        )
    sigma_bins = _sigma_bins(points, bin_edges, confidence, condition, source)

    design = np.column_stack([np.ones(n_points), distances])
    means = points.mean
    coefficients, *_ = np.linalg.lstsq(design, means, rcond=None)
    residuals = means - design @ coefficients
    dof = n_points - 2
    scatter = float(residuals @ residuals / dof) if dof > 0 else float("nan")
    covariance = scatter * np.linalg.inv(design.T @ design) if dof > 0 else np.full((2, 2), np.nan)
    t = stats.t.ppf(0.5 + confidence / 2.0, dof) if dof > 0 else float("nan")
    half = t * np.sqrt(np.diag(covariance))
    offset = Estimate(float(coefficients[0]), float(coefficients[0] - half[0]), float(coefficients[0] + half[0]))
    scale = Estimate(float(coefficients[1]), float(coefficients[1] - half[1]), float(coefficients[1] + half[1]))

    # The repeatability noise left in each point mean, σ(d_g)² / n_g, is not accuracy.
    sigma_of_point = np.array([b.sigma.value for b in sigma_bins])[
        np.clip(np.searchsorted(np.asarray(bin_edges), distances, side="right") - 1, 0, len(sigma_bins) - 1)
    ]
    noise_of_means = float(np.mean(sigma_of_point**2 / points.n))
    low, high = _chi2_interval(scatter, dof, confidence)

    def half_width(variance: float) -> float:
        return math.sqrt(3.0 * max(variance - noise_of_means, 0.0)) if np.isfinite(variance) else float("nan")

    accuracy = Estimate(half_width(scatter), half_width(low), half_width(high))
    return ConditionFit(
        condition=condition,
        n_ranges=kept.size,
        n_points=n_points,
        outliers=outliers,
        bias_offset=offset,
        bias_scale=scale,
        bias_covariance=covariance,
        bias_dof=dof,
        accuracy=accuracy,
        sigma_bins=sigma_bins,
        distance_span=(float(distances.min()), float(distances.max())),
        confidence=confidence,
        point_residuals=residuals,
        noise_of_means=noise_of_means,
    )
