"""Intervals of the motion terms from bootstrap replicates (calibration._dynamic_intervals), by hand."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from anchorplan.calibration._dynamic_intervals import motion_intervals, normal_interval, robust_sd, t_factor

REPLICATES = np.array([0.9, 1.0, 1.1, 1.3, np.nan])


def test_t_factor_is_the_t_quantile_for_k_blocks():
    assert t_factor(0.95, 12) == pytest.approx(stats.t.ppf(0.975, 11) * np.sqrt(12 / 11))
    assert t_factor(0.95, 1) == t_factor(0.95, 2)  # at least one degree of freedom
    assert t_factor(0.95, 10**7) == pytest.approx(1.959964, rel=1e-5)


def test_robust_sd_is_the_normal_sd_and_ignores_a_wild_value():
    x = np.random.default_rng(0).normal(3.0, 2.0, 100_000)
    assert robust_sd(x) == pytest.approx(2.0, rel=0.01)
    # 15.87 and 84.13 % of [0, 1, …, 100] (linear interpolation), whatever the largest value.
    grid = np.arange(101.0)
    assert robust_sd(grid) == pytest.approx(0.5 * 100 * (stats.norm.cdf(1) - stats.norm.cdf(-1)))
    grid[-1] = 1e6
    assert robust_sd(grid) == pytest.approx(0.5 * 100 * (stats.norm.cdf(1) - stats.norm.cdf(-1)))


def test_normal_interval_is_centred_on_the_estimate_not_on_the_replicates():
    sd = robust_sd(np.array([0.9, 1.0, 1.1, 1.3]))  # NaN replicates are left out
    half = stats.t.ppf(0.975, 9) * np.sqrt(10 / 9) * sd
    assert normal_interval(0.5, REPLICATES, 0.95, 10, "signed") == pytest.approx((0.5 - half, 0.5 + half))
    assert normal_interval(0.3, REPLICATES, 0.95, 10, "positive") == pytest.approx((0.0, 0.3 + half))  # 0.3 < half
    log_half = stats.t.ppf(0.975, 9) * np.sqrt(10 / 9) * robust_sd(np.log([0.9, 1.0, 1.1, 1.3]))
    assert normal_interval(2.0, REPLICATES, 0.95, 10, "log") == pytest.approx((2 * np.exp(-log_half), 2 * np.exp(log_half)))
    root_half = stats.t.ppf(0.975, 9) * np.sqrt(10 / 9) * robust_sd(np.sqrt([0.9, 1.0, 1.1, 1.3]))
    assert normal_interval(0.01, REPLICATES, 0.95, 10, "sqrt") == pytest.approx((0.0, (0.1 + root_half) ** 2))
    assert normal_interval(1.0, REPLICATES, 0.95, 10, "sqrt") == pytest.approx(((1 - root_half) ** 2, (1 + root_half) ** 2))
    # A zero among the replicates: no log scale, the identity with the low end at 0.
    assert normal_interval(0.5, np.array([0.0, 1.0]), 0.95, 10, "log")[0] == 0.0
    assert np.isnan(normal_interval(np.nan, REPLICATES, 0.95, 10, "signed")[0])
    assert np.isnan(normal_interval(1.0, np.array([1.0, np.nan]), 0.95, 10, "signed")[1])


def test_correlation_time_takes_the_ends_of_rho():
    values = {"latency": 0.1, "rho": 0.9, "correlation_time": -0.1 / np.log(0.9), "positive_scale": 1.0}
    replicates = {"latency": np.array([0.09, 0.11]), "rho": np.array([0.89, 0.91]), "correlation_time": np.array([1.0, 9.0]),
                  "positive_scale": np.array([0.8, 1.25])}
    out = motion_intervals(values, replicates, 0.95, 12, 0.1)
    low, high = out["rho"]
    assert out["correlation_time"] == pytest.approx((-0.1 / np.log(low), -0.1 / np.log(high)))
    assert out["positive_scale"][0] * out["positive_scale"][1] == pytest.approx(1.0)  # symmetric in ln s about ln 1
    wide = motion_intervals(values, dict(replicates, rho=np.array([-1.0, 3.0])), 0.95, 12, 0.1)
    assert wide["correlation_time"] == (0.0, np.inf)  # ρ ≤ 0: τ = 0; ρ ≥ 1: τ = ∞
