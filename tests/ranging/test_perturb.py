"""Perturbation model (paper Fig. 3): moments of many draws match A and σ."""

import numpy as np
import pytest

from anchorplan import DeviceModel, ideal_ranges, perturb_ranges
from anchorplan.ranging import combination_keys, tag_keys

DEVICE = DeviceModel(name="test", accuracy=0.10, sigma_bin_edges=(0.0, 5.0, 10.0), sigma=(0.02, 0.05))


def _draw(n_tags, n_repeats, mode, distances=(3.0, 7.0, 12.0), device=DEVICE, seed=3):
    ideal = np.tile(np.asarray(distances), (n_tags, 1))
    keys = tag_keys(combination_keys(seed, 1)[0], np.arange(n_tags))
    return ideal, perturb_ranges(ideal, device, n_repeats, keys, mode)


def test_ideal_ranges_are_euclidean_distances():
    anchors = np.array([[0.0, 0.0, 0.0], [3.0, 4.0, 0.0]])
    tags = np.array([[0.0, 0.0, 2.0], [3.0, 0.0, 0.0]])
    np.testing.assert_allclose(ideal_ranges(anchors, tags), [[2.0, np.sqrt(9 + 16 + 4)], [3.0, 4.0]])


def test_per_measurement_moments_match_uniform_plus_gaussian():
    ideal, ranges = _draw(4000, 50, "per-measurement")
    error = ranges - ideal[:, None, :]
    # Var = A²/3 + σ², σ from the bin of each ideal range (12 m lies beyond the table: last σ)
    expected_std = np.sqrt(0.10**2 / 3 + np.array([0.02, 0.05, 0.05]) ** 2)
    np.testing.assert_allclose(error.mean(axis=(0, 1)), 0.0, atol=3e-4)
    np.testing.assert_allclose(error.std(axis=(0, 1)), expected_std, rtol=5e-3)


def test_per_pair_bias_is_shared_by_the_repeats():
    ideal, ranges = _draw(4000, 50, "per-pair")
    bias = ranges.mean(axis=1) - ideal  # the repeat mean keeps the per-pair uniform draw
    spread = ranges.std(axis=1, ddof=1)
    # the pair bias is uniform on ±A: std A/sqrt(3) plus the mean's noise σ²/R
    expected = np.sqrt(0.10**2 / 3 + np.array([0.02, 0.05, 0.05]) ** 2 / 50)
    np.testing.assert_allclose(bias.std(axis=0), expected, rtol=2e-2)
    assert np.abs(bias).max() <= 0.10 + 5 * 0.05 / np.sqrt(50)
    # within a pair only repeatability remains
    np.testing.assert_allclose(np.sqrt((spread**2).mean(axis=0)), [0.02, 0.05, 0.05], rtol=1e-2)


def test_uniform_draw_is_bounded_by_accuracy_without_noise():
    device = DeviceModel(name="flat", accuracy=0.1, sigma_bin_edges=(0.0, 30.0), sigma=(0.0,))
    ideal, ranges = _draw(2000, 3, "per-measurement", device=device)
    error = ranges - ideal[:, None, :]
    assert error.min() >= -0.1 and error.max() <= 0.1
    # uniform: a quarter of the draws in each quarter of the interval
    counts = np.histogram(error, bins=4, range=(-0.1, 0.1))[0] / error.size
    np.testing.assert_allclose(counts, 0.25, atol=0.01)


def test_affine_bias_shifts_the_mean():
    device = DeviceModel(name="biased", accuracy=0.0, sigma_bin_edges=(0.0, 30.0), sigma=(0.01,),
                         bias_offset=-0.05, bias_scale=0.004)
    ideal, ranges = _draw(3000, 20, "per-measurement", device=device)
    np.testing.assert_allclose((ranges - ideal[:, None, :]).mean(axis=(0, 1)),
                               -0.05 + 0.004 * ideal[0], atol=5e-4)


@pytest.mark.parametrize("mode", ["per-pair", "per-measurement"])
def test_draws_do_not_depend_on_batching(mode):
    ideal, full = _draw(50, 7, mode)
    keys = tag_keys(combination_keys(3, 1)[0], np.arange(50))
    parts = [perturb_ranges(ideal[i:i + 13], DEVICE, 7, keys[i:i + 13], mode) for i in range(0, 50, 13)]
    np.testing.assert_array_equal(np.concatenate(parts), full)


def test_different_seeds_differ_and_same_seed_repeats():
    _, a = _draw(5, 4, "per-pair", seed=1)
    _, b = _draw(5, 4, "per-pair", seed=1)
    _, c = _draw(5, 4, "per-pair", seed=2)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


def test_sigma_beyond_last_bin_uses_last_sigma():
    np.testing.assert_allclose(DEVICE.sigma_at(np.array([0.0, 4.99, 5.0, 9.0, 50.0])), [0.02, 0.02, 0.05, 0.05, 0.05])


def test_one_combination_key_equals_its_place_in_the_spawned_list():
    from anchorplan.ranging import combination_key

    keys = combination_keys(20230915, 7)
    assert [combination_key(20230915, i) for i in range(7)] == list(keys)


def test_normal_accuracy_distribution_has_the_uniforms_variance():
    device = DeviceModel(name="n", accuracy=0.12, sigma_bin_edges=(0.0, 30.0), sigma=(0.0,),
                         accuracy_distribution="normal")
    ideal, ranges = _draw(20000, 1, "per-pair", device=device)
    error = (ranges[:, 0, :] - ideal).ravel()
    assert error.std() == pytest.approx(0.12 / np.sqrt(3), rel=0.01)
    # normal, not uniform: about 4.6 % beyond 2σ (a uniform of that variance has none beyond 1.73σ)
    assert (np.abs(error) > 2 * 0.12 / np.sqrt(3)).mean() == pytest.approx(0.0455, abs=0.004)


def test_empirical_accuracy_distribution_resamples_the_given_values():
    samples = (-0.05, 0.01, 0.02, 0.11)
    device = DeviceModel(name="e", accuracy=0.0, sigma_bin_edges=(0.0, 30.0), sigma=(0.0,),
                         accuracy_distribution="empirical", accuracy_samples=samples)
    ideal, ranges = _draw(8000, 3, "per-measurement", device=device)
    error = (ranges - ideal[:, None, :]).ravel()
    values, counts = np.unique(np.round(error, 12), return_counts=True)
    np.testing.assert_allclose(values, samples)
    np.testing.assert_allclose(counts / error.size, 0.25, atol=0.01)


def test_empirical_without_samples_is_refused():
    with pytest.raises(ValueError, match="accuracy_samples"):
        DeviceModel(name="e", accuracy=0.1, sigma_bin_edges=(0.0, 30.0), sigma=(0.0,), accuracy_distribution="empirical")
