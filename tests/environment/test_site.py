"""SiteEnvironment: inside, bounds, anchor places, tag points and path effects, by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from anchorplan.environment import (
    DEFAULT_MATERIALS,
    BoxEnvironment,
    PathEffects,
    Site,
    SiteEnvironment,
)
from anchorplan.models import Domain
from anchorplan.models._loading import validate_model


def _site(**fields) -> Site:
    data = {"outline": [[0, 0], [20, 0], [20, 10], [0, 10]], **fields}
    return validate_model(Site, data)


def test_box_environment_is_the_domain():
    domain = Domain(size=(10.0, 8.0, 3.0), origin=(1.0, -2.0, 0.0))
    box = BoxEnvironment(domain.minimum, domain.maximum)
    points = np.random.default_rng(1).uniform(-3, 12, (500, 3))
    np.testing.assert_array_equal(box.contains(points), domain.contains(points))
    np.testing.assert_array_equal(box.bounds, domain.bounds)
    effects = box.path_effects(points[:4], points[:7])
    assert effects.shape == (7, 4) and effects.is_clear and box.materials == ()
    assert box.path_lengths(points[:4], points[:7]).shape == (7, 4, 0)
    assert not box.crossings(points[:4], points[:7]).any()


def test_no_effects_is_clear():
    effects = PathEffects.none(3, 5)
    assert effects.is_clear and effects.line_of_sight.all() and (effects.condition_device == -1).all()


def test_bounds_and_contains_follow_rooms_and_holes():
    site = _site(height=3.0, rooms=[{"name": "hall", "polygon": [[10, 0], [20, 0], [20, 10], [10, 10]], "height": 6.0}],
                 holes=[[[2, 2], [4, 2], [4, 4], [2, 4]]])
    environment = SiteEnvironment(site)
    np.testing.assert_array_equal(environment.bounds, [[0, 0, 0], [20, 10, 6]])
    points = np.array([[5, 5, 2.9], [5, 5, 3.1], [15, 5, 5.9], [15, 5, 6.1], [3, 3, 1.0], [21, 5, 1.0], [20, 5, 1.0]])
    assert environment.contains(points).tolist() == [True, False, True, False, False, False, True]


def test_outer_wall_places_sit_on_the_inner_face_corner_to_corner():
    site = _site(outer_walls={"thickness": 0.3}, anchor_places={"walls": [{"walls": "outer", "heights": [2.0], "spacing": 5.0}]})
    places = SiteEnvironment(site).candidate_places()
    x, y = places.positions[:, 0], places.positions[:, 1]
    distance = np.minimum.reduce([x, 20 - x, y, 10 - y])
    np.testing.assert_allclose(distance, 0.15, atol=1e-12)
    # the inner corners are places, and each face is split evenly: 19.7 m in 4 steps, 9.7 m in 2
    assert {(round(a, 9), round(b, 9)) for a, b in zip(x, y)} >= {(0.15, 0.15), (19.85, 0.15), (19.85, 9.85), (0.15, 9.85)}
    south = np.sort(x[np.isclose(y, 0.15)])
    np.testing.assert_allclose(south, 0.15 + 19.7 / 4 * np.arange(5), atol=1e-12)
    assert len(places) == 4 + 2 * 3 + 2 * 1  # corners, inner points of the two long and two short faces
    assert set(places.planes) == {"wall:outline.0", "wall:outline.1", "wall:outline.2", "wall:outline.3"}


def test_interior_wall_faces_skip_doors_obstacles_and_keep_out():
    site = _site(
        walls=[{"id": "mid", "points": [[10, 0], [10, 10]], "thickness": 0.2,
                "openings": [{"position": 3.5, "width": 1.0}]}],
        obstacles=[{"polygon": [[10.05, 7.5], [12, 7.5], [12, 8.5], [10.05, 8.5]], "z": [0, 3]}],
        keep_out=[{"polygon": [[9, 5.5], [9.95, 5.5], [9.95, 6.5], [9, 6.5]]}],
        anchor_places={"walls": [{"walls": ["mid"], "heights": [1.0, 2.5], "spacing": 2.0}]},
    )
    places = SiteEnvironment(site).candidate_places()
    assert set(places.planes) == {"wall:mid"}
    got = {(round(p[0], 9), round(p[1], 9), p[2]) for p in places.positions}
    # faces at x = 9.9 and 10.1, every 2 m from y = 0 to 10; the ends are inside the outer walls
    expected = {(x, y, z) for x in (9.9, 10.1) for y in (2.0, 4.0, 6.0, 8.0) for z in (1.0, 2.5)}
    expected -= {(9.9, 4.0, 1.0), (10.1, 4.0, 1.0)}  # in the door (3.5–4.5 m, up to 2.1 m)
    expected -= {(10.1, 8.0, 1.0), (10.1, 8.0, 2.5)}  # inside the obstacle
    expected -= {(9.9, 6.0, 1.0), (9.9, 6.0, 2.5)}  # in the keep-out zone
    assert got == expected


def test_ceiling_grid_and_explicit_points():
    site = _site(anchor_places={"walls": [], "ceiling": {"spacing": 5.0, "drop": 0.1}, "points": [[1, 1, 1]]},
                 rooms=[{"name": "low", "polygon": [[0, 0], [10, 0], [10, 10], [0, 10]], "height": 2.5}])
    places = SiteEnvironment(site).candidate_places()
    ceiling = places.positions[places.planes == "ceiling"]
    np.testing.assert_allclose(np.sort(np.unique(ceiling[:, 0])), [2.5, 7.5, 12.5, 17.5])
    np.testing.assert_allclose(np.unique(ceiling[:, 1]), [2.5, 7.5])
    np.testing.assert_allclose(ceiling[:, 2], np.where(ceiling[:, 0] < 10, 2.4, 2.9))
    assert places.planes[-1] == "point" and places.positions[-1].tolist() == [1, 1, 1]


def test_tag_points_avoid_walls_and_obstacles():
    site = _site(
        walls=[{"points": [[10, 0], [10, 10]], "thickness": 1.2}],
        obstacles=[{"polygon": [[2, 2], [4, 2], [4, 4], [2, 4]], "z": [0, 1.5]}],
        tag_regions=[{"heights": [1.0, 2.0], "spacing": 1.0}, {"polygon": [[0, 0], [5, 0], [5, 5], [0, 5]], "heights": [0.5], "spacing": 2.5}],
    )
    points = SiteEnvironment(site).tag_points()
    at_1 = points[points[:, 2] == 1.0]
    at_2 = points[points[:, 2] == 2.0]
    # 200 cell centres; the wall (|x − 10| < 0.6) takes x = 9.5 and 10.5, the obstacle 4 more at 1 m
    assert len(at_2) == 200 - 20 and len(at_1) == 200 - 20 - 4
    # the second region's 2.5 m grid; (3.75, 3.75) is inside the obstacle at 0.5 m
    assert {tuple(p) for p in points[points[:, 2] == 0.5][:, :2]} == {(1.25, 1.25), (1.25, 3.75), (3.75, 1.25)}


def test_path_effects_sum_materials_as_documented():
    thickness = 0.2
    site = _site(
        walls=[{"points": [[10, 0], [10, 10]], "thickness": thickness, "material": "concrete"}],
        obstacles=[{"polygon": [[4, 4], [6, 4], [6, 6], [4, 6]], "z": [0, 3], "material": "metal"},
                   {"polygon": [[14, 4], [16, 4], [16, 6], [14, 6]], "z": [0, 3], "material": "wooden-shelf"}],
    )
    environment = SiteEnvironment(site)
    anchors = np.array([[1.0, 5.0, 1.5], [1.0, 9.0, 1.5]])
    tags = np.array([[19.0, 5.0, 1.5]])
    effects = environment.path_effects(anchors, tags)
    concrete, metal, shelf = DEFAULT_MATERIALS["concrete"], DEFAULT_MATERIALS["metal"], DEFAULT_MATERIALS["wooden-shelf"]
    # straight along y = 5: metal, the wall square on, the shelf
    assert effects.crossings[0, 0] == 3
    assert effects.bias[0, 0] == pytest.approx(metal.bias + shelf.bias + thickness * (math.sqrt(5.24) - 1.0), abs=1e-12)
    assert effects.sigma[0, 0] == pytest.approx(math.hypot(metal.sigma, shelf.sigma), abs=1e-12)
    assert effects.attenuation[0, 0] == pytest.approx(thickness * concrete.attenuation_per_metre, abs=1e-9)
    # from (1, 9): past the metal (y > 6 until x = 7.75), the wall at incidence atan(4 / 18) from its
    # normal, and the shelf (at x = 14…16 the path is at y = 6.11…5.67, inside y 4–6 from x = 14.5)
    incidence = math.atan2(4.0, 18.0)
    assert effects.crossings[0, 1] == 2
    assert effects.bias[0, 1] == pytest.approx(shelf.bias + thickness / math.cos(incidence) * concrete.bias_per_metre, abs=1e-12)
    lengths = environment.path_lengths(anchors, tags)
    names = [m.name for m in environment.materials]
    assert lengths[0, 0, names.index("metal")] == pytest.approx(2.0)
    assert environment.crossings(anchors, tags).tolist() == [[3, 2]]


def test_stand_in_device_is_indexed_per_pair():
    site = _site(
        walls=[{"points": [[10, 0], [10, 10]], "material": "nlos-wall"}],
        materials={"nlos-wall": {"device": "decawave-trek1000"}},
    )
    environment = SiteEnvironment(site)
    assert [d.name for d in environment.stand_in_devices] == ["decawave-trek1000"]
    effects = environment.path_effects(np.array([[1.0, 5.0, 1.0], [12.0, 5.0, 1.0]]), np.array([[19.0, 5.0, 1.0]]))
    assert effects.condition_device.tolist() == [[0, -1]]


def test_stand_in_from_a_calibrated_file_relative_to_the_scenario(tmp_path):
    import yaml

    device = {"accuracy": 0.1, "sigma_bin_edges": [0.0, 50.0], "sigma": [0.05]}
    (tmp_path / "fitted.yaml").write_text(yaml.safe_dump({"conditions": {
        "LOS": {"name": "fitted-los", **device}, "NLOS": {"name": "fitted-nlos", **device, "bias_offset": 0.3}}}))
    data = {"outline": [[0, 0], [20, 0], [20, 10], [0, 10]], "walls": [{"points": [[10, 0], [10, 10]], "material": "lab-wall"}],
            "materials": {"lab-wall": {"device": {"file": "fitted.yaml", "condition": "NLOS"}}}}
    site = validate_model(Site, data, context={"base_dir": str(tmp_path)})
    (stand_in,) = SiteEnvironment(site).stand_in_devices
    assert stand_in.name == "fitted-nlos" and stand_in.bias_offset == 0.3


def test_effects_do_not_depend_on_how_tags_are_split():
    site = validate_model(Site, {
        "outline": [[0, 0], [20, 0], [20, 10], [0, 10]],
        "walls": [{"points": [[10, 0], [10, 10]], "material": "concrete", "thickness": 0.2, "openings": [{"position": 4, "width": 1}]},
                  {"points": [[0, 5], [10, 5]], "material": "brick", "z": [0, 2]}],
        "obstacles": [{"polygon": [[13, 3], [15, 3], [15, 7], [13, 7]], "z": [0, 1.8], "material": "wooden-shelf"}]})
    environment = SiteEnvironment(site)
    tags = environment.tag_points()
    anchors = environment.candidate_places().positions
    whole = environment.path_effects(anchors, tags)
    parts = [environment.path_effects(anchors, tags[i:i + 37]) for i in range(0, len(tags), 37)]
    for name in ("bias", "sigma", "attenuation", "crossings", "condition_device"):
        np.testing.assert_array_equal(np.concatenate([getattr(p, name) for p in parts]), getattr(whole, name))
    assert 0 < whole.line_of_sight.mean() < 1
