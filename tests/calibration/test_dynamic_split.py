"""The split of the core and the independent part's AR(1) coefficient (calibration._dynamic_split)."""

from __future__ import annotations

import numpy as np
import pytest

from anchorplan.calibration._dynamic_mixture import fit_mixture
from anchorplan.calibration._dynamic_serial import chained_pairs, consecutive_pairs, lag1_correlation
from anchorplan.calibration._dynamic_split import independent_rho, independent_variance, split_core


def _ar1_with_white_spikes(n_epochs: int, n_anchors: int, rho: float, seed: int) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    x = np.empty((n_epochs, n_anchors))
    x[0] = rng.normal(size=n_anchors)
    for e in range(1, n_epochs):
        x[e] = rho * x[e - 1] + np.sqrt(1 - rho**2) * rng.normal(size=n_anchors)
    # 2 % of the ranges get an independent excess small enough to pass for core ranges.
    spikes = (rng.random(x.shape) < 0.02) * rng.uniform(-2.0, 2.0, x.shape)
    e = 0.05 * (x + spikes).ravel()
    time = np.repeat(np.arange(n_epochs) * 0.1, n_anchors)
    anchor = np.tile(np.arange(n_anchors), n_epochs)
    epoch = np.repeat(np.arange(n_epochs), n_anchors)
    return e, time, anchor, epoch


def test_rho_is_the_ar1_coefficient_despite_white_additions():
    e, time, anchor, epoch = _ar1_with_white_spikes(20_000, 3, 0.8, 1)
    mix = fit_mixture(e, group=anchor, tails="none")
    split = split_core(e, anchor, epoch, mix, None)
    lag1 = consecutive_pairs(time, anchor, 0.15)
    lag2 = chained_pairs(*lag1, e.size)
    # The spikes add 0.02 × 4/3 (the variance of U(−2, 2)) to the unit variance but nothing to
    # the autocovariances: the lag-1 correlation is 0.8 / 1.027, γ₂ / γ₁ stays 0.8.
    assert lag1_correlation(e, 0.0, *lag1) == pytest.approx(0.8 / (1 + 0.02 * 4 / 3), abs=0.01)
    assert independent_rho(split, epoch, lag1, lag2) == pytest.approx(0.8, abs=0.01)


def test_independent_variance_by_hand():
    assert independent_variance(4.0, 1.0) == 3.0
    assert independent_variance(4.0, -1.0, 0.2) == pytest.approx(4.0 / 0.8 + 1.0)


def test_the_common_variance_is_not_clipped_at_zero():
    # Independent anchors: the cross-products within epochs are noise about 0, negative about
    # half the time; σ_ind² = σ² − σ_cm² then exceeds σ² (an unbiased moment estimate).
    values = []
    for seed in range(6):
        e, time, anchor, epoch = _ar1_with_white_spikes(500, 4, 0.5, seed)
        mix = fit_mixture(e, group=anchor, tails="none")
        split = split_core(e, anchor, epoch, mix, None)
        assert independent_variance(mix.sigma**2, split.common) > mix.sigma**2 or split.common >= 0
        values.append(split.common)
    assert min(values) < 0 < max(values)


def test_anchor_spread_pools_the_runs_about_their_own_means():
    from types import SimpleNamespace

    from anchorplan.calibration._dynamic_split import anchor_spread

    means = np.array([0.01, 0.03, -0.02, 0.10, 0.12, 0.14, 0.5])
    runs = np.array([0, 0, 0, 1, 1, 1, 2])
    anchor = np.array([0, 1, 2, 3, 4, 5])  # group 6 has no ranges
    fake = SimpleNamespace(group_means=tuple(means))  # anchor_spread reads only the mixture's group means
    # run 0 about 0.00667, run 1 about 0.12: Σ squares / (2 + 2)
    squares = np.sum((means[:3] - means[:3].mean()) ** 2) + np.sum((means[3:6] - 0.12) ** 2)
    assert anchor_spread(fake, anchor, None, runs) == pytest.approx(np.sqrt(squares / 4))
    # one run: the sample standard deviation of the anchors' means
    assert anchor_spread(fake, anchor, None) == pytest.approx(np.std(means[:6], ddof=1))
