"""The residual mixture of the motion-term fit (calibration._dynamic_mixture), against hand computations."""

from __future__ import annotations

import numpy as np
import pytest

from anchorplan.calibration._dynamic_mixture import core_responsibility, fit_mixture


def _mixture_sample(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    e = rng.normal(0.05, 0.06, n)
    short = rng.random(n) < 0.01
    e[short] -= rng.exponential(5.0, short.sum())
    long = rng.random(n) < 0.005
    e[long] += rng.exponential(1.0, long.sum())
    return e


def test_mixture_recovers_core_and_both_tails():
    fit = fit_mixture(_mixture_sample(40_000, 1))
    assert fit.mean == pytest.approx(0.05, abs=0.002)
    assert fit.sigma == pytest.approx(0.06, rel=0.03)
    assert fit.negative_probability == pytest.approx(0.01, rel=0.15)
    assert fit.negative_scale == pytest.approx(5.0, rel=0.15)
    assert fit.positive_probability == pytest.approx(0.005, rel=0.3)
    assert fit.positive_scale == pytest.approx(1.0, rel=0.3)


def test_a_gaussian_sample_leaves_the_tails_empty():
    e = np.random.default_rng(2).normal(0.0, 0.1, 20_000)
    fit = fit_mixture(e)
    assert fit.outlier_probability < 1e-3
    # Without tails the EM is the Gaussian maximum likelihood: sample mean and (ddof 0) sd.
    plain = fit_mixture(e, tails="none")
    assert plain.mean == pytest.approx(e.mean(), abs=1e-9)
    assert plain.sigma == pytest.approx(e.std(), rel=1e-6)
    assert np.isnan(plain.positive_scale) and plain.outlier_probability == 0.0


def test_integer_weights_are_repetitions():
    e = _mixture_sample(3000, 3)
    w = np.random.default_rng(4).integers(0, 3, e.size).astype(float)
    weighted = fit_mixture(e, w)
    repeated = fit_mixture(np.repeat(e, w.astype(int)))
    assert weighted.mean == pytest.approx(repeated.mean, abs=1e-7)
    assert weighted.sigma == pytest.approx(repeated.sigma, rel=1e-6)
    assert weighted.negative_probability == pytest.approx(repeated.negative_probability, rel=1e-5)
    assert weighted.log_likelihood == pytest.approx(repeated.log_likelihood, rel=1e-8)


def test_groups_get_their_own_core_means_and_a_shared_within_sigma():
    rng = np.random.default_rng(5)
    group = np.repeat(np.arange(3), 5000)
    offsets = np.array([-0.1, 0.0, 0.2])
    e = offsets[group] + rng.normal(0.0, 0.03, group.size)
    fit = fit_mixture(e, group=group, tails="none")
    assert fit.group_means == pytest.approx(tuple(e[group == g].mean() for g in range(3)), abs=1e-9)
    within = np.sqrt(np.mean((e - np.asarray(fit.group_means)[group]) ** 2))
    assert fit.sigma == pytest.approx(within, rel=1e-6)
    assert fit.mean == pytest.approx(e.mean(), abs=1e-9)  # equal group sizes: the plain mean


def test_core_responsibility_is_bayes_rule():
    fit = fit_mixture(_mixture_sample(20_000, 6))
    e = np.array([fit.mean, fit.mean - 3.0, fit.mean + 0.02])
    r = core_responsibility(e, fit)
    d = e - fit.mean
    core = (1 - fit.outlier_probability) * np.exp(-0.5 * (d / fit.sigma) ** 2) / (fit.sigma * np.sqrt(2 * np.pi))
    short = np.where(d < 0, fit.negative_probability / fit.negative_scale * np.exp(d / fit.negative_scale), 0.0)
    long = np.where(d > 0, fit.positive_probability / fit.positive_scale * np.exp(-d / fit.positive_scale), 0.0)
    assert r == pytest.approx(core / (core + short + long), rel=1e-9)
    assert r[0] > 0.99 and r[1] < 1e-6
