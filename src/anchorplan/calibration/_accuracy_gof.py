"""Which accuracy distribution fits: goodness of fit of the point means about the bias line.

The point means ē_g scatter about the fitted bias line by the accuracy term u plus the
repeatability left in a mean, ε̄_g ~ N(0, s²) with s² = mean(σ(d_g)² / n_g). The residuals
x_g = ē_g − (offset + scale·d_g) are tested (one-sample Kolmogorov–Smirnov) against the two
parametric choices of ``DeviceModel.accuracy_distribution``, each with the fitted A:

* 'uniform': u ~ U(−A, A), so x ~ U(−A, A) ⊛ N(0, s²), with CDF
  F(x) = [G(x + A) − G(x − A)] / (2A),  G(y) = y·Φ(y/s) + s·φ(y/s)
  (for s = 0 the plain uniform CDF);
* 'normal': u ~ N(0, A²/3), so x ~ N(0, A²/3 + s²).

A and the bias line are fitted on the same points, so the p-values are conservative (too high,
as in Lilliefors' correction); a small p-value is still evidence against that distribution.
'empirical' resamples the residuals themselves (``accuracy_samples``), so it fits by
construction; it is recommended when both parametric choices are rejected.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

#: Significance level below which a distribution is said not to fit [-].
REJECT_BELOW = 0.05


def uniform_plus_normal_cdf(x: np.ndarray, half_width: float, noise: float) -> np.ndarray:
    """CDF of U(−A, A) + N(0, s²) at ``x`` [m] (A = ``half_width`` [m], s = ``noise`` [m])."""
    x = np.asarray(x, dtype=float)
    if half_width <= 0.0:
        return stats.norm.cdf(x, scale=noise) if noise > 0.0 else (x >= 0.0).astype(float)
    if noise <= 0.0:
        return np.clip((x + half_width) / (2.0 * half_width), 0.0, 1.0)

    def g(y):
        return y * stats.norm.cdf(y / noise) + noise * stats.norm.pdf(y / noise)

    return (g(x + half_width) - g(x - half_width)) / (2.0 * half_width)


@dataclass(frozen=True)
class AccuracyFit:
    """Goodness of fit of the accuracy distributions.

    Attributes
    ----------
    n_points : int
    statistics, p_values : dict of str to float
        KS statistic D [-] and p-value [-] for 'uniform' and 'normal'.
    best : str
        'uniform' or 'normal' (the larger p-value) when it is ≥ :data:`REJECT_BELOW`,
        otherwise 'empirical'.
    """

    n_points: int
    statistics: dict[str, float]
    p_values: dict[str, float]
    best: str

    def as_dict(self) -> dict:
        """Plain types for the device file's ``calibration`` report."""
        return {
            "test": "Kolmogorov-Smirnov of the point means about the bias line",
            "n_points": self.n_points,
            **{name: {"statistic": self.statistics[name], "p_value": self.p_values[name]} for name in self.statistics},
            "best": self.best,
        }

    def sentence(self) -> str:
        """One line for the calibrate summary."""
        parts = ", ".join(f"{name} p = {self.p_values[name]:.3g}" for name in self.p_values)
        if self.best == "empirical":
            return f"accuracy distribution: neither uniform nor normal fits ({parts}); use 'empirical'"
        return f"accuracy distribution: {self.best} fits best ({parts})"


def accuracy_goodness_of_fit(residuals: np.ndarray, accuracy: float, noise: float) -> AccuracyFit:
    """Test the residuals of the point means against the uniform and normal accuracy terms.

    Parameters
    ----------
    residuals : (n_points,) array [m]
        Point means minus the fitted bias line.
    accuracy : float
        Fitted half-width A [m].
    noise : float
        Standard deviation s [m] of the repeatability left in a point mean.
    """
    x = np.asarray(residuals, dtype=float)
    tests = {
        "uniform": stats.kstest(x, lambda v: uniform_plus_normal_cdf(v, accuracy, noise)),
        "normal": stats.kstest(x, stats.norm(scale=max(np.sqrt(accuracy**2 / 3.0 + noise**2), 1e-12)).cdf),
    }
    p_values = {name: float(t.pvalue) for name, t in tests.items()}
    best = max(p_values, key=p_values.get)
    return AccuracyFit(
        n_points=int(x.size),
        statistics={name: float(t.statistic) for name, t in tests.items()},
        p_values=p_values,
        best=best if p_values[best] >= REJECT_BELOW else "empirical",
    )
