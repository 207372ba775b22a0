"""How few measurements are enough: refitting on random inspection-like subsets of growing size.

For each subset size N (ranges per condition) many random subsets are drawn (see
``_subsets``), each is calibrated exactly as the full data set, and the fitted values are
compared with the full-data fit. A parameter is *within tolerance* in a subset when

* σ: every σ bin that has repeated ranges in the full data is within ±``tolerance`` (relative);
* pooled σ: the σ pooled over all bins is within ±``tolerance`` (a device whose σ hardly
  changes with distance needs only this);
* A: the accuracy is within ±``tolerance`` (relative);
* bias: the fitted line is within ±``bias_tolerance`` [m] of the full-data line everywhere on
  the full data's distance span (a line: checking both ends suffices).

"From N ≥ X" is the smallest size tried at which, and at every larger size tried, at least a
fraction ``coverage`` of the subsets is within tolerance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

from anchorplan._errors import InputError
from anchorplan.calibration._calibrate import CalibrationResult
from anchorplan.calibration._fit import ConditionFit, fit_condition
from anchorplan.calibration._parameters import check_study_parameters
from anchorplan.calibration._subsets import draw_subset

POINT_LADDER = (3, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10000)
"""Measurement points per subset tried (times the burst length gives N); 3 points is the
fewest a bias line with an interval can be fitted to."""
PARAMETERS = ("bias_offset", "bias_scale", "accuracy", "sigma")
CRITERIA = ("sigma", "sigma_pooled", "accuracy", "bias")


@dataclass(frozen=True)
class Spread:
    """Distribution of one fitted parameter over the subsets of one size.

    Attributes
    ----------
    median, low, high : float
        Median and 5th / 95th percentiles of the fitted value (unit of the parameter).
    interval_width : float
        Median width of the parameter's own confidence interval (unit of the parameter).
    """

    median: float
    low: float
    high: float
    interval_width: float


@dataclass(frozen=True)
class SampleSizeRow:
    """All subsets of one size for one condition.

    Attributes
    ----------
    condition : str
    n_ranges : int
        Ranges per subset N.
    n_points : int
        Measurement points per subset.
    n_subsets : int
        Subsets fitted successfully.
    n_failed : int
        Subsets that could not be fitted (e.g. too few distinct distances).
    spreads : dict of str to Spread
        ``bias_offset`` [m], ``bias_scale`` [-], ``accuracy`` [m], ``sigma`` (pooled over bins) [m].
    within : dict of str to float
        Fraction of the subsets within tolerance per criterion (``sigma``, ``accuracy``, ``bias``).
    """

    condition: str
    n_ranges: int
    n_points: int
    n_subsets: int
    n_failed: int
    spreads: dict[str, Spread]
    within: dict[str, float]


@dataclass(frozen=True)
class SampleSizeStudy:
    """The sample-size table and its conclusions.

    Attributes
    ----------
    rows : tuple of SampleSizeRow
    reference : CalibrationResult
        The full-data calibration the subsets are compared with.
    tolerance : float
        Relative tolerance of σ and A [-].
    bias_tolerance : float
        Tolerance of the bias line [m].
    coverage : float
        Fraction of subsets that must be within tolerance [-].
    n_subsets : int
        Subsets drawn per size.
    repeats_per_point : int
        Burst length of the subsets [-].
    seed : int
    """

    rows: tuple[SampleSizeRow, ...]
    reference: CalibrationResult
    tolerance: float
    bias_tolerance: float
    coverage: float
    n_subsets: int
    repeats_per_point: int
    seed: int

    def minimum_size(self, condition: str, criterion: str) -> int | None:
        """Smallest N from which on ``criterion`` holds in ``coverage`` of subsets; None if never."""
        rows = sorted((r for r in self.rows if r.condition == condition), key=lambda r: r.n_ranges)
        answer = None
        for row in reversed(rows):
            if row.n_subsets > 0 and row.within[criterion] >= self.coverage:
                answer = row.n_ranges
            else:
                break
        return answer

    def conclusions(self) -> list[str]:
        """One sentence per condition and criterion, e.g. "σ within ±20 % … from N ≥ 200"."""
        lines = []
        share = f"{self.coverage:.0%} of {self.n_subsets} subsets"
        labels = {
            "sigma": f"σ (every bin) within ±{self.tolerance:.0%}",
            "sigma_pooled": f"σ (pooled over bins) within ±{self.tolerance:.0%}",
            "accuracy": f"A within ±{self.tolerance:.0%}",
            "bias": f"bias line within ±{self.bias_tolerance * 100:.0f} cm",
        }
        for condition in self.reference.fits:
            largest = max((r.n_ranges for r in self.rows if r.condition == condition), default=0)
            prefix = f"{condition}: " if self.reference.has_conditions else ""
            for criterion in CRITERIA:
                size = self.minimum_size(condition, criterion)
                if size is None:
                    lines.append(f"{prefix}{labels[criterion]} of the full-data fit: not reached up to N = {largest} ranges")
                else:
                    row = next(r for r in self.rows if r.condition == condition and r.n_ranges == size)
                    lines.append(
                        f"{prefix}{labels[criterion]} of the full-data fit (in {share}) from N ≥ {size} ranges "
                        f"({row.n_points} points × {size // max(row.n_points, 1)} consecutive ranges)"
                    )
        return lines

    def as_records(self) -> list[dict[str, float | int | str]]:
        """Flat rows for a CSV: one per (condition, N)."""
        records = []
        for row in self.rows:
            record: dict[str, float | int | str] = {
                "condition": row.condition,
                "n_ranges": row.n_ranges,
                "n_points": row.n_points,
                "n_subsets": row.n_subsets,
                "n_failed": row.n_failed,
            }
            for name, spread in row.spreads.items():
                record[f"{name}_median"] = spread.median
                record[f"{name}_p05"] = spread.low
                record[f"{name}_p95"] = spread.high
                record[f"{name}_interval_width"] = spread.interval_width
            for criterion, fraction in row.within.items():
                record[f"within_{criterion}"] = fraction
            records.append(record)
        return records


def _pooled_sigma(fit: ConditionFit) -> tuple[float, float]:
    """Pooled σ over bins with own data [m] and the width of its χ² interval [m]."""
    dof = np.array([b.dof for b in fit.sigma_bins], dtype=float)
    sigma = fit.sigma
    total = dof.sum()
    variance = float((dof * sigma**2).sum() / total)
    alpha = 1.0 - fit.confidence
    low = total * variance / stats.chi2.ppf(1.0 - alpha / 2.0, total)
    high = total * variance / stats.chi2.ppf(alpha / 2.0, total)
    return float(np.sqrt(variance)), float(np.sqrt(high) - np.sqrt(low))


def _values(fit: ConditionFit) -> dict[str, tuple[float, float]]:
    """Parameter → (value, interval width)."""
    return {
        "bias_offset": (fit.bias_offset.value, fit.bias_offset.high - fit.bias_offset.low),
        "bias_scale": (fit.bias_scale.value, fit.bias_scale.high - fit.bias_scale.low),
        "accuracy": (fit.accuracy.value, fit.accuracy.high - fit.accuracy.low),
        "sigma": _pooled_sigma(fit),
    }


def _within(fit: ConditionFit, reference: ConditionFit, tolerance: float, bias_tolerance: float) -> dict[str, bool]:
    own = np.array([b.dof > 0 for b in reference.sigma_bins])
    # A reference bin with σ = 0 (quantised ranges that never moved) gives 0/0 = NaN: not within.
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = fit.sigma[own] / reference.sigma[own]
    span = np.asarray(reference.distance_span)
    bias_gap = np.abs(fit.bias_at(span) - reference.bias_at(span)).max()
    if reference.accuracy.value > 0:
        accuracy_ok = abs(fit.accuracy.value / reference.accuracy.value - 1.0) <= tolerance
    else:  # a reference without accuracy spread: any subset value is judged on the bias scale
        accuracy_ok = fit.accuracy.value <= bias_tolerance
    reference_pooled = _pooled_sigma(reference)[0]  # > 0: calibrate_device refuses σ = 0 everywhere
    pooled_ratio = _pooled_sigma(fit)[0] / reference_pooled if reference_pooled > 0 else float("nan")
    return {
        "sigma": bool(np.all(np.abs(ratio - 1.0) <= tolerance)),
        "sigma_pooled": bool(abs(pooled_ratio - 1.0) <= tolerance),
        "accuracy": bool(accuracy_ok),
        "bias": bool(bias_gap <= bias_tolerance),
    }


def _spread(values: np.ndarray, widths: np.ndarray) -> Spread:
    if values.size == 0:
        nan = float("nan")
        return Spread(nan, nan, nan, nan)
    low, median, high = np.nanpercentile(values, [5.0, 50.0, 95.0])
    finite_widths = widths[np.isfinite(widths)]
    return Spread(float(median), float(low), float(high), float(np.median(finite_widths)) if finite_widths.size else float("nan"))


def sample_size_study(
    reference: CalibrationResult,
    *,
    largest: int | None = None,
    n_subsets: int = 50,
    repeats_per_point: int = 10,
    tolerance: float = 0.2,
    bias_tolerance: float = 0.02,
    coverage: float = 0.9,
    seed: int = 0,
    outlier_threshold: float | None = None,
) -> SampleSizeStudy:
    """Refit random subsets of growing size and compare them with ``reference``.

    Parameters
    ----------
    reference : CalibrationResult
        Calibration on all the data (not on a subset).
    largest : int, optional
        Largest N tried per condition [ranges]; default all the ranges of the condition.
    n_subsets : int
        Subsets per size.
    repeats_per_point : int
        Consecutive ranges taken at each chosen point.
    tolerance : float
        Relative tolerance of σ and A [-].
    bias_tolerance : float
        Tolerance of the bias line [m].
    coverage : float
        Fraction of subsets that must be within tolerance [-].
    seed : int
        Seed of the subset draws.
    outlier_threshold : float, optional
        Outlier rule of the refits; default the reference's.

    Returns
    -------
    SampleSizeStudy

    Raises
    ------
    InputError
        A parameter out of its limits (``calibration._parameters``); ``largest`` is named
        ``max_samples``.
    """
    check_study_parameters(
        largest=largest, n_subsets=n_subsets, repeats_per_point=repeats_per_point, tolerance=tolerance,
        bias_tolerance=bias_tolerance, coverage=coverage, seed=seed, outlier_threshold=outlier_threshold,
    )
    if reference.subset is not None:
        raise ValueError("the reference must be a calibration on all the data, not on a subset")
    data, groups = reference.measurements, reference.groups
    rng = np.random.default_rng(seed)
    rows = []
    for condition, ref_fit in reference.fits.items():
        mask = data.condition == condition
        subset_data, subset_groups = data.subset(mask), groups[mask]
        total = int(mask.sum())
        cap = total if largest is None else min(largest, total)
        sizes = sorted({p * repeats_per_point for p in POINT_LADDER if p * repeats_per_point < cap} | {cap})
        threshold = ref_fit.outliers.threshold if outlier_threshold is None else outlier_threshold
        for size in sizes:
            collected: dict[str, list[tuple[float, float]]] = {p: [] for p in PARAMETERS}
            passed = {c: 0 for c in CRITERIA}
            failed = 0
            n_points = 0
            for _ in range(n_subsets):
                rows_index = draw_subset(subset_groups, size, repeats_per_point, rng)
                try:
                    fit = fit_condition(
                        subset_data.subset(rows_index), reference.bin_edges, condition=condition,
                        confidence=ref_fit.confidence, outlier_threshold=threshold, groups=subset_groups[rows_index],
                    )
                except InputError:
                    failed += 1
                    continue
                n_points = fit.n_points
                for name, value in _values(fit).items():
                    collected[name].append(value)
                for criterion, ok in _within(fit, ref_fit, tolerance, bias_tolerance).items():
                    passed[criterion] += ok
            done = n_subsets - failed
            spreads = {
                name: _spread(np.array([v for v, _ in pairs]), np.array([w for _, w in pairs]))
                for name, pairs in collected.items()
            }
            within = {c: (passed[c] / done if done else 0.0) for c in CRITERIA}
            rows.append(SampleSizeRow(condition, size, n_points, done, failed, spreads, within))
    return SampleSizeStudy(tuple(rows), reference, tolerance, bias_tolerance, coverage, n_subsets, repeats_per_point, seed)
