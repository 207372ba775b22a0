"""``calibrate_device``: a device model (one per condition) fitted from measured ranges."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from anchorplan._errors import InputError
from anchorplan.calibration._fit import (
    DEFAULT_BIN_WIDTH,
    DEFAULT_CONFIDENCE,
    ConditionFit,
    default_bin_edges,
    fit_condition,
)
from anchorplan.calibration._measurements import RangeMeasurements, read_range_measurements
from anchorplan.calibration._outliers import DEFAULT_THRESHOLD
from anchorplan.calibration._parameters import check_bin_edges, check_fit_parameters
from anchorplan.calibration._subsets import DEFAULT_REPEATS_PER_POINT, draw_subset
from anchorplan.models._device import DeviceModel


@dataclass(frozen=True)
class CalibrationResult:
    """A calibration: one :class:`ConditionFit` per condition and the device models they make.

    Attributes
    ----------
    name : str
        Device name; per-condition devices are called ``"{name}-{condition}"``.
    fits : dict of str to ConditionFit
        Fits by condition, in order of first appearance in the data.
    has_conditions : bool
        Whether the data had a condition column (the device file then holds ``conditions``).
    bin_edges : tuple of float
        σ bin edges [m].
    measurements : RangeMeasurements
        The ranges the fits used (the subset, when ``max_samples`` was given).
    subset : dict or None
        ``{"max_samples": N, "repeats_per_point": m, "seed": s}`` when fitted on a random subset.
    """

    name: str
    fits: dict[str, ConditionFit]
    has_conditions: bool
    bin_edges: tuple[float, ...]
    measurements: RangeMeasurements
    subset: dict[str, int] | None = None
    groups: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64), repr=False)

    def device_name(self, condition: str) -> str:
        """Name of the device model of ``condition``."""
        return f"{self.name}-{condition}" if self.has_conditions else self.name

    def device(self, condition: str | None = None) -> DeviceModel:
        """The fitted :class:`DeviceModel` of ``condition`` (the only one when omitted)."""
        if condition is None:
            if len(self.fits) > 1:
                raise InputError("condition", None, f"several conditions were fitted ({', '.join(self.fits)}); name one")
            condition = next(iter(self.fits))
        if condition not in self.fits:
            raise InputError("condition", condition, f"not calibrated; calibrated: {', '.join(self.fits)}")
        fit = self.fits[condition]
        return DeviceModel(
            name=self.device_name(condition),
            description=f"Calibrated from {fit.n_ranges} measured ranges"
            + (f" ({condition})" if self.has_conditions else "")
            + f" at {fit.n_points} measurement points, {fit.distance_span[0]:.2f}–{fit.distance_span[1]:.2f} m.",
            accuracy=fit.accuracy.value,
            sigma_bin_edges=fit.bin_edges,
            sigma=tuple(float(s) for s in fit.sigma),
            bias_offset=fit.bias_offset.value,
            bias_scale=fit.bias_scale.value,
            accuracy_samples=fit.accuracy_samples or None,
            source=f"anchorplan calibrate {Path(self.measurements.source).name}".strip(),
            calibration=self.report(condition),
        )

    def report(self, condition: str) -> dict[str, Any]:
        """The fit report stored in the device file's ``calibration`` field (plain YAML types)."""
        fit = self.fits[condition]
        report: dict[str, Any] = {
            "data": str(self.measurements.source),
            "condition": condition,
            "n_ranges": fit.n_ranges,
            "n_points": fit.n_points,
            "distance_span": [fit.distance_span[0], fit.distance_span[1]],
            "confidence": fit.confidence,
            "bias_offset": fit.bias_offset.as_dict(),
            "bias_scale": fit.bias_scale.as_dict(),
            "accuracy": fit.accuracy.as_dict(),
            "accuracy_distribution": fit.accuracy_fit.as_dict(),
            "sigma": [
                {
                    "bin": [b.low, b.high],
                    **b.sigma.as_dict(),
                    "n_ranges": b.n_ranges,
                    "n_points": b.n_points,
                    "dof": b.dof,
                    "filled_from_bin": b.filled_from_bin,
                }
                for b in fit.sigma_bins
            ],
            "outliers": {
                "dropped": fit.outliers.n_dropped,
                "of": int(fit.outliers.keep.size),
                "rule": fit.outliers.reason,
            },
        }
        dropped = self.measurements.dropped
        if dropped is not None:
            report["invalid_ranges"] = dropped.as_dict(condition if self.has_conditions else None)
        if self.subset is not None:
            report["subset"] = dict(self.subset)
        return report

    def device_file_data(self) -> dict[str, Any]:
        """What ``anchorplan calibrate`` writes: one device, or ``{"conditions": {...}}``."""
        def plain(condition: str) -> dict[str, Any]:
            return self.device(condition).model_dump(mode="json")

        if self.has_conditions:
            return {"conditions": {condition: plain(condition) for condition in self.fits}}
        return plain(next(iter(self.fits)))


def _parse_edges(bin_edges: tuple[float, ...] | None, measurements: RangeMeasurements) -> tuple[float, ...]:
    if bin_edges is None:
        return default_bin_edges(float(measurements.true_distance.max()), DEFAULT_BIN_WIDTH)
    return check_bin_edges("bin_edges", tuple(bin_edges))


def _refuse_no_spread(fits: dict[str, ConditionFit], source: str) -> None:
    """σ = 0 in every bin means exact or copied ranges: no noise model can be fitted to them."""
    for condition, fit in fits.items():
        if not any(b.dof > 0 and b.sigma.value > 0.0 for b in fit.sigma_bins):
            raise InputError(
                "column 'range'", None,
                f"condition {condition!r}: the repeated ranges of every measurement point are identical "
                "(σ = 0 in every bin): exact or copied ranges cannot calibrate the repeatability σ",
                source,
            )


def calibrate_device(
    measurements: RangeMeasurements | str | Path,
    *,
    name: str = "calibrated-device",
    bin_edges: tuple[float, ...] | None = None,
    confidence: float = DEFAULT_CONFIDENCE,
    outlier_threshold: float = DEFAULT_THRESHOLD,
    max_samples: int | None = None,
    repeats_per_point: int = DEFAULT_REPEATS_PER_POINT,
    seed: int = 0,
) -> CalibrationResult:
    """Fit bias, accuracy and repeatability to measured ranges, per condition.

    Parameters
    ----------
    measurements : RangeMeasurements, str or Path
        The ranges, or a CSV file (``true_distance``, ``range`` [m], optional ``anchor``,
        ``condition``).
    name : str
        Device name.
    bin_edges : tuple of float, optional
        σ bin edges [m]; default 5-m bins from 0 past the largest true distance.
    confidence : float
        Confidence level of every interval [-].
    outlier_threshold : float
        Robust standard deviations beyond which a range is dropped [-] (see ``_outliers``).
    max_samples : int, optional
        Fit only a random subset of this many ranges per condition, drawn like a quick
        inspection (``repeats_per_point`` consecutive ranges at each of N / m points).
    repeats_per_point : int
        Burst length m of the subsets [-].
    seed : int
        Seed of the subset draw.

    Returns
    -------
    CalibrationResult

    Raises
    ------
    InputError
        A parameter out of its limits (``calibration._parameters``; the field is the
        parameter's name), ``max_samples`` above the ranges of every condition, unusable data
        (too few points or distances, no repeated ranges, σ = 0 everywhere).
    """
    check_fit_parameters(
        bin_edges=bin_edges, confidence=confidence, outlier_threshold=outlier_threshold,
        max_samples=max_samples, repeats_per_point=repeats_per_point, seed=seed,
    )
    data = measurements if isinstance(measurements, RangeMeasurements) else read_range_measurements(measurements)
    if data.size == 0:
        raise InputError("file", None, "has no ranges", data.source)
    edges = _parse_edges(bin_edges, data)
    groups = data.group_ids()
    subset_info = None
    if max_samples is not None:
        largest = max(int((data.condition == c).sum()) for c in data.conditions)
        if max_samples > largest:
            raise InputError(
                "max_samples", max_samples,
                f"exceeds the {largest} ranges of the largest condition; leave it out to fit all ranges",
            )
        rng = np.random.default_rng(seed)
        rows = [
            np.flatnonzero(data.condition == c)[draw_subset(groups[data.condition == c], max_samples, repeats_per_point, rng)]
            for c in data.conditions
        ]
        chosen = np.sort(np.concatenate(rows))
        data, groups = data.subset(chosen), groups[chosen]
        subset_info = {"max_samples": int(max_samples), "repeats_per_point": int(repeats_per_point), "seed": int(seed)}
    fits = {}
    for condition in data.conditions:
        mask = data.condition == condition
        fits[condition] = fit_condition(
            data.subset(mask), edges, condition=condition, confidence=confidence,
            outlier_threshold=outlier_threshold, groups=groups[mask],
        )
    _refuse_no_spread(fits, data.source)
    return CalibrationResult(name, fits, data.has_conditions, edges, data, subset_info, groups)
