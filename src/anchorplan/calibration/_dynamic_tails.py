"""Probability, scale and (optionally) Weibull shape of each outlier tail, fitted beyond T = 10 σ.

An outlier's excess X [m] is Weibull with shape k and scale λ, survival S(x) = exp(−(x/λ)^k)
(k = 1: exponential of mean λ, the memoryless case). Only residuals beyond T = ``FAR_TAIL`` · σ
about their anchor's core mean are outliers for sure, so the fit is the maximum likelihood of
the excesses x_i > T of the distribution truncated at T:

    ℓ(k, λ) = Σ w_i [ln k − k ln λ + (k − 1) ln x_i − (x_i/λ)^k + (T/λ)^k].

For fixed k, ∂ℓ/∂λ = 0 gives λ^k = Σ w_i (x_i^k − T^k) / Σ w_i, so k is found on the profile
(bounded, ``SHAPE_SPAN``); with k = 1 this is λ = mean(x − T), the exponential's estimate. The
tail's share of all ranges beyond T is π S(T): π = share · exp((T/λ)^k).

Why a shape: on the eight DW1000 dynamic runs the short outliers (3–8 m short) have a mode, not
the exponential's pile near zero; k̂ = 1.3 (LOS) / 1.5 (NLOS) raises the log-likelihood by 6 / 14
over k = 1. Excesses of 0.5–2 m are the ones that widen the position bulk far from the anchors
(they pass for core ranges in the solver), and the exponential gives them 1.5–2 × too often.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize_scalar

FAR_TAIL = 10.0
"""Outliers are counted beyond this many core σ from their anchor's core mean [-]."""
SHAPE_SPAN = (0.3, 8.0)
"""Range of the fitted Weibull shape k [-]."""


def _scale(x: np.ndarray, w: np.ndarray, threshold: float, k: float) -> float:
    """λ [m] that maximises the truncated likelihood at shape k."""
    return float((np.sum(w * (x**k - threshold**k)) / np.sum(w)) ** (1.0 / k))


def _profile(x: np.ndarray, w: np.ndarray, threshold: float, k: float) -> float:
    """ℓ(k, λ̂(k)) / Σw [-] (the module's ℓ; the λ-terms sum to −1 per unit weight at λ̂)."""
    lam = _scale(x, w, threshold, k)
    n = float(np.sum(w))
    return float(np.log(k) - k * np.log(lam) + (k - 1.0) * np.sum(w * np.log(x)) / n - 1.0)


def weibull_tail(x: np.ndarray, w: np.ndarray, threshold: float, fit_shape: bool) -> tuple[float, float]:
    """(k, λ) of excesses ``x`` [m] (> ``threshold`` T [m]) with weights ``w`` [-]; k = 1 unless ``fit_shape``."""
    if not fit_shape or x.size < 3 or np.ptp(x) <= 0:
        return 1.0, float(np.sum(w * (x - threshold)) / np.sum(w))
    result = minimize_scalar(lambda k: -_profile(x, w, threshold, k), bounds=SHAPE_SPAN, method="bounded",
                             options={"xatol": 1e-4})
    k = float(result.x)
    return k, _scale(x, w, threshold, k)


def far_tails(c: np.ndarray, sigma: float, weights: np.ndarray | None, fit_shape: bool = False) -> dict[str, float]:
    """``{side}_probability`` [-], ``{side}_scale`` λ [m] and ``{side}_shape`` k [-] of each tail (module docstring).

    The mixture's EM tail also takes the core's shoulders (ranges 3–8 σ out, which real
    devices have and a Gaussian lacks) and would simulate them as outliers of the big tail's
    size; beyond T only the outliers count.

    Parameters
    ----------
    c : (n,) array [m]
        Residuals about their anchor's core mean.
    sigma : float [m]
        Core σ.
    weights : (n,) array [-] or None
        Bootstrap weights.
    fit_shape : bool
        Fit the Weibull shape k; False: k = 1 (exponential).
    """
    w = np.ones(c.size) if weights is None else weights
    total = float(np.sum(w))
    threshold = FAR_TAIL * sigma
    out = {}
    for side, x in (("positive", c), ("negative", -c)):
        beyond = x > threshold
        n = float(np.sum(w[beyond]))
        if n <= 0 or total <= 0:
            out[f"{side}_probability"], out[f"{side}_scale"], out[f"{side}_shape"] = 0.0, float("nan"), float("nan")
            continue
        k, lam = weibull_tail(x[beyond], w[beyond], threshold, fit_shape)
        out[f"{side}_probability"] = float(min(n / total * np.exp((threshold / lam) ** k), 1.0))
        out[f"{side}_scale"] = lam
        out[f"{side}_shape"] = k
    return out


def incomplete_epochs(anchor: np.ndarray, epoch: np.ndarray, anchor_run: np.ndarray | None, n_groups: int) -> np.ndarray:
    """(n,) bool: the range's epoch lacks a range of another anchor of its run.

    ``anchor`` (n,) the ranges' anchor groups, ``epoch`` (n,) their epochs, ``anchor_run`` (K,)
    the run of each group (None: one run), ``n_groups`` K.
    """
    runs = np.zeros(n_groups, dtype=np.int64) if anchor_run is None else np.asarray(anchor_run, dtype=np.int64)
    anchors_of_run = np.bincount(runs)[runs]
    return np.bincount(epoch)[epoch] < anchors_of_run[anchor]


def tail_probabilities_by_epochs(c: np.ndarray, sigma: float, weights: np.ndarray | None, incomplete: np.ndarray,
                                 tails: dict[str, float]) -> dict[str, float]:
    """``{side}_probability_complete`` and ``{side}_probability_incomplete`` [-]: each tail's π
    split by the epochs' completeness (``incomplete`` (n,) bool), π_s = π · h_s / h with h the
    share of residuals beyond T = ``FAR_TAIL`` σ over all ranges and h_s over the subset s
    (the tail's shape and scale are the whole fit's); NaN for an empty subset.

    Why: on the DW1000 runs an outlier comes with a missing range — a range is 10–100 × likelier
    beyond T in an epoch that lacks another anchor — and such an epoch has one redundant range
    fewer, so where the outliers fall decides how far they move the position.
    """
    w = np.ones(c.size) if weights is None else weights
    threshold = FAR_TAIL * sigma
    out = {}
    for side, x in (("positive", c), ("negative", -c)):
        beyond = x > threshold
        total = float(np.sum(w[beyond])) / max(float(np.sum(w)), 1e-300)
        for label, subset in (("complete", ~incomplete), ("incomplete", incomplete)):
            n = float(np.sum(w[subset]))
            if n <= 0:
                out[f"{side}_probability_{label}"] = float("nan")
                continue
            share = float(np.sum(w[subset & beyond])) / n
            p = tails[f"{side}_probability"]
            out[f"{side}_probability_{label}"] = float(min(p * share / total, 1.0)) if total > 0 else 0.0
    return out
