"""Ranging through walls: added bias and σ of crossed materials, stand-in devices, lost pairs."""

from dataclasses import dataclass

import numpy as np

from anchorplan import DeviceModel, perturb_ranges
from anchorplan.ranging import combination_keys, lost_pairs, ranges_through_walls, tag_keys

DEVICE = DeviceModel(name="test", accuracy=0.05, sigma_bin_edges=(0.0, 5.0, 40.0), sigma=(0.02, 0.04))
NLOS = DeviceModel(name="nlos", accuracy=0.0, sigma_bin_edges=(0.0, 40.0), sigma=(0.3,), bias_offset=0.5)


@dataclass(frozen=True)
class Effects:
    """The PathEffects fields ranges_through_walls reads (arrays (n_tags, n_anchors))."""

    bias: np.ndarray
    sigma: np.ndarray
    attenuation: np.ndarray
    condition_device: np.ndarray


def _setup(n_tags=3000, distances=(3.0, 8.0, 20.0), seed=5):
    ideal = np.tile(np.asarray(distances), (n_tags, 1))
    keys = tag_keys(combination_keys(seed, 1)[0], np.arange(n_tags))
    zeros = np.zeros_like(ideal)
    return ideal, keys, Effects(zeros, zeros.copy(), zeros.copy(), np.full(ideal.shape, -1))


def test_clear_paths_keep_the_device_numbers_exactly():
    ideal, keys, clear = _setup(50)
    expected = perturb_ranges(ideal, DEVICE, 7, keys, "per-pair")
    got = ranges_through_walls(ideal, DEVICE, 7, keys, "per-pair", clear, perturb_ranges)
    np.testing.assert_array_equal(got, expected)


def test_added_bias_and_sigma_add_in_mean_and_in_quadrature():
    ideal, keys, clear = _setup()
    effects = Effects(np.tile([0.0, 0.13, 0.38], (len(ideal), 1)), np.tile([0.0, 0.0, 0.35], (len(ideal), 1)),
                      clear.attenuation, clear.condition_device)
    base = perturb_ranges(ideal, DEVICE, 40, keys, "per-measurement")
    walls = ranges_through_walls(ideal, DEVICE, 40, keys, "per-measurement", effects, perturb_ranges)
    added = walls - base
    # first anchor clear: untouched; second: a pure shift of 0.13 m; third: shift 0.38 m plus N(0, 0.35²)
    np.testing.assert_array_equal(added[..., 0], 0.0)
    np.testing.assert_allclose(added[..., 1], 0.13, atol=1e-12)
    np.testing.assert_allclose(added[..., 2].mean(), 0.38, atol=3 * 0.35 / np.sqrt(added[..., 2].size))
    np.testing.assert_allclose(added[..., 2].std(), 0.35, rtol=1e-2)
    # repeatability of the total: sqrt(σ_device² + σ_wall²) = sqrt(0.04² + 0.35²)
    np.testing.assert_allclose((walls[..., 2] - ideal[:, None, 2]).std(), np.sqrt(0.05**2 / 3 + 0.04**2 + 0.35**2),
                               rtol=1e-2)


def test_a_chunk_of_tags_draws_what_the_whole_batch_draws_for_them():
    ideal, keys, clear = _setup(200)
    effects = Effects(clear.bias + 0.1, clear.sigma + 0.2, clear.attenuation, clear.condition_device)
    whole = ranges_through_walls(ideal, DEVICE, 5, keys, "per-pair", effects, perturb_ranges)
    part = ranges_through_walls(ideal[60:90], DEVICE, 5, keys[60:90], "per-pair",
                                Effects(*(np.asarray(a)[60:90] for a in (effects.bias, effects.sigma,
                                                                           effects.attenuation, effects.condition_device))),
                                perturb_ranges)
    np.testing.assert_array_equal(part, whole[60:90])


def test_pairs_beyond_the_range_or_the_link_margin_are_lost():
    ideal, keys, clear = _setup(20)
    attenuation = np.tile([0.0, 12.0, 3.0], (20, 1))
    limited = DEVICE.model_copy(update={"max_range": 15.0, "link_margin": 10.0})
    lost = lost_pairs(ideal, attenuation, 15.0, 10.0)
    np.testing.assert_array_equal(lost[0], [False, True, True])  # 12 dB > 10 dB; 20 m > 15 m
    got = ranges_through_walls(ideal, limited, 4, keys, "per-pair",
                               Effects(clear.bias, clear.sigma, attenuation, clear.condition_device), perturb_ranges)
    assert np.isnan(got[..., 1:]).all()
    np.testing.assert_array_equal(got[..., 0], perturb_ranges(ideal, DEVICE, 4, keys, "per-pair")[..., 0])
    assert not lost_pairs(ideal, attenuation, None, None).any()


def test_stand_in_device_draws_the_crossing_pairs():
    ideal, keys, clear = _setup(400)
    condition = np.full(ideal.shape, -1)
    condition[::2, 1] = 0  # every other tag's path to anchor 1 crosses the stand-in material
    effects = Effects(clear.bias, clear.sigma, clear.attenuation, condition)
    got = ranges_through_walls(ideal, DEVICE, 6, keys, "per-pair", effects, perturb_ranges, (NLOS,))
    own = perturb_ranges(ideal, DEVICE, 6, keys, "per-pair")
    stand_in = perturb_ranges(ideal, NLOS, 6, keys, "per-pair")
    np.testing.assert_array_equal(got[::2, :, 1], stand_in[::2, :, 1])
    np.testing.assert_array_equal(got[1::2], own[1::2])
    np.testing.assert_array_equal(got[:, :, [0, 2]], own[:, :, [0, 2]])
    np.testing.assert_allclose((got[::2, :, 1] - 8.0).mean(), 0.5, atol=0.05)
