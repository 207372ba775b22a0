"""Outlier tails beyond 10 σ (calibration._dynamic_tails): the exponential by hand, the Weibull shape recovered."""

import numpy as np
import pytest

from anchorplan.calibration._dynamic_tails import (
    FAR_TAIL,
    far_tails,
    incomplete_epochs,
    tail_probabilities_by_epochs,
    weibull_tail,
)


def _residuals(rng, n, p, shape, scale, sigma=0.05):
    c = rng.normal(0.0, sigma, n)
    hit = rng.random(n) < p
    c[hit] -= scale * rng.weibull(shape, hit.sum())
    return c


def test_exponential_tail_by_hand():
    sigma = 0.05
    threshold = FAR_TAIL * sigma
    c = np.concatenate([np.zeros(995), [0.6, 1.5, 2.5], [-0.7, -3.0]])
    tails = far_tails(c, sigma, None)
    # beyond T = 0.5 m: memoryless, λ = mean(x − T), π = share · e^(T/λ)
    lam = np.mean([0.1, 1.0, 2.0])
    assert tails["positive_scale"] == pytest.approx(lam)
    assert tails["positive_probability"] == pytest.approx(3 / 1000 * np.exp(threshold / lam))
    assert tails["negative_scale"] == pytest.approx(np.mean([0.2, 2.5]))
    assert tails["positive_shape"] == 1.0 and tails["negative_shape"] == 1.0


def test_weights_are_repetitions():
    x = np.array([0.7, 1.2, 3.0, 4.5, 8.0])
    w = np.array([1.0, 2.0, 0.0, 1.0, 3.0])
    repeated = np.repeat(x, w.astype(int))
    for fit_shape in (False, True):
        np.testing.assert_allclose(weibull_tail(x, w, 0.5, fit_shape), weibull_tail(repeated, np.ones(repeated.size), 0.5, fit_shape),
                                   rtol=1e-6)


@pytest.mark.parametrize("shape", [1.0, 1.6, 2.5])
def test_weibull_shape_scale_and_probability_are_recovered(shape):
    rng = np.random.default_rng(3)
    p, scale, n = 0.02, 6.0, 200_000
    tails = far_tails(_residuals(rng, n, p, shape, scale), 0.05, None, fit_shape=True)
    # ~4000 outliers: the ML estimates' sd is about 2 % (k) and 2 % (λ)
    assert tails["negative_shape"] == pytest.approx(shape, rel=0.06)
    assert tails["negative_scale"] == pytest.approx(scale, rel=0.05)
    assert tails["negative_probability"] == pytest.approx(p, rel=0.06)
    assert tails["positive_probability"] == 0.0


def test_incomplete_epochs_by_hand():
    # two runs of 2 and 3 anchor groups; epochs 0, 1 of run 0, epochs 2, 3 of run 1
    anchor = np.array([0, 1, 0, 2, 3, 4, 2, 4])
    epoch = np.array([0, 0, 1, 2, 2, 2, 3, 3])
    expected = [False, False, True, False, False, False, True, True]
    np.testing.assert_array_equal(incomplete_epochs(anchor, epoch, np.array([0, 0, 1, 1, 1]), 5), expected)


def test_tail_probability_split_by_epochs_by_hand():
    sigma = 0.05
    c = np.zeros(1000)
    c[[1, 2, 3]] = -2.0  # three short outliers, two of them in the 100 incomplete ranges
    incomplete = np.zeros(1000, bool)
    incomplete[[1, 2] + list(range(900, 998))] = True
    tails = far_tails(c, sigma, None)
    split = tail_probabilities_by_epochs(c, sigma, None, incomplete, tails)
    p = tails["negative_probability"]  # 3/1000 · e^(T/λ)
    assert split["negative_probability_incomplete"] == pytest.approx(p * (2 / 100) / (3 / 1000))
    assert split["negative_probability_complete"] == pytest.approx(p * (1 / 900) / (3 / 1000))
    assert split["positive_probability_complete"] == 0.0
