"""The analytic screen against hand computations, the Gaussian it models and the real simulation."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.special import elliprg
from scipy.stats import chi

import anchorplan as ap
from anchorplan import InputError
from anchorplan.placement import screen_placements
from anchorplan.ranging import perturb_ranges, tag_keys

DECAWAVE = ap.get_device_preset("decawave-trek1000")
BIASED = ap.DeviceModel(name="biased", accuracy=0.08, sigma_bin_edges=(0.0, 4.0, 30.0), sigma=(0.03, 0.06),
                        bias_offset=0.03, bias_scale=0.005)


def tetrahedron(centre, radius):
    """Vertices of a regular tetrahedron at ``radius`` [m] around ``centre``."""
    vertices = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float) / np.sqrt(3.0)
    return np.asarray(centre) + radius * vertices


def hand_bound(anchors, tag, device, repeats, bias_mode="per-pair", prior_std=np.inf):
    """J, C and b of one tag, written out pair by pair (independent of the package's code)."""
    info = np.eye(3) / prior_std**2
    g = np.zeros(3)
    for anchor in anchors:
        d = np.linalg.norm(tag - anchor)
        u = (tag - anchor) / d
        edges = np.asarray(device.sigma_bin_edges)
        sigma = device.sigma[min(np.searchsorted(edges, d, side="right") - 1, len(device.sigma) - 1)]
        if bias_mode == "per-pair":
            v = device.accuracy**2 / 3 + sigma**2 / repeats
        else:
            v = (device.accuracy**2 / 3 + sigma**2) / repeats
        info += np.outer(u, u) / v
        g += u * (device.bias_offset + device.bias_scale * d) / v
    cov = np.linalg.inv(info)
    return info, cov, cov @ g


@pytest.mark.parametrize("bias_mode", ["per-pair", "per-measurement"])
def test_regular_tetrahedron_closed_form(bias_mode):
    # Four anchors at 3 m on a regular tetrahedron: Σ u uᵀ = 4/3 I, so C = 3v/4 I and
    # ‖e‖/√(3v/4) ~ χ₃: E‖e‖ = √(8/π) √(3v/4), F(ε) = F_χ₃(ε/√(3v/4)).
    tag = np.array([5.0, 4.0, 1.5])
    anchors = tetrahedron(tag, 3.0)
    repeats = 10
    sigma = 0.02  # DecaWave σ in the 0–5 m bin
    v = 0.1**2 / 3 + sigma**2 / repeats if bias_mode == "per-pair" else (0.1**2 / 3 + sigma**2) / repeats
    scale = np.sqrt(3 * v / 4)
    result = screen_placements(anchors, tag[None], DECAWAVE, repeats, bias_mode, thresholds=[0.05, 0.1],
                               prior_std=1e6)
    assert result.mean_error[0] == pytest.approx(np.sqrt(8 / np.pi) * scale, rel=1e-9)
    assert result.predicted_fraction[0] == pytest.approx(chi(3).cdf(np.array([0.05, 0.1]) / scale), abs=1e-9)
    assert result.log_det[0] == pytest.approx(3 * np.log(4 / (3 * v)), rel=1e-9)
    assert not result.flagged[0]


def test_mean_error_against_carlson_rg():
    # Anisotropic bounds (wall anchors at three heights): E‖e‖ = √(8/π) R_G(λ₁, λ₂, λ₃).
    rng = np.random.default_rng(3)
    anchors = np.array([[0, 2, 0.4], [0, 9, 2.6], [12, 1, 1.5], [12, 8, 0.5], [5, 0, 2.8], [7, 10, 1.0]], float)
    tags = rng.uniform([1, 1, 0.3], [11, 9, 2.7], size=(20, 3))
    exact = []
    for tag in tags:
        _, cov, _ = hand_bound(anchors, tag, DECAWAVE, 5, prior_std=50.0)
        exact.append(np.sqrt(8 / np.pi) * elliprg(*np.linalg.eigvalsh(cov)))
    default = screen_placements(anchors, tags, DECAWAVE, 5, per_tag=True, prior_std=50.0)
    fine = screen_placements(anchors, tags, DECAWAVE, 5, per_tag=True, prior_std=50.0, sphere_order=41)
    np.testing.assert_allclose(default.per_tag_mean_error[0], exact, rtol=2e-2)  # order 7: docs/placement.md
    np.testing.assert_allclose(fine.per_tag_mean_error[0], exact, rtol=1e-6)
    assert default.mean_error[0] == pytest.approx(np.mean(default.per_tag_mean_error[0]), rel=1e-12)


@pytest.mark.parametrize("device", [DECAWAVE, BIASED], ids=["zero-mean", "affine-bias"])
def test_predicted_fraction_and_mean_against_gaussian_monte_carlo(device):
    anchors = np.array([[0, 0, 0.5], [10, 0, 2.5], [10, 8, 0.5], [0, 8, 2.5], [5, 0, 1.5], [5, 8, 2.9]], float)
    tag = np.array([2.5, 6.0, 1.0])
    _, cov, bias = hand_bound(anchors, tag, device, 3, prior_std=30.0)
    if device is BIASED:
        assert np.linalg.norm(bias) > 0.02  # the bias matters at the thresholds below
    thresholds = np.array([0.04, 0.08, 0.15])
    result = screen_placements(anchors, tag[None], device, 3, thresholds=thresholds, prior_std=30.0,
                               fraction_order=31)
    samples = np.random.default_rng(0).multivariate_normal(bias, cov, size=400_000)
    norms = np.linalg.norm(samples, axis=1)
    simulated = (norms[:, None] <= thresholds).mean(axis=0)
    standard_error = np.sqrt(simulated * (1 - simulated) / len(norms))
    np.testing.assert_array_less(np.abs(result.predicted_fraction[0] - simulated), 4 * standard_error + 1e-3)
    assert result.mean_error[0] == pytest.approx(norms.mean(), rel=4 * norms.std() / norms.mean() / 600 + 2e-3)


def simulate_errors(anchors, tag, device, repeats, n, fusion):
    """Position errors [m] of ``n`` independent simulations of one tag point (real perturbation, LM)."""
    ideal = np.repeat(ap.ideal_ranges(anchors, tag[None]), n, axis=0)
    ranges = perturb_ranges(ideal, device, repeats, tag_keys(12345, np.arange(n)), "per-pair")
    if fusion == "mean-position":
        return ap.locate(anchors, ranges).mean(axis=1) - tag
    return ap.locate(anchors, ranges.mean(axis=1)) - tag


CORNERS = np.array(list(itertools.product([0.0, 10.0], [0.0, 8.0], [0.0, 3.0])))


@pytest.mark.parametrize("fusion", ["mean-position", "mean-range"])
def test_bound_matches_simulated_covariance(fusion):
    # Eight anchors at the corners of a 10 × 8 × 3 m room, one tag point simulated 6 000 times.
    tag = np.array([4.0, 3.0, 1.2])
    repeats, n = 4, 6000
    errors = simulate_errors(CORNERS, tag, DECAWAVE, repeats, n, fusion)
    _, cov, _ = hand_bound(CORNERS, tag, DECAWAVE, repeats)
    # Sampling error of a covariance entry: √((C_ii C_jj + C_ij²)/n).
    se = np.sqrt((np.outer(np.diag(cov), np.diag(cov)) + cov**2) / n)
    np.testing.assert_array_less(np.abs(np.cov(errors.T) - cov), 4 * se)
    np.testing.assert_array_less(np.abs(errors.mean(axis=0)), 4 * np.sqrt(np.diag(cov) / n))
    result = screen_placements(CORNERS, tag[None], DECAWAVE, repeats, prior_std=1e6)
    norms = np.linalg.norm(errors, axis=1)
    assert result.mean_error[0] == pytest.approx(norms.mean(), abs=4 * norms.std() / np.sqrt(n) + 0.01 * norms.mean())


def test_affine_bias_shifts_the_mean_by_its_linearised_projection():
    # Valid while the bias is small against the bound's weakest standard deviation (≈ 0.09 m in z
    # here); a 0.05 m offset already bends the z mean by ≈ 15 % (docs/placement.md).
    device = DECAWAVE.model_copy(update={"bias_offset": 0.01, "bias_scale": 0.002})
    tag = np.array([4.0, 3.0, 1.2])
    n = 6000
    errors = simulate_errors(CORNERS, tag, device, 4, n, "mean-range")
    _, cov, bias = hand_bound(CORNERS, tag, device, 4)
    assert np.linalg.norm(bias) > 0.01
    np.testing.assert_array_less(np.abs(errors.mean(axis=0) - bias), 4 * np.sqrt(np.diag(cov) / n) + 0.05 * np.abs(bias))


def test_weak_geometry_is_flagged_and_penalised_not_fatal():
    tags = np.array([[3.0, 3.0, 1.0], [5.0, 2.0, 2.0], [2.0, 4.0, 1.5]])
    flat = np.array([[0, 0, 2.5], [8, 0, 2.5], [8, 6, 2.5], [0, 6, 2.5]], float)
    lifted = flat.copy()
    lifted[0, 2] += 0.05
    line = np.array([[0, 0, 1.0], [2, 0, 1.0], [5, 0, 1.0], [8, 0, 1.0]], float)
    on_anchor = np.array([[3.0, 3.0, 1.0], [8, 0, 0.5], [8, 6, 2.5], [0, 6, 0.3]], float)
    single = np.array([[0, 0, 1.0]] * 4)
    result = screen_placements(np.stack([flat, lifted, line, on_anchor, single]), tags, DECAWAVE, 10,
                               thresholds=[0.3], per_tag=True)
    for name in ("mean_error", "predicted_fraction", "log_det", "per_tag_mean_error"):
        assert np.isfinite(getattr(result, name)).all(), name
    assert result.coplanar.tolist() == [True, False, True, False, True]
    # The mirror through z = 2.5 m is 2h = 3, 1 and 2 m away: half the time, by the penalty.
    bound = result.per_tag_mean_error[1]  # lifted by 5 cm: nearly the flat set's bound, no mirror
    np.testing.assert_allclose(result.per_tag_mean_error[0], 0.5 * bound + 0.5 * np.array([3.0, 1.0, 2.0]), rtol=0.03)
    assert result.mean_error[0] > 3 * result.mean_error[1]
    assert result.predicted_fraction[0, 0] <= 0.5 * result.predicted_fraction[1, 0] + 1e-12
    assert result.ill_conditioned[2] == 3 and result.ill_conditioned[4] == 3  # no direction across the line
    assert result.tag_on_anchor.tolist() == [0, 0, 0, 1, 0]
    assert result.flagged.tolist() == [True, False, True, True, True]
    assert result.planarity[1] > 0.01 and result.planarity[0] < 1e-9


def test_batches_and_order_do_not_change_numbers():
    rng = np.random.default_rng(5)
    candidates = rng.uniform([0, 0, 0], [10, 8, 3], size=(15, 3))
    sets = candidates[np.array([rng.choice(15, 5, replace=False) for _ in range(40)])]
    tags = rng.uniform([1, 1, 0.5], [9, 7, 2.5], size=(30, 3))
    whole = screen_placements(sets, tags, DECAWAVE, 20, thresholds=[0.2, 0.4])
    pieces = screen_placements(sets, tags, DECAWAVE, 20, thresholds=[0.2, 0.4], block=7)
    order = rng.permutation(40)
    shuffled = screen_placements(sets[order], tags, DECAWAVE, 20, thresholds=[0.2, 0.4])
    for name in ("mean_error", "predicted_fraction", "log_det", "ill_conditioned", "coplanar"):
        np.testing.assert_array_equal(getattr(pieces, name), getattr(whole, name))
        np.testing.assert_allclose(getattr(shuffled, name), getattr(whole, name)[order], rtol=1e-13, atol=0)


@pytest.mark.parametrize("bias_mode", ["per-pair", "per-measurement"])
def test_repeats_average_the_terms_the_bias_mode_says(bias_mode):
    anchors = np.array([[0, 0, 0.5], [10, 0, 2.5], [10, 8, 0.5], [0, 8, 2.5]], float)
    tag = np.array([4.0, 3.0, 1.5])
    for repeats in (1, 100):
        _, cov, _ = hand_bound(anchors, tag, DECAWAVE, repeats, bias_mode, prior_std=1e6)
        exact = np.sqrt(8 / np.pi) * elliprg(*np.linalg.eigvalsh(cov))
        predicted = screen_placements(anchors, tag[None], DECAWAVE, repeats, bias_mode, prior_std=1e6, sphere_order=41)
        assert predicted.mean_error[0] == pytest.approx(exact, rel=1e-6)
    one, hundred = (screen_placements(anchors, tag[None], DECAWAVE, r, bias_mode, prior_std=1e6).mean_error[0]
                    for r in (1, 100))
    if bias_mode == "per-pair":
        assert hundred > 0.85 * one  # A²/3 dominates and does not average out over a pair's repeats
    else:
        assert hundred == pytest.approx(one / 10, rel=1e-3)  # everything averages: ∝ 1/√R


@pytest.mark.parametrize("kwargs, field", [
    ({"bias_mode": "sometimes"}, "bias_mode"),
    ({"thresholds": [0.3, -1.0]}, "thresholds"),
    ({"n_repeats": 0}, "n_repeats"),
    ({"prior_std": 0.0}, "prior_std"),
    ({"anchor_sets": np.zeros((2, 4, 2))}, "anchor_sets"),
    ({"tag_positions": np.zeros((0, 3))}, "tag_positions"),
])
def test_bad_input_names_the_field(kwargs, field):
    args = {"anchor_sets": tetrahedron([0, 0, 0], 2.0), "tag_positions": np.zeros((1, 3)), "device": DECAWAVE,
            "n_repeats": 5}
    args.update(kwargs)
    with pytest.raises(InputError) as info:
        screen_placements(**args)
    assert info.value.field == field
