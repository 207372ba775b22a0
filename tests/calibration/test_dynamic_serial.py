"""Serial correlation pieces of the motion-term fit (calibration._dynamic_serial), against hand computations."""

from __future__ import annotations

import numpy as np
import pytest

from anchorplan.calibration._dynamic_serial import (
    chained_pairs,
    consecutive_pairs,
    correlation_time,
    lag1_correlation,
    mean_variance_share,
    update_interval,
)


def test_pairs_and_update_interval():
    time = np.array([0.0, 0.01, 0.1, 0.11, 0.2, 0.5])
    anchor = np.array([0, 1, 0, 1, 0, 0])
    first, second = consecutive_pairs(time, anchor, 0.15)
    assert sorted(zip(first.tolist(), second.tolist())) == [(0, 2), (1, 3), (2, 4)]  # 0.2 → 0.5 is a gap
    assert update_interval(time, anchor) == pytest.approx(0.1)  # gaps 0.1, 0.1, 0.3 (anchor 0), 0.1 (anchor 1)


def test_lag1_correlation_by_hand_and_on_an_ar1_series():
    e = np.array([1.0, -1.0, 1.0, -1.0])
    assert lag1_correlation(e, 0.0, np.array([0, 1, 2]), np.array([1, 2, 3])) == pytest.approx(-1.0)
    # With the variance given, the autocovariance is divided by it instead of the sample variance.
    assert lag1_correlation(e, 0.0, np.array([0, 1, 2]), np.array([1, 2, 3]), variance=2.0) == pytest.approx(-0.5)
    rng = np.random.default_rng(7)
    rho, n = 0.8, 50_000
    x = np.empty(n)
    x[0] = rng.normal()
    for i in range(1, n):
        x[i] = rho * x[i - 1] + np.sqrt(1 - rho**2) * rng.normal()
    index = np.arange(n - 1)
    assert lag1_correlation(x, 0.0, index, index + 1) == pytest.approx(rho, abs=0.01)


def test_correlation_time_inverts_rho():
    assert correlation_time(np.exp(-0.1 / 2.0), 0.1) == pytest.approx(2.0)
    assert correlation_time(-0.2, 0.1) == 0.0
    assert correlation_time(1.0, 0.1) == np.inf


def test_chained_pairs_are_two_steps_of_one_anchor():
    time = np.array([0.0, 0.01, 0.1, 0.11, 0.2, 0.21, 0.5])
    anchor = np.array([0, 1, 0, 1, 0, 1, 0])
    first, second = consecutive_pairs(time, anchor, 0.15)  # (0,2) (2,4) (1,3) (3,5); 0.2 → 0.5 is a gap
    i, k = chained_pairs(first, second, time.size)
    assert sorted(zip(i.tolist(), k.tolist())) == [(0, 4), (1, 5)]


def test_mean_variance_share_is_the_double_sum():
    for n, rho in ((1, 0.7), (5, 0.0), (50, 0.9), (400, 0.5)):
        lags = np.abs(np.subtract.outer(np.arange(n), np.arange(n)))
        assert mean_variance_share(n, rho) == pytest.approx(np.sum(rho**lags) / n**2, rel=1e-10)
    assert mean_variance_share(10, -0.3) == pytest.approx(0.1)  # ρ ≤ 0 is taken as 0
