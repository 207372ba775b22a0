"""Time-series ranges of moving tags (ranging._motion), checked against hand computations."""

import numpy as np
import pytest

from anchorplan.models import DeviceModel, MotionTerms
from anchorplan.ranging import combination_keys, motion_ranges, perturb_ranges, tag_keys
from anchorplan.ranging._motion import delayed_positions, track_speeds

ANCHORS = np.array([[0.0, 0.0, 0.0], [20.0, 0.0, 0.0], [0.0, 20.0, 3.0], [20.0, 20.0, 3.0]])


def _device(accuracy=0.0, sigma=0.0, **motion):
    return DeviceModel(name="t", accuracy=accuracy, sigma_bin_edges=(0.0, 50.0), sigma=(sigma,),
                       motion=MotionTerms(**motion) if motion else None)


def _keys(n, seed=5):
    return tag_keys(combination_keys(seed, 1)[0], np.arange(n))


def _still_tracks(n_tracks, n_epochs, point=(5.0, 7.0, 1.0)):
    return np.broadcast_to(np.asarray(point), (n_tracks, n_epochs, 3)).copy()


@pytest.mark.parametrize("mode", ["per-pair", "per-measurement"])
def test_still_tag_without_motion_terms_equals_the_static_perturbation(mode):
    device = DeviceModel(name="s", accuracy=0.1, sigma_bin_edges=(0.0, 10.0, 50.0), sigma=(0.02, 0.05))
    tracks = np.stack([_still_tracks(1, 6, p)[0] for p in ([5.0, 7.0, 1.0], [15.0, 2.0, 1.5], [9.0, 12.0, 0.5])])
    times = np.arange(6) * 0.1
    keys = _keys(3)
    series = motion_ranges(ANCHORS, tracks, times, device, keys, mode)
    ideal = np.linalg.norm(tracks[:, 0, None, :] - ANCHORS[None], axis=-1)
    np.testing.assert_array_equal(series, perturb_ranges(ideal, device, 6, keys, mode))


def test_latency_shifts_the_range_by_radial_speed_times_latency():
    # tag moving straight away from anchor 0 along x at 1.5 m/s; no noise
    speed, latency = 1.5, 0.18
    times = np.arange(40) * 0.1
    path = np.zeros((1, 40, 3))
    path[0, :, 0] = 2.0 + speed * times
    ranges = motion_ranges(ANCHORS[:1], path, times, _device(latency=latency), _keys(1))
    np.testing.assert_allclose(ranges[0, :, 0], 2.0 + speed * times - speed * latency, atol=1e-12)


def test_delayed_position_interpolates_between_epochs_and_extends_the_first_segment():
    times = np.array([0.0, 1.0, 3.0])
    track = np.array([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 4.0, 0.0]]])
    out = delayed_positions(track, times, 0.5)
    np.testing.assert_allclose(out[0], [[-0.5, 0.0, 0.0], [0.5, 0.0, 0.0], [1.0, 3.0, 0.0]])


def test_speeds_by_finite_differences():
    times = np.arange(5) * 0.5
    track = np.zeros((1, 5, 3))
    track[0, :, 1] = 0.8 * times
    np.testing.assert_allclose(track_speeds(track, times), 0.8)


def test_lag1_autocorrelation_of_the_errors_is_exp_minus_dt_over_tau():
    dt, tau = 0.1, 0.35
    n_tracks, n_epochs = 400, 200
    device = _device(sigma=0.05, correlation_time=tau)
    tracks = _still_tracks(n_tracks, n_epochs)
    errors = motion_ranges(ANCHORS, tracks, np.arange(n_epochs) * dt, device, _keys(n_tracks))
    errors = errors - np.linalg.norm(tracks[0, 0] - ANCHORS, axis=-1)
    x, y = errors[:, :-1, :].ravel(), errors[:, 1:, :].ravel()
    rho = np.corrcoef(x, y)[0, 1]
    assert rho == pytest.approx(np.exp(-dt / tau), abs=0.01)
    # the innovations σ·sqrt(1 − ρ²) keep the marginal σ at every epoch, the first included
    np.testing.assert_allclose(errors.std(axis=(0, 2))[[0, n_epochs // 2, -1]], 0.05, rtol=0.06)


def test_correlated_accuracy_term_keeps_its_uniform_marginal():
    tau, dt = 1.0, 0.1
    device = _device(accuracy=0.2, correlation_time=tau)
    tracks = _still_tracks(300, 100)
    errors = motion_ranges(ANCHORS, tracks, np.arange(100) * dt, device, _keys(300), "per-measurement")
    errors = errors - np.linalg.norm(tracks[0, 0] - ANCHORS, axis=-1)
    assert errors.min() >= -0.2 and errors.max() <= 0.2
    counts = np.histogram(errors, bins=4, range=(-0.2, 0.2))[0] / errors.size
    np.testing.assert_allclose(counts, 0.25, atol=0.01)
    # the uniform of a Gaussian AR(1) through Φ: lag-1 correlation (6/π)·asin(ρ/2) (Pearson 1907)
    rho = np.exp(-dt / tau)
    lag1 = np.corrcoef(errors[:, :-1].ravel(), errors[:, 1:].ravel())[0, 1]
    assert lag1 == pytest.approx(6 / np.pi * np.arcsin(rho / 2), abs=0.01)


@pytest.mark.parametrize("kind", ["exponential", "uniform"])
def test_outlier_fraction_and_size(kind):
    p, scale = 0.07, 0.8
    device = _device(sigma=0.0, outlier_probability=p, outlier_distribution=kind, outlier_scale=scale)
    tracks = _still_tracks(500, 50)
    excess = motion_ranges(ANCHORS, tracks, np.arange(50) * 0.1, device, _keys(500))
    excess = (excess - np.linalg.norm(tracks[0, 0] - ANCHORS, axis=-1)).ravel()
    hit = excess > 1e-12
    assert np.all(excess > -1e-12)
    assert hit.mean() == pytest.approx(p, abs=3 * np.sqrt(p * (1 - p) / excess.size))
    mean = scale if kind == "exponential" else scale / 2
    assert excess[hit].mean() == pytest.approx(mean, rel=0.03)
    if kind == "uniform":
        assert excess.max() <= scale


@pytest.mark.parametrize("shape", [0.7, 2.5])
def test_weibull_outlier_excess_follows_its_cdf_on_the_same_uniforms(shape):
    from scipy import stats

    scale = 3.0
    device = _device(outlier_probability=0.1, outlier_scale=scale, outlier_shape=shape)
    excess = _outlier_excess(device, 400, 50)
    hit = excess > 1e-12
    # 1 − exp(−(x/s)^k) for the Weibull excess s (−ln(1 − u))^(1/k)
    assert stats.kstest(excess[hit], lambda x: 1.0 - np.exp(-((x / scale) ** shape))).pvalue > 0.01
    # the same outliers as the exponential, each excess its quantile mapped: x_k = s (x_1 / s)^(1/k)
    exponential = _outlier_excess(_device(outlier_probability=0.1, outlier_scale=scale), 400, 50)
    np.testing.assert_array_equal(hit, exponential > 1e-12)
    np.testing.assert_allclose(excess[hit], scale * (exponential[hit] / scale) ** (1.0 / shape), rtol=1e-9, atol=1e-9)


def test_motion_sigma_only_while_moving_and_grows_with_speed():
    n_tracks = 3000
    times = np.arange(3) * 0.1
    moving = np.zeros((n_tracks, 3, 3))
    moving[:, :, 0] = 5.0 + 2.0 * times
    still = _still_tracks(n_tracks, 3, (5.0, 0.0, 0.0))
    device = _device(sigma=0.03, sigma_in_motion=0.06, sigma_per_speed=0.02)
    expected = np.sqrt(0.03**2 + 0.06**2 + (0.02 * 2.0) ** 2)
    for tracks, sigma in ((moving, expected), (still, 0.03)):
        r = motion_ranges(ANCHORS[:1], tracks, times, device, _keys(n_tracks))
        err = r[:, :, 0] - np.linalg.norm(tracks - ANCHORS[0], axis=-1)
        assert err.std() == pytest.approx(sigma, rel=0.03)


def _outlier_excess(device, n_tracks, n_epochs, seed=5):
    tracks = _still_tracks(n_tracks, n_epochs)
    r = motion_ranges(ANCHORS, tracks, np.arange(n_epochs) * 0.1, device, _keys(n_tracks, seed))
    return r - np.linalg.norm(tracks[0, 0] - ANCHORS, axis=-1)


def _run_lengths(hit):
    """Lengths of the runs of True along the last axis of a (…, E) bool array, pooled."""
    flat = hit.reshape(-1, hit.shape[-1])
    padded = np.concatenate([np.zeros((flat.shape[0], 1), bool), flat, np.zeros((flat.shape[0], 1), bool)], axis=1)
    change = np.diff(padded.astype(np.int8), axis=1)
    return np.flatnonzero(change.ravel() == -1) - np.flatnonzero(change.ravel() == 1)


@pytest.mark.parametrize("sign", ["short", "both"])
def test_outlier_sign(sign):
    device = _device(outlier_probability=0.1, outlier_scale=2.0, outlier_sign=sign)
    excess = _outlier_excess(device, 400, 50)
    hit = np.abs(excess) > 1e-12
    if sign == "short":
        assert np.all(excess < 1e-12)
        assert -excess[hit].mean() == pytest.approx(2.0, rel=0.03)
    else:
        share = (excess[hit] < 0).mean()
        assert share == pytest.approx(0.5, abs=3 * np.sqrt(0.25 / hit.sum()))
        # the sign does not depend on the size: both halves have the exponential's mean
        assert -excess[excess < -1e-12].mean() == pytest.approx(excess[excess > 1e-12].mean(), rel=0.06)
    # the occurrences are the long-range ones: sign only flips the excess
    long = _outlier_excess(_device(outlier_probability=0.1, outlier_scale=2.0), 400, 50)
    np.testing.assert_allclose(np.abs(excess), long, atol=1e-9)


def test_outlier_bursts_are_a_markov_chain_with_share_p_and_mean_length_b():
    p, b = 0.02, 3.0
    device = _device(outlier_probability=p, outlier_scale=1.0, outlier_burst_length=b)
    excess = _outlier_excess(device, 200, 500)  # (T, E, K)
    hit = np.moveaxis(excess > 1e-12, 1, 2)  # (T, K, E): one chain per track and anchor
    n = hit.size
    assert hit.mean() == pytest.approx(p, abs=4 * np.sqrt(p * b / n))  # runs of b: ~b× the Bernoulli variance
    lengths = _run_lengths(hit)
    assert lengths.mean() == pytest.approx(b, rel=0.05)
    # geometric: P(length ≥ 2) = 1 − 1/b, by the transition on → on
    assert (lengths >= 2).mean() == pytest.approx(1 - 1 / b, abs=0.03)
    q = p / (b * (1 - p))
    before, after = hit[..., :-1], hit[..., 1:]
    assert after[~before].mean() == pytest.approx(q, rel=0.06)


def test_outlier_chain_by_hand_on_the_same_uniforms():
    from anchorplan.ranging._streams import OUTLIER_SALT, unit_uniform

    p, b, n_epochs = 0.1, 4.0, 300
    device = _device(outlier_probability=p, outlier_scale=1.0, outlier_burst_length=b)
    keys = _keys(2, seed=9)
    excess = _outlier_excess(device, 2, n_epochs, seed=9)
    n_anchors = ANCHORS.shape[0]
    for t in range(2):
        key = keys[t] ^ OUTLIER_SALT
        for k in range(n_anchors):
            on = False
            for e in range(n_epochs):
                threshold = p if e == 0 else (1 - 1 / b if on else p / (b * (1 - p)))
                on = unit_uniform(key, np.uint64(e * n_anchors + k)) < threshold
                assert on == (excess[t, e, k] > 1e-12), (t, e, k)


def test_burst_length_bounds_the_outlier_probability():
    with pytest.raises(ValueError, match="outlier_burst_length"):
        MotionTerms(outlier_probability=0.8, outlier_scale=1.0, outlier_burst_length=2.0)


@pytest.mark.parametrize("mode", ["per-pair", "per-measurement"])
def test_chunking_the_tracks_changes_nothing(mode):
    rng = np.random.default_rng(1)
    tracks = rng.uniform(0, 20, (23, 15, 3))
    times = np.arange(15) * 0.2
    device = _device(accuracy=0.1, sigma=0.04, latency=0.15, sigma_in_motion=0.05, outlier_probability=0.1,
                     outlier_scale=0.5, correlation_time=0.6)
    keys = _keys(23)
    whole = motion_ranges(ANCHORS, tracks, times, device, keys, mode)
    parts = [motion_ranges(ANCHORS, tracks[i:i + 7], times, device, keys[i:i + 7], mode) for i in range(0, 23, 7)]
    np.testing.assert_array_equal(np.concatenate(parts), whole)
    bursty = device.model_copy(update={"motion": device.motion.model_copy(
        update={"outlier_sign": "both", "outlier_burst_length": 3.0, "outlier_shape": 1.7})})
    whole = motion_ranges(ANCHORS, tracks, times, bursty, keys, mode)
    parts = [motion_ranges(ANCHORS, tracks[i:i + 7], times, bursty, keys[i:i + 7], mode) for i in range(0, 23, 7)]
    np.testing.assert_array_equal(np.concatenate(parts), whole)


def test_outliers_of_incomplete_epochs_take_their_own_probability():
    n_tracks, n_epochs = 400, 50
    incomplete = np.zeros(n_epochs, bool)
    incomplete[::5] = True
    tracks = _still_tracks(n_tracks, n_epochs)
    times = np.arange(n_epochs) * 0.1
    device = _device(outlier_probability=0.01, outlier_probability_incomplete=0.2, outlier_scale=2.0)
    excess = motion_ranges(ANCHORS, tracks, times, device, _keys(n_tracks), incomplete=incomplete)
    hit = excess - np.linalg.norm(tracks[0, 0] - ANCHORS, axis=-1) > 1e-12
    for share, p in ((hit[:, incomplete].mean(), 0.2), (hit[:, ~incomplete].mean(), 0.01)):
        n = hit[:, incomplete].size if p == 0.2 else hit[:, ~incomplete].size
        assert share == pytest.approx(p, abs=4 * np.sqrt(p * (1 - p) / n))
    # the same uniforms: an outlier of the complete epochs is one of p = 0.01 everywhere
    plain = motion_ranges(ANCHORS, tracks, times, _device(outlier_probability=0.01, outlier_scale=2.0), _keys(n_tracks))
    np.testing.assert_array_equal(excess[:, ~incomplete], plain[:, ~incomplete])
    # without the epochs' completeness (a design), p_i is never used
    np.testing.assert_array_equal(motion_ranges(ANCHORS, tracks, times, device, _keys(n_tracks)), plain)


def test_tied_bursts_run_through_stretches_of_incomplete_epochs_only():
    n_tracks, n_epochs, b, p_i = 300, 60, 3.0, 0.2
    incomplete = (np.arange(n_epochs) % 12) >= 6  # stretches of 6 incomplete epochs
    device = _device(outlier_probability=0.0, outlier_probability_incomplete=p_i, outlier_scale=2.0, outlier_burst_length=b)
    tracks = _still_tracks(n_tracks, n_epochs)
    r = motion_ranges(ANCHORS, tracks, np.arange(n_epochs) * 0.1, device, _keys(n_tracks), incomplete=incomplete)
    hit = r - np.linalg.norm(tracks[0, 0] - ANCHORS, axis=-1) > 1e-12  # (T, E, K)
    assert not hit[:, ~incomplete].any()
    # started in the chain's stationary state: every incomplete epoch has share p_i, also the first
    n = n_tracks * len(ANCHORS) * 5
    for e in (6, 7, 11):
        assert hit[:, e].mean() == pytest.approx(p_i, abs=4 * np.sqrt(p_i * (1 - p_i) / (n / 5)))
    # within a stretch: on → on with 1 − 1/b
    inside = incomplete[1:] & incomplete[:-1]
    was_on = hit[:, :-1][:, inside]
    assert hit[:, 1:][:, inside][was_on].mean() == pytest.approx(1 - 1 / b, abs=0.03)


def test_an_exponential_outlier_shape_is_left_out_of_a_device_file():
    assert "outlier_shape" not in MotionTerms(outlier_probability=0.1, outlier_scale=1.0).model_dump()
    assert MotionTerms(outlier_probability=0.1, outlier_scale=1.0, outlier_shape=2.0).model_dump()["outlier_shape"] == 2.0
    with pytest.raises(ValueError, match="outlier_shape"):
        MotionTerms(outlier_shape=0.0)


def test_outliers_need_a_scale():
    with pytest.raises(ValueError, match="outlier_scale"):
        MotionTerms(outlier_probability=0.1)


def test_every_stream_salt_is_distinct():
    from anchorplan.ranging import _streams

    salts = {name: int(getattr(_streams, name)) for name in dir(_streams) if name.endswith("_SALT")}
    assert len(salts) >= 7 and len(set(salts.values())) == len(salts), salts
