"""Burst length of a dynamic run's outliers (calibration._dynamic_outliers), by hand and on kernel draws."""

from __future__ import annotations

import numpy as np
import pytest

from anchorplan.calibration._dynamic import fit_motion
from anchorplan.calibration._dynamic_device import motion_terms
from anchorplan.calibration._dynamic_outliers import burst_length, tail_burst_lengths
from anchorplan.calibration._dynamic_synthetic import synthetic_run
from anchorplan.models._device import DeviceModel, MotionTerms


def test_burst_length_by_hand():
    # One anchor, ranges 0…9 consecutive; seen outliers at 2, 3, 4 and 7.
    seen = np.zeros(10, bool)
    seen[[2, 3, 4, 7]] = True
    first, second = np.arange(9), np.arange(1, 10)
    # Pairs starting at a seen outlier: (2,3) (3,4) (4,5) (7,8); two stay: P = 2/4.
    assert burst_length(seen, first, second, 1.0) == pytest.approx(1 / (1 - 0.5))
    # With only δ = 0.8 of the outliers seen, P_true = 0.5 / 0.8.
    assert burst_length(seen, first, second, 0.8) == pytest.approx(1 / (1 - 0.5 / 0.8))
    # Weights: pair (3,4) counted twice, (7,8) not at all: P = (1 + 2) / (1 + 2 + 1).
    w = np.ones(9)
    w[3], w[7] = 2.0, 0.0
    assert burst_length(seen, first, second, 1.0, w) == pytest.approx(1 / (1 - 3 / 4))
    assert np.isnan(burst_length(np.zeros(10, bool), first, second, 1.0))


def test_tail_burst_lengths_split_the_sides_and_correct_for_the_threshold():
    c = np.array([0.0, -3.0, -4.0, 0.1, 5.0, 0.0, 6.0, 7.0, 0.0])
    first, second = np.arange(8), np.arange(1, 9)
    tails = {"positive_scale": 2.0, "negative_scale": 4.0}
    out = tail_burst_lengths(c, 1.0, tails, first, second)
    # short side: seen at 1, 2 → pairs (1,2) stays, (2,3) ends: P_seen = 1/2, δ = e^(−1/4)
    assert out["negative_burst_length"] == pytest.approx(1 / (1 - 0.5 / np.exp(-0.25)))
    # long side: seen at 4, 6, 7 → (4,5) ends, (6,7) stays, (7,8) ends: P_seen = 1/3, δ = e^(−1/2)
    assert out["positive_burst_length"] == pytest.approx(1 / (1 - (1 / 3) / np.exp(-0.5)))


def _device(**motion) -> DeviceModel:
    terms = dict(latency=0.15, sigma_in_motion=0.05, outlier_probability=0.03, outlier_scale=2.0, correlation_time=0.5)
    terms.update(motion)
    return DeviceModel(name="synthetic", accuracy=0.05, sigma_bin_edges=(0.0, 50.0), sigma=(0.03,),
                       motion=MotionTerms(**terms))


@pytest.mark.parametrize("burst", [1.0, 3.0])
def test_fit_recovers_sign_and_burst_length_of_kernel_draws(burst):
    device = _device(outlier_sign="short", outlier_burst_length=burst)
    fit = fit_motion(synthetic_run(device, duration=400.0, seed=1), device, n_replicates=0)
    assert fit.dominant_tail() == "negative"
    # bursts of b hold the share's information of about 1/b as many independent outliers
    assert fit.negative_probability.value == pytest.approx(0.03, rel=0.3)
    terms = motion_terms(fit)
    assert terms.outlier_sign == "short"
    assert terms.outlier_burst_length == pytest.approx(max(fit.negative_burst_length.value, 1.0))
    # 16 000 ranges, ~480 outliers: sd of b̂ ≈ 0.2 at b = 3; independent outliers give b̂ ≈ 1 + p
    assert fit.negative_burst_length.value == pytest.approx(burst, abs=0.5 if burst > 1 else 0.1)
