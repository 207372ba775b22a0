"""Straight path segments: line fits of measured and simulated trajectories (paper Fig. 8).

Along a segment from S to E (horizontal plane), each estimated position p is written as
along-track ``s = (p − S)·u`` and cross-track ``c = (p − S)·n`` [m], with u the unit direction
and n = u rotated by +90°. A straight line c = α + β s is fitted by ordinary least squares to
the measured estimates and, separately, to the simulated ones (the same treatment for both).

The band allows for serially correlated residuals. Consecutive epochs' errors along a path
are not independent (systematic ranging errors persist for seconds), and the textbook OLS
band, which assumes they are, is then far too narrow. The residuals r_1 … r_n of the fit, in
the order given (time order), are taken as an AR(1) process: ρ₁ = Σ r_i r_{i+1} / Σ r_i², the
lag-1 autocorrelation, clipped to [0, 0.99], gives the effective sample size
n_eff = n (1 − ρ₁)/(1 + ρ₁). The variance of the fitted line is scaled by n / n_eff (for AR(1)
errors and a regressor that, like s along a path, is itself smooth in time, this is the large-
sample inflation of both the mean and the slope variance), and the t quantile uses
n_eff − 2 degrees of freedom (at least 1). The band of each line at confidence level γ is

    h(s) = t_{ν,(1+γ)/2} · ŝ · √(n/n_eff) · √(1/n + (s − s̄)²/Sₛₛ),   ν = max(n_eff − 2, 1),

with ŝ the residual standard deviation (ddof 2). For independent residuals ρ₁ ≈ 0, n_eff ≈ n
and h is the textbook band; ``fit_line(..., serial_correlation=False)`` gives exactly that.

On a grid of s over the stretch both fits cover, E_n(s) = |c_meas(s) − c_sim(s)| /
√(h_meas(s)² + h_sim(s)²) with h the band half-widths; the path is compatible when the
largest E_n is ≤ 1 (and the bands overlap everywhere when |Δc| ≤ h_meas + h_sim).

Which epochs belong to a path: those inside its time window (when given) whose *true*
position projects onto the segment (0 ≤ s ≤ length) within ``corridor`` of its line, and
that are not waypoint epochs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

GRID_POINTS = 101
MIN_FIT_POINTS = 3


def path_frame(start: np.ndarray, end: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Unit along-track and cross-track directions (2,) and the horizontal length [m]."""
    direction = np.asarray(end, float)[:2] - np.asarray(start, float)[:2]
    length = float(np.linalg.norm(direction))
    if length == 0.0:
        raise ValueError("a path needs distinct start and end points (horizontally)")
    along = direction / length
    return along, np.array([-along[1], along[0]]), length


def path_coordinates(points: np.ndarray, start: np.ndarray, end: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Along-track s and cross-track c [m] of points (N, 3) relative to the segment."""
    along, across, _ = path_frame(start, end)
    offset = np.asarray(points, float)[..., :2] - np.asarray(start, float)[:2]
    return offset @ along, offset @ across


def path_members(
    truth: np.ndarray,
    time: np.ndarray,
    start: np.ndarray,
    end: np.ndarray,
    corridor: float,
    start_time: float | None = None,
    end_time: float | None = None,
) -> np.ndarray:
    """Epochs on the path (E,) bool, judged by their true positions and times."""
    s, c = path_coordinates(truth, start, end)
    _, _, length = path_frame(start, end)
    member = (s >= 0.0) & (s <= length) & (np.abs(c) <= corridor)
    if start_time is not None:
        member &= time >= start_time
    if end_time is not None:
        member &= time <= end_time
    return member


@dataclass(frozen=True)
class LineFit:
    """A straight-line fit c = intercept + slope · s of cross-track on along-track.

    Attributes
    ----------
    n : int
        Points fitted.
    intercept : float
        α [m].
    slope : float
        β [-].
    residual_std : float
        ŝ [m] (ddof 2).
    autocorrelation : float
        ρ₁, lag-1 autocorrelation of the residuals in the order fitted, clipped to [0, 0.99] [-]
        (0 without the serial-correlation correction).
    n_effective : float
        n (1 − ρ₁)/(1 + ρ₁), the effective number of independent points [-].
    s_mean, s_min, s_max : float
        Mean, smallest and largest along-track coordinate [m].
    sxx : float
        Σ (s − s̄)² [m²].
    confidence : float
        Level of the band [-].
    """

    n: int
    intercept: float
    slope: float
    residual_std: float
    s_mean: float
    s_min: float
    s_max: float
    sxx: float
    confidence: float
    autocorrelation: float = 0.0
    n_effective: float | None = None

    def __post_init__(self) -> None:
        if self.n_effective is None:
            object.__setattr__(self, "n_effective", float(self.n))

    def predict(self, s: np.ndarray) -> np.ndarray:
        """Fitted cross-track position [m] at along-track ``s`` [m]."""
        return self.intercept + self.slope * np.asarray(s, float)

    def band(self, s: np.ndarray) -> np.ndarray:
        """Half-width [m] of the confidence band of the line at ``s`` [m].

        ``t_{ν,(1+γ)/2} · ŝ · √(n/n_eff) · √(1/n + (s − s̄)²/Sₛₛ)``, ν = max(n_eff − 2, 1)
        (the module docstring says why).
        """
        s = np.asarray(s, float)
        n_eff = float(self.n_effective)
        t = stats.t.ppf(0.5 + self.confidence / 2.0, max(n_eff - 2.0, 1.0))
        inflation = np.sqrt(self.n / n_eff)
        return t * self.residual_std * inflation * np.sqrt(1.0 / self.n + (s - self.s_mean) ** 2 / self.sxx)

    def as_dict(self) -> dict[str, float | int]:
        """Plain types for JSON."""
        return {
            "n": self.n, "intercept": self.intercept, "slope": self.slope, "residual_std": self.residual_std,
            "autocorrelation": self.autocorrelation, "n_effective": self.n_effective,
            "along_track_span": [self.s_min, self.s_max], "confidence": self.confidence,
        }


MAX_AUTOCORRELATION = 0.99
"""Upper clip of the residuals' lag-1 autocorrelation ρ₁ (n_eff ≥ n/199)."""


def lag1_autocorrelation(residual: np.ndarray) -> float:
    """ρ₁ = Σ r_i r_{i+1} / Σ r_i² of residuals (n,) in their order, clipped to [0, 0.99]."""
    residual = np.asarray(residual, float)
    denominator = float(residual @ residual)
    if residual.size < 2 or denominator <= 0.0:
        return 0.0
    rho = float(residual[:-1] @ residual[1:]) / denominator
    return float(np.clip(rho, 0.0, MAX_AUTOCORRELATION))


def effective_sample_size(n: int, rho: float) -> float:
    """n (1 − ρ)/(1 + ρ): independent points worth n AR(1) points of lag-1 correlation ρ."""
    return float(n * (1.0 - rho) / (1.0 + rho))


def fit_line(s: np.ndarray, c: np.ndarray, confidence: float, serial_correlation: bool = True) -> LineFit | None:
    """OLS line through (s, c) [m]; None with fewer than 3 finite points or no spread in s.

    The points must be in time order: with ``serial_correlation`` (default) the band is widened
    by the AR(1) effective sample size of the residuals in that order (module docstring);
    without, it is the textbook band for independent residuals.
    """
    finite = np.isfinite(s) & np.isfinite(c)
    s, c = s[finite], c[finite]
    if s.size < MIN_FIT_POINTS:
        return None
    s_mean = float(s.mean())
    sxx = float(((s - s_mean) ** 2).sum())
    if sxx <= 0.0:
        return None
    slope = float(((s - s_mean) * (c - c.mean())).sum() / sxx)
    intercept = float(c.mean() - slope * s_mean)
    residual = c - (intercept + slope * s)
    residual_std = float(np.sqrt((residual @ residual) / (s.size - 2)))
    rho = lag1_autocorrelation(residual) if serial_correlation else 0.0
    return LineFit(
        int(s.size), intercept, slope, residual_std, s_mean, float(s.min()), float(s.max()), sxx, confidence,
        rho, effective_sample_size(int(s.size), rho),
    )


@dataclass(frozen=True)
class RunsLineFit(LineFit):
    """The line of R ≥ 2 simulated runs of a path: their mean line and the spread of their lines.

    Each run r is fitted alone (:func:`fit_line`), c_r(s) = α_r + β_r s; the line is
    c̄(s) = ᾱ + β̄ s, and its band is the prediction interval of *one* run's line,

        h(s) = t_{R−1,(1+γ)/2} · sd_r(c_r(s)) · √(1 + 1/R),

    which holds everything a single run's line varies by: its own noise and the accuracy
    offsets drawn once per run. The other fields are run 0's (n, residual_std, ρ₁, n_eff) or
    span what every run covers (s_min, s_max).
    """

    runs: int = 0
    intercepts: tuple[float, ...] = ()
    slopes: tuple[float, ...] = ()

    def band(self, s: np.ndarray) -> np.ndarray:
        """Half-width [m] of the prediction interval of one run's line at ``s`` [m]."""
        s = np.asarray(s, float)
        lines = np.asarray(self.intercepts)[:, None] + np.asarray(self.slopes)[:, None] * s.ravel()[None, :]
        t = stats.t.ppf(0.5 + self.confidence / 2.0, self.runs - 1)
        return (t * lines.std(axis=0, ddof=1) * np.sqrt(1.0 + 1.0 / self.runs)).reshape(s.shape)

    def as_dict(self) -> dict[str, float | int]:
        """Plain types for JSON: run 0's fit, the mean line, and the runs' spread of intercepts and slopes."""
        out = super().as_dict()
        out.update({"runs": self.runs, "intercept_spread": float(np.std(self.intercepts, ddof=1)),
                    "slope_spread": float(np.std(self.slopes, ddof=1))})
        return out


def fit_runs(s: np.ndarray, c: np.ndarray, confidence: float) -> LineFit | None:
    """:class:`RunsLineFit` of R runs' points, s and c (R, N) [m] in time order; None if < 2 runs fit.

    With one run (R = 1) it is that run's :func:`fit_line`.
    """
    fits = [fit_line(s_r, c_r, confidence) for s_r, c_r in zip(s, c)]
    if len(fits) == 1:
        return fits[0]
    fits = [f for f in fits if f is not None]
    if len(fits) < 2:
        return None
    first = fits[0]
    intercepts = tuple(f.intercept for f in fits)
    slopes = tuple(f.slope for f in fits)
    return RunsLineFit(
        first.n, float(np.mean(intercepts)), float(np.mean(slopes)), first.residual_std, first.s_mean,
        max(f.s_min for f in fits), min(f.s_max for f in fits), first.sxx, confidence,
        first.autocorrelation, first.n_effective, len(fits), intercepts, slopes,
    )


@dataclass(frozen=True)
class PathComparison:
    """Measured against simulated line fit on one path segment.

    Attributes
    ----------
    name : str
    start, end : tuple of float
        Segment ends [m].
    length : float
        Horizontal length [m].
    measured, simulated, truth : LineFit or None
        Fits of the estimates and of the true positions of the path's epochs.
    grid : (G,) array
        Along-track positions of the comparison [m].
    normalized_error : (G,) array
        E_n along the grid [-] (empty for a prediction).
    max_normalized_error : float or None
    compatible : bool or None
    bands_overlap : bool or None
    """

    name: str
    start: tuple[float, float, float]
    end: tuple[float, float, float]
    length: float
    measured: LineFit | None
    simulated: LineFit | None
    truth: LineFit | None
    grid: np.ndarray
    normalized_error: np.ndarray
    max_normalized_error: float | None
    compatible: bool | None
    bands_overlap: bool | None

    def as_dict(self) -> dict:
        """Plain types for JSON (the grid values go to the CSV)."""
        def fit(line: LineFit | None) -> dict | None:
            return None if line is None else line.as_dict()

        return {
            "name": self.name, "start": list(self.start), "end": list(self.end), "length": self.length,
            "measured": fit(self.measured), "simulated": fit(self.simulated), "truth": fit(self.truth),
            "max_normalized_error": self.max_normalized_error, "compatible": self.compatible,
            "bands_overlap": self.bands_overlap,
        }


def compare_path(
    name: str,
    start: np.ndarray,
    end: np.ndarray,
    measured: np.ndarray | None,
    simulated: np.ndarray,
    truth: np.ndarray,
    confidence: float,
) -> PathComparison:
    """Fit and compare the path's measured and simulated estimates [m], in time order.

    ``measured`` and ``truth`` are (N, 3); ``simulated`` is (N, 3) for one run or (R, N, 3) for R
    runs. With R ≥ 2 the simulated band is the prediction interval of one run's line
    (:class:`RunsLineFit`), which already holds a run's own noise, so E_n = |Δc| / h_sim;
    otherwise E_n = |Δc| / √(h_meas² + h_sim²).
    """
    _, _, length = path_frame(start, end)

    def fit(points: np.ndarray | None) -> LineFit | None:
        if points is None:
            return None
        return fit_line(*path_coordinates(points, start, end), confidence)

    simulated = np.asarray(simulated, float)
    measured_fit, truth_fit = fit(measured), fit(truth)
    simulated_fit = fit(simulated) if simulated.ndim == 2 else fit_runs(*path_coordinates(simulated, start, end), confidence)
    ends = (tuple(float(v) for v in start), tuple(float(v) for v in end))
    if measured_fit is None or simulated_fit is None:
        grid = np.linspace(0.0, length, GRID_POINTS)
        return PathComparison(name, *ends, length, measured_fit, simulated_fit, truth_fit, grid, np.zeros(0), None, None, None)
    low = max(measured_fit.s_min, simulated_fit.s_min)
    high = min(measured_fit.s_max, simulated_fit.s_max)
    grid = np.linspace(low, high, GRID_POINTS) if high > low else np.array([0.5 * (low + high)])
    gap = np.abs(measured_fit.predict(grid) - simulated_fit.predict(grid))
    h_measured, h_simulated = measured_fit.band(grid), simulated_fit.band(grid)
    en = gap / (h_simulated if isinstance(simulated_fit, RunsLineFit) else np.hypot(h_measured, h_simulated))
    worst = float(en.max())
    return PathComparison(
        name, *ends, length, measured_fit, simulated_fit, truth_fit, grid, en,
        worst, bool(worst <= 1.0), bool(np.all(gap <= h_measured + h_simulated)),
    )
