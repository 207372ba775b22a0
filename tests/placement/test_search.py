"""The placement search: optimality against enumeration, constraints, options, determinism."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import anchorplan as ap
from anchorplan import InputError
from anchorplan.geometry import tag_grid
from anchorplan.placement import objective_keys, screen_placements, search_placements
from anchorplan.placement._constraints import check_options
from anchorplan.placement._screen import make_setup, pair_terms
from anchorplan.placement._search import OBJECTIVES, _Problem

DECAWAVE = ap.get_device_preset("decawave-trek1000")
ROOM = np.array([10.0, 8.0, 3.0])
TAGS = tag_grid(np.zeros(3), ROOM, (3, 3, 2))


def random_instance(seed, n_candidates):
    """Candidates on the four walls (random heights) and the ceiling of the 10 × 8 × 3 m room."""
    rng = np.random.default_rng(seed)
    face = rng.integers(0, 5, n_candidates)
    points = rng.uniform([0, 0, 0.3], [10, 8, 2.9], size=(n_candidates, 3))
    points[face == 0, 1] = 0.0
    points[face == 1, 1] = 8.0
    points[face == 2, 0] = 0.0
    points[face == 3, 0] = 10.0
    points[face == 4, 2] = 3.0
    labels = np.array(["y-min", "y-max", "x-min", "x-max", "z-max"], dtype=object)[face]
    return points, labels


def exhaustive(points, n_anchors, objective="mean-error", threshold=None):
    """Best key over every subset, scored by the public screen (independent of the search)."""
    sets = np.array(list(itertools.combinations(range(len(points)), n_anchors)))
    result = screen_placements(points[sets], TAGS, DECAWAVE, 10, thresholds=threshold)
    keys = objective_keys(result, objective, None if threshold is None else threshold[0])
    return sets[np.argmin(keys)], keys.min()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_search_is_within_two_percent_of_the_exhaustive_optimum(seed):
    points, labels = random_instance(seed, 16)
    best_set, best = exhaustive(points, 4)
    found = search_placements(points, labels, TAGS, DECAWAVE, 10, 4, enumeration_limit=0, restarts=2, seed=seed)
    assert found[0].objective_value <= best * 1.02
    assert found[0].objective_value >= best * (1 - 1e-12)  # nothing beats the optimum
    exact = search_placements(points, labels, TAGS, DECAWAVE, 10, 4, seed=seed)
    assert exact[0].found_by == "enumeration"
    np.testing.assert_array_equal(exact[0].indices, np.sort(best_set))
    assert exact[0].objective_value == pytest.approx(best, rel=1e-12)


def test_lazy_greedy_equals_plain_greedy_on_log_det():
    points, labels = random_instance(4, 20)
    setup = make_setup(TAGS, DECAWAVE, 10, "per-pair", None)
    pairs = pair_terms(points, TAGS, DECAWAVE, 10, "per-pair")
    constraints = check_options(points, labels, 5, "log-det", OBJECTIVES, (), 1, 0, 0, 0.0, (), None)
    lazy = _Problem(points, labels, setup, pairs, constraints, "log-det", None).greedy_log_det()
    chosen: list[int] = []
    for _ in range(5):
        options = [c for c in range(20) if c not in chosen]
        # Each step's set scored afresh by the public screen (no stale bounds).
        result = screen_placements(points[[chosen + [c] for c in options]], TAGS, DECAWAVE, 10, coplanar_tolerance=0.0)
        chosen.append(options[int(np.argmax(result.log_det))])
    assert lazy == chosen


@pytest.mark.parametrize("limit", [0, 10**6], ids=["search", "enumeration"])
def test_constraints_hold(limit):
    points, labels = random_instance(7, 18)
    spacing = 2.5
    fixed = (0, 7)
    assert np.linalg.norm(points[0] - points[7]) >= spacing and labels[0] != labels[7]
    found = search_placements(points, labels, TAGS, DECAWAVE, 10, 5, fixed=fixed, min_spacing=spacing,
                              max_per_face=2, enumeration_limit=limit, finalists=4, seed=1)
    assert 1 <= len(found) <= 4
    assert len({tuple(p.indices) for p in found}) == len(found)
    assert [p.objective_value for p in found] == sorted(p.objective_value for p in found)
    for placement in found:
        assert set(fixed) <= set(placement.indices.tolist())
        assert len(set(placement.indices.tolist())) == 5
        gaps = np.linalg.norm(placement.positions[:, None] - placement.positions[None], axis=-1)
        assert gaps[np.triu_indices(5, 1)].min() >= spacing
        assert np.unique(placement.labels, return_counts=True)[1].max() <= 2
        np.testing.assert_array_equal(placement.positions, points[placement.indices])
        np.testing.assert_array_equal(placement.labels, labels[placement.indices])


def test_only_the_given_faces_are_used():
    points, labels = random_instance(8, 30)
    walls = labels != "z-max"
    found = search_placements(points[walls], labels[walls], TAGS, DECAWAVE, 10, 4, enumeration_limit=0, restarts=1)
    assert "z-max" not in set(found[0].labels)
    assert (found[0].positions[:, 2] < 3.0).all()


@pytest.mark.parametrize("objective", ["log-det", "coverage"])
def test_other_objectives(objective):
    points, labels = random_instance(9, 14)
    threshold = [0.15, 0.3]
    found = search_placements(points, labels, TAGS, DECAWAVE, 10, 4, objective=objective, threshold=threshold,
                              enumeration_limit=0, restarts=2)
    best_set, best = exhaustive(points, 4, objective, threshold if objective == "coverage" else None)
    top = found[0]
    assert top.thresholds == (0.15, 0.3) and len(top.predicted_fraction) == 2
    if objective == "log-det":
        assert top.objective_value == pytest.approx(top.log_det)
        assert -top.objective_value <= best + 0.02 * abs(best)
    else:
        assert top.objective_value == pytest.approx(top.predicted_fraction[0])
        assert 1 - top.objective_value <= best + 0.02


def test_same_seed_same_placements():
    points, labels = random_instance(10, 40)
    runs = [search_placements(points, labels, TAGS, DECAWAVE, 10, 5, enumeration_limit=0, seed=s) for s in (3, 3)]
    assert [p.indices.tolist() for p in runs[0]] == [p.indices.tolist() for p in runs[1]]
    assert [p.objective_value for p in runs[0]] == [p.objective_value for p in runs[1]]


@pytest.mark.parametrize("options, field", [
    ({"objective": "best"}, "options.objective"),
    ({"finalists": 0}, "options.finalists"),
    ({"restarts": -1}, "options.restarts"),
    ({"min_spacing": 20.0}, "options.min_spacing"),
    ({"min_spacing": -1.0}, "options.min_spacing"),
    ({"fixed": (99,)}, "options.fixed"),
    ({"fixed": (1, 1)}, "options.fixed"),
    ({"objective": "coverage"}, "options.threshold"),
    ({"max_per_face": 0}, "options.max_per_face"),
])
def test_bad_options_name_the_field(options, field):
    points, labels = random_instance(11, 12)
    with pytest.raises(InputError) as info:
        search_placements(points, labels, TAGS, DECAWAVE, 10, 4, **options)
    assert info.value.field == field
    assert "\n" not in str(info.value)


def test_per_face_limit_that_leaves_too_few_places():
    points, labels = random_instance(12, 12)
    with pytest.raises(InputError) as info:
        search_placements(points, labels, TAGS, DECAWAVE, 10, 6, max_per_face=1)
    assert info.value.field == "options.max_per_face"
