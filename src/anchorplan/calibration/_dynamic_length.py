"""How much of a run is enough: motion-term intervals against the length of run used.

For each duration D the run (or the runs, fitted together, :func:`~._dynamic.combine_runs`) is
cut into consecutive, non-overlapping windows of D seconds of ranges taken in motion (at most
``max_windows`` of them, spread over the run); every window is fitted on its own, with its own
block-bootstrap intervals. A row reports, per motion term, the median interval width and the
share of windows whose estimate lies within tolerance of the full-data fit; "enough from D" is
the shortest duration from which on that share is at least ``coverage``. Tolerances: latency
± ``latency_tolerance`` [s]; σ_in_motion, outlier probability and correlation time within
± ``tolerance`` (relative).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from anchorplan.calibration._dynamic import DEFAULT_LATENCY_GRID, DEFAULT_MIN_SPEED, MotionFit, fit_motion
from anchorplan.calibration._dynamic_runs import RunRanges, combine_runs
from anchorplan.models._device import DeviceModel

DEFAULT_DURATIONS = (15.0, 30.0, 60.0, 120.0)
"""Window durations [s] of the study (the full run is the reference)."""
TERMS = ("latency", "sigma_in_motion", "outlier_probability", "correlation_time")
"""Motion terms judged."""


@dataclass(frozen=True)
class RunLengthRow:
    """One duration of the study.

    Attributes
    ----------
    duration : float [s]
    n_windows : int
    median_width : dict of str to float
        Median interval width per term (same unit as the term).
    within : dict of str to float
        Share [-] of windows within tolerance of the full-data fit, per term.
    """

    duration: float
    n_windows: int
    median_width: dict[str, float]
    within: dict[str, float]


@dataclass(frozen=True)
class RunLengthStudy:
    """Rows by duration, the reference fit, and the criteria."""

    rows: tuple[RunLengthRow, ...]
    reference: MotionFit
    latency_tolerance: float
    tolerance: float
    coverage: float

    def enough(self, term: str) -> float | None:
        """Shortest duration [s] from which on every row has ``within[term] ≥ coverage``; None: never."""
        found = None
        for row in sorted(self.rows, key=lambda r: r.duration, reverse=True):
            if row.within[term] >= self.coverage:
                found = row.duration
            else:
                break
        return found

    def conclusions(self) -> list[str]:
        """One sentence per term."""
        labels = {
            "latency": f"latency within ±{self.latency_tolerance * 1000:.0f} ms",
            "sigma_in_motion": f"σ in motion within ±{self.tolerance:.0%}",
            "outlier_probability": f"outlier probability within ±{self.tolerance:.0%}",
            "correlation_time": f"correlation time within ±{self.tolerance:.0%}",
        }
        lines = []
        for term in TERMS:
            duration = self.enough(term)
            longest = max((r.duration for r in self.rows), default=0.0)
            if duration is None:
                lines.append(f"{labels[term]} of the full-run fit: not reached with windows up to {longest:g} s")
            else:
                lines.append(f"{labels[term]} of the full-run fit (in {self.coverage:.0%} of the windows) from {duration:g} s of ranges in motion")
        return lines

    def as_records(self) -> list[dict[str, float | int | str]]:
        """One record per duration and term (for a CSV)."""
        return [
            {"duration": r.duration, "n_windows": r.n_windows, "term": term,
             "median_interval_width": r.median_width[term], "within_tolerance": r.within[term]}
            for r in self.rows for term in TERMS
        ]


def _value(fit: MotionFit, term: str) -> tuple[float, float]:
    estimate = getattr(fit, term)
    return estimate.value, estimate.high - estimate.low


def _close(term: str, value: float, reference: float, latency_tolerance: float, tolerance: float) -> bool:
    if not np.isfinite(value) or not np.isfinite(reference):
        return bool(value == reference)
    if term == "latency":
        return abs(value - reference) <= latency_tolerance
    return abs(value - reference) <= tolerance * abs(reference)


def run_length_study(
    runs: RunRanges | list[RunRanges],
    device: DeviceModel,
    reference: MotionFit,
    *,
    durations: tuple[float, ...] = DEFAULT_DURATIONS,
    max_windows: int = 6,
    n_replicates: int = 50,
    latency_tolerance: float = 0.02,
    tolerance: float = 0.3,
    coverage: float = 0.9,
    min_speed: float = DEFAULT_MIN_SPEED,
    latency_grid: tuple[float, float, float] = DEFAULT_LATENCY_GRID,
    tails: str = "both",
    bias_mode: str = "per-pair",
    seed: int = 0,
) -> RunLengthStudy:
    """Fit windows of each duration [s] and compare them with ``reference`` (the full-data fit).

    Windows shorter than the run's update interval times 20 ranges, or with fewer than 20
    ranges in motion, are skipped. Durations longer than the data are left out.
    """
    data = combine_runs([runs] if isinstance(runs, RunRanges) else list(runs), latency_grid[:2])
    moving = data.speed() >= min_speed
    time = data.time[moving]
    rows = []
    for duration in durations:
        # Windows in "time in motion": consecutive moving ranges summing to D seconds of record.
        elapsed = np.concatenate([[0.0], np.cumsum(np.minimum(np.diff(time), 1.0))])
        n_possible = int(elapsed[-1] // duration)
        if n_possible < 1:
            continue
        picks = np.unique(np.linspace(0, n_possible - 1, min(max_windows, n_possible)).round().astype(int))
        fits = []
        for i in picks:
            inside = (elapsed >= i * duration) & (elapsed < (i + 1) * duration)
            if inside.sum() < 20:
                continue
            index = np.flatnonzero(moving)[inside]
            keep = np.zeros(data.time.size, dtype=bool)
            keep[index] = True
            window = data.select(keep)
            fits.append(fit_motion(window, device, n_replicates=n_replicates, min_speed=min_speed,
                                   latency_grid=latency_grid, tails=tails, bias_mode=bias_mode, seed=seed + int(i)))
        if not fits:
            continue
        widths, within = {}, {}
        for term in TERMS:
            pairs = [_value(f, term) for f in fits]
            ref = getattr(reference, term).value
            widths[term] = float(np.nanmedian([w for _, w in pairs])) if any(np.isfinite(w) for _, w in pairs) else float("nan")
            within[term] = float(np.mean([_close(term, v, ref, latency_tolerance, tolerance) for v, _ in pairs]))
        rows.append(RunLengthRow(float(duration), len(fits), widths, within))
    return RunLengthStudy(tuple(rows), reference, latency_tolerance, tolerance, coverage)
