"""The screen and the search with per-pair site effects: NLOS bias, added σ, lost ranges."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import elliprg

import anchorplan as ap
from anchorplan import InputError
from anchorplan.geometry import tag_grid
from anchorplan.placement import PairEffects, failure_error, screen_placements, search_placements
from anchorplan.placement._screen import make_setup, pair_terms, screen_indexed

DECAWAVE = ap.get_device_preset("decawave-trek1000")
ROOM = np.array([10.0, 8.0, 3.0])
TAGS = tag_grid(np.zeros(3), ROOM, (3, 3, 2))
ANCHORS = np.array([[0, 0, 0.5], [10, 0, 2.5], [10, 8, 0.5], [0, 8, 2.5], [5, 0, 1.5], [5, 8, 2.9]], float)
FIELDS = ("mean_error", "predicted_fraction", "log_det", "ill_conditioned", "tag_on_anchor", "coplanar",
          "planarity", "per_tag_mean_error")


def hand_bound(anchors, tag, device, repeats, added_sigma, added_bias, prior_std):
    """J⁻¹ and b of one tag with per-pair added σ and bias, written out pair by pair.

    v_k = A²/3 + (σ(d_k)² + s_k²)/R ('per-pair'), β_k = bias_offset + bias_scale·d_k + b_k,
    C = (δI + Σ u uᵀ/v)⁻¹, b = C Σ u β/v.
    """
    info = np.eye(3) / prior_std**2
    g = np.zeros(3)
    for anchor, s, bias in zip(anchors, added_sigma, added_bias):
        d = np.linalg.norm(tag - anchor)
        u = (tag - anchor) / d
        edges = np.asarray(device.sigma_bin_edges)
        sigma = device.sigma[min(np.searchsorted(edges, d, side="right") - 1, len(device.sigma) - 1)]
        v = device.accuracy**2 / 3 + (sigma**2 + s**2) / repeats
        info += np.outer(u, u) / v
        g += u * (device.bias_offset + device.bias_scale * d + bias) / v
    cov = np.linalg.inv(info)
    return cov, cov @ g


def random_effects(rng, n_tags, n_anchors, lost=0.0):
    usable = rng.random((n_tags, n_anchors)) >= lost
    return PairEffects(rng.uniform(0.0, 0.4, (n_tags, n_anchors)), rng.uniform(0.0, 0.35, (n_tags, n_anchors)),
                       usable)


def test_zero_effects_give_the_screen_without_effects_bit_for_bit():
    rng = np.random.default_rng(1)
    candidates = rng.uniform([0, 0, 0], ROOM, size=(14, 3))
    sets = np.array([rng.choice(14, 5, replace=False) for _ in range(60)])
    for device in (DECAWAVE, DECAWAVE.model_copy(update={"bias_offset": 0.02, "bias_scale": 0.003})):
        setup = make_setup(TAGS, device, 10, "per-pair", [0.2, 0.4])
        plain = screen_indexed(pair_terms(candidates, TAGS, device, 10, "per-pair"), sets, setup, per_tag=True)
        zero = screen_indexed(pair_terms(candidates, TAGS, device, 10, "per-pair", PairEffects.none(len(TAGS), 14)),
                              sets, setup, per_tag=True)
        for name in FIELDS:
            np.testing.assert_array_equal(getattr(zero, name), getattr(plain, name), err_msg=name)
        assert plain.failed is None and (zero.failed == 0).all()
        np.testing.assert_array_equal(zero.penalised_mean_error, plain.mean_error)
    # The public screen and the search take the same path.
    effects = PairEffects.none(len(TAGS), 6)
    stacked = PairEffects(effects.bias[None], effects.sigma[None], effects.usable[None])
    one = screen_placements(ANCHORS, TAGS, DECAWAVE, 10, thresholds=[0.2], pair_effects=stacked, per_tag=True)
    ref = screen_placements(ANCHORS, TAGS, DECAWAVE, 10, thresholds=[0.2], per_tag=True)
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(one, name), getattr(ref, name), err_msg=name)
    labels = np.array(["p"] * 14, dtype=object)
    found = search_placements(candidates, labels, TAGS, DECAWAVE, 10, 4, enumeration_limit=0, restarts=2,
                              pair_effects=PairEffects.none(len(TAGS), 14))
    base = search_placements(candidates, labels, TAGS, DECAWAVE, 10, 4, enumeration_limit=0, restarts=2)
    assert [p.indices.tolist() for p in found] == [p.indices.tolist() for p in base]
    assert [p.objective_value for p in found] == [p.objective_value for p in base]
    assert all(p.localized_fraction == 1.0 for p in found)


def test_added_sigma_inflates_the_error_as_the_hand_formula_says():
    # Zero bias: E‖e‖ = √(8/π) R_G(λ(C)) exactly (Carlson), C from the per-pair variances.
    tag = np.array([3.0, 5.0, 1.2])
    added = np.array([0.0, 0.8, 0.8, 0.0, 0.5, 0.0])  # three pairs behind walls
    effects = PairEffects(np.zeros((1, 1, 6)), added[None, None], np.ones((1, 1, 6), bool))
    with_walls = screen_placements(ANCHORS, tag[None], DECAWAVE, 4, pair_effects=effects, prior_std=40.0,
                                   sphere_order=41, thresholds=[0.1])
    clear = screen_placements(ANCHORS, tag[None], DECAWAVE, 4, prior_std=40.0, sphere_order=41, thresholds=[0.1])
    cov, bias = hand_bound(ANCHORS, tag, DECAWAVE, 4, added, np.zeros(6), 40.0)
    assert not bias.any()
    exact = np.sqrt(8 / np.pi) * elliprg(*np.linalg.eigvalsh(cov))
    assert with_walls.mean_error[0] == pytest.approx(exact, rel=1e-6)
    assert with_walls.mean_error[0] > 1.2 * clear.mean_error[0]
    assert with_walls.predicted_fraction[0, 0] < clear.predicted_fraction[0, 0]
    assert with_walls.log_det[0] == pytest.approx(-np.log(np.linalg.det(cov)), rel=1e-10)


def test_path_bias_and_sigma_against_a_gaussian_monte_carlo():
    tag = np.array([2.5, 6.0, 1.0])
    added_sigma = np.array([0.0, 0.35, 0.0, 0.14, 0.0, 0.0])
    added_bias = np.array([0.0, 0.38, 0.0, 0.19, 0.0, 0.0])  # metal and wooden shelf (UTIL)
    effects = PairEffects(added_bias[None, None], added_sigma[None, None], np.ones((1, 1, 6), bool))
    thresholds = np.array([0.05, 0.1, 0.2])
    result = screen_placements(ANCHORS, tag[None], DECAWAVE, 3, thresholds=thresholds, prior_std=30.0,
                               fraction_order=31, pair_effects=effects)
    cov, bias = hand_bound(ANCHORS, tag, DECAWAVE, 3, added_sigma, added_bias, 30.0)
    assert np.linalg.norm(bias) > 0.05  # the NLOS bias matters at these thresholds
    samples = np.random.default_rng(0).multivariate_normal(bias, cov, size=400_000)
    norms = np.linalg.norm(samples, axis=1)
    simulated = (norms[:, None] <= thresholds).mean(axis=0)
    standard_error = np.sqrt(simulated * (1 - simulated) / len(norms))
    np.testing.assert_array_less(np.abs(result.predicted_fraction[0] - simulated), 4 * standard_error + 1e-3)
    assert result.mean_error[0] == pytest.approx(norms.mean(), rel=2e-3)
    clear = screen_placements(ANCHORS, tag[None], DECAWAVE, 3, prior_std=30.0)
    assert result.mean_error[0] > clear.mean_error[0] + 0.5 * np.linalg.norm(bias)


def test_a_tag_with_three_usable_anchors_fails():
    rng = np.random.default_rng(2)
    tags = rng.uniform([1, 1, 0.5], [9, 7, 2.5], size=(7, 3))
    usable = np.ones((len(tags), 6), bool)
    usable[2, [0, 3, 5]] = False  # 3 usable: failed
    usable[4, [1, 2, 3, 4]] = False  # 2 usable: failed
    usable[5, [1]] = False  # 5 usable: localized
    usable[6, [0, 4]] = False  # 4 usable: localized
    effects = PairEffects(np.zeros(usable.shape)[None], np.zeros(usable.shape)[None], usable[None])
    prior = 20.0
    result = screen_placements(ANCHORS, tags, DECAWAVE, 10, thresholds=[0.3], per_tag=True, prior_std=prior,
                               pair_effects=effects)
    assert result.failed.tolist() == [2]
    assert result.localized_fraction[0] == pytest.approx(5 / 7)
    per_tag = result.per_tag_mean_error[0]
    assert np.isinf(per_tag[[2, 4]]).all() and np.isfinite(per_tag[[0, 1, 3, 5, 6]]).all()
    # Each localized tag: the screen of its usable anchors alone (independent placements).
    alone = [screen_placements(ANCHORS[usable[t]], tags[t][None], DECAWAVE, 10, thresholds=[0.3], prior_std=prior)
             for t in (0, 1, 3, 5, 6)]
    np.testing.assert_allclose(per_tag[[0, 1, 3, 5, 6]], [a.mean_error[0] for a in alone], rtol=1e-12)
    assert result.mean_error[0] == pytest.approx(np.mean([a.mean_error[0] for a in alone]), rel=1e-12)
    # Failed tags count 0 in F and the prior's error in the search's key.
    assert result.predicted_fraction[0, 0] == pytest.approx(sum(a.predicted_fraction[0, 0] for a in alone) / 7,
                                                            rel=1e-12)
    expected_key = (sum(a.mean_error[0] for a in alone) + 2 * np.sqrt(8 / np.pi) * prior) / 7
    assert result.penalised_mean_error[0] == pytest.approx(expected_key, rel=1e-12)
    assert failure_error(prior) == pytest.approx(np.sqrt(8 / np.pi) * prior)
    # And the prior's log det, 3 log δ, in the information.
    all_six = screen_placements(ANCHORS, tags, DECAWAVE, 10, prior_std=prior, per_tag=True)
    assert result.log_det[0] < all_six.log_det[0]
    assert result.ill_conditioned[0] == 0  # failed tags are counted as failed, not as ill-conditioned


def test_a_tag_whose_usable_anchors_are_coplanar_gets_the_mirror_penalty():
    # Five anchors, four of them on the wall y = 0; the tag does not reach the fifth.
    anchors = np.array([[1, 0, 0.5], [9, 0, 0.5], [9, 0, 2.5], [1, 0, 2.5], [5, 8, 1.5]], float)
    tag = np.array([5.0, 3.0, 1.0])
    usable = np.array([[True, True, True, True, False]])
    effects = PairEffects(np.zeros((1, 1, 5)), np.zeros((1, 1, 5)), usable[None])
    masked = screen_placements(anchors, tag[None], DECAWAVE, 10, thresholds=[0.3], pair_effects=effects, per_tag=True)
    wall_only = screen_placements(anchors[:4], tag[None], DECAWAVE, 10, thresholds=[0.3],
                                  prior_std=masked.prior_std)
    assert wall_only.coplanar[0] and not masked.coplanar[0]  # the placement is not flat; the tag's anchors are
    assert masked.mean_error[0] == pytest.approx(wall_only.mean_error[0], rel=1e-12)
    assert masked.mean_error[0] >= 0.5 * 2 * 3.0  # half the time the mirror, 2 × 3 m away
    assert masked.predicted_fraction[0, 0] == pytest.approx(wall_only.predicted_fraction[0, 0], rel=1e-12)


def random_instance(seed, n_candidates):
    rng = np.random.default_rng(seed)
    face = rng.integers(0, 5, n_candidates)
    points = rng.uniform([0, 0, 0.3], [10, 8, 2.9], size=(n_candidates, 3))
    for f, (axis, value) in enumerate([(1, 0.0), (1, 8.0), (0, 0.0), (0, 10.0), (2, 3.0)]):
        points[face == f, axis] = value
    return points, np.array(["y-min", "y-max", "x-min", "x-max", "z-max"], dtype=object)[face]


@pytest.mark.parametrize("behind", ["large-sigma", "unusable", "nlos-bias"])
@pytest.mark.parametrize("limit", [0, 10**6], ids=["search", "enumeration"])
def test_the_search_avoids_candidates_behind_a_wall(behind, limit):
    points, labels = random_instance(21, 22)
    walled = points[:, 0] > 6.5  # a wall at x = 6.5 m between these places and every tag point
    plain = search_placements(points, labels, TAGS, DECAWAVE, 10, 5, enumeration_limit=limit, restarts=2, seed=1)
    assert walled[plain[0].indices].any()  # the open room would use them
    shape = (len(TAGS), len(points))
    sigma = np.where(walled, 3.0 if behind == "large-sigma" else 0.0, 0.0) * np.ones(shape)
    bias = np.where(walled, 0.5 if behind == "nlos-bias" else 0.0, 0.0) * np.ones(shape)
    usable = ~walled if behind == "unusable" else np.ones(len(points), bool)
    effects = PairEffects(bias, sigma, usable * np.ones(shape, bool))
    found = search_placements(points, labels, TAGS, DECAWAVE, 10, 5, enumeration_limit=limit, restarts=2, seed=1,
                              pair_effects=effects)
    assert not walled[found[0].indices].any()
    assert found[0].localized_fraction == 1.0
    assert found[0].objective_value > plain[0].objective_value  # the wall costs accuracy


def test_coverage_counts_tags_without_four_anchors_as_misses():
    points, labels = random_instance(22, 16)
    # The east half of the tag points hears only the candidates with x > 5 m, the west half only x < 5 m.
    east = TAGS[:, 0] > 5.0
    usable = east[:, None] == (points[:, 0] > 5.0)[None, :]
    effects = PairEffects(np.zeros(usable.shape), np.zeros(usable.shape), usable)
    found = search_placements(points, labels, TAGS, DECAWAVE, 10, 4, objective="coverage", threshold=[0.5],
                              pair_effects=effects)
    top = found[0]
    # Four anchors cannot give both halves four each: at best one half is localized.
    assert top.localized_fraction <= max(east.mean(), 1 - east.mean()) + 1e-12
    assert top.predicted_fraction[0] <= top.localized_fraction + 1e-12
    eight = search_placements(points, labels, TAGS, DECAWAVE, 10, 8, objective="coverage", threshold=[0.5],
                              pair_effects=effects, enumeration_limit=0)
    assert eight[0].localized_fraction == 1.0 and eight[0].predicted_fraction[0] > top.predicted_fraction[0]


@pytest.mark.parametrize("change, field", [
    ({"usable": np.ones((18, 9), bool)}, "pair_effects.usable"),
    ({"usable": np.ones((18, 10))}, "pair_effects.usable"),
    ({"sigma": -np.ones((18, 10))}, "pair_effects.sigma"),
    ({"bias": np.full((18, 10), np.nan)}, "pair_effects.bias"),
    ({"sigma": np.zeros((18, 11))}, "pair_effects.sigma"),
])
def test_bad_effects_name_the_field(change, field):
    points, labels = random_instance(23, 10)
    arrays = {"bias": np.zeros((18, 10)), "sigma": np.zeros((18, 10)), "usable": np.ones((18, 10), bool)}
    arrays.update(change)
    with pytest.raises(InputError) as info:
        search_placements(points, labels, TAGS, DECAWAVE, 10, 4, pair_effects=PairEffects(**arrays))
    assert info.value.field == field and "\n" not in str(info.value)


def test_lost_pairs_may_hold_any_value():
    points, labels = random_instance(24, 12)
    usable = np.ones((len(TAGS), 12), bool)
    usable[:, :3] = False
    sigma = np.where(usable, 0.1, np.inf)
    bias = np.where(usable, 0.0, np.nan)
    found = search_placements(points, labels, TAGS, DECAWAVE, 10, 4, pair_effects=PairEffects(bias, sigma, usable))
    same = search_placements(points[3:], labels[3:], TAGS, DECAWAVE, 10, 4,
                             pair_effects=PairEffects(bias[:, 3:], sigma[:, 3:], usable[:, 3:]))
    assert (found[0].indices >= 3).all()
    np.testing.assert_array_equal(found[0].indices - 3, same[0].indices)
    assert found[0].objective_value == pytest.approx(same[0].objective_value, rel=1e-12)
    assert np.isfinite(found[0].objective_value)


def test_tags_in_clear_view_keep_the_zero_mean_rule_beside_biased_ones():
    rng = np.random.default_rng(3)
    tags = rng.uniform([1, 1, 0.5], [9, 7, 2.5], size=(9, 3))
    bias = np.zeros((len(tags), 6))
    bias[::2, 1] = 0.3  # every other tag behind a wall from anchor 1
    effects = PairEffects(bias[None], np.zeros_like(bias)[None], np.ones_like(bias, bool)[None])
    mixed = screen_placements(ANCHORS, tags, DECAWAVE, 10, thresholds=[0.2], per_tag=True, pair_effects=effects)
    clear = screen_placements(ANCHORS, tags, DECAWAVE, 10, thresholds=[0.2], per_tag=True)
    np.testing.assert_array_equal(mixed.per_tag_mean_error[0, 1::2], clear.per_tag_mean_error[0, 1::2])
    assert (mixed.per_tag_mean_error[0, ::2] > clear.per_tag_mean_error[0, ::2]).all()


def test_a_bounded_solver_is_not_penalised_for_mirror_images_outside_its_box():
    # Anchors all at 2.5 m (a ring below the ceiling): the mirror of a tag at height z is at 5 − z.
    ring = np.array([[0, 0, 2.5], [10, 0, 2.5], [10, 8, 2.5], [0, 8, 2.5], [5, 0, 2.5]], float)
    tags = np.array([[3.0, 3.0, 1.0], [6.0, 5.0, 1.5], [5.0, 4.0, 2.3]])  # mirrors at 4.0, 3.5, 2.7 m
    box = np.array([[0.0, 0.0, 0.0], ROOM])
    free = screen_placements(ring, tags, DECAWAVE, 10, thresholds=[0.3], per_tag=True, prior_std=20.0)
    bounded = screen_placements(ring, tags, DECAWAVE, 10, thresholds=[0.3], per_tag=True, prior_std=20.0,
                                bounds=box)
    assert free.coplanar[0] and bounded.coplanar[0]
    # Above the 3 m ceiling by more than the error: the bound alone (the lifted set's, nearly).
    lifted = ring.copy()
    lifted[4, 2] = 2.45
    bound = screen_placements(lifted, tags, DECAWAVE, 10, per_tag=True, prior_std=20.0).per_tag_mean_error[0]
    np.testing.assert_allclose(bounded.per_tag_mean_error[0, :2], bound[:2], rtol=0.05)
    assert (free.per_tag_mean_error[0, :2] > 5 * bounded.per_tag_mean_error[0, :2]).all()
    assert bounded.per_tag_mean_error[0, 2] == free.per_tag_mean_error[0, 2]  # 2.7 m: inside, penalised
    assert bounded.predicted_fraction[0, 0] > free.predicted_fraction[0, 0]
    with pytest.raises(InputError) as info:
        screen_placements(ring, tags, DECAWAVE, 10, bounds=box[::-1])
    assert info.value.field == "bounds"
