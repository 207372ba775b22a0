"""Design runs on a site: walls between tags and anchors, lost ranges, the new result columns."""

import copy

import numpy as np
import pytest

import anchorplan as ap
from anchorplan._errors import InputError
from anchorplan.environment import DEFAULT_MATERIALS
from anchorplan.models._loading import validate_model

ANCHORS = [[1.0, 1.0, 2.5], [6.5, 1.0, 1.0], [1.0, 7.0, 1.0], [6.5, 7.0, 2.5], [3.5, 4.0, 2.8], [1.0, 4.0, 0.5]]

#: A 12 x 8 x 3 m room; every anchor west of x = 7 m, the tags east of x = 9 m.
SITE = {
    "outline": [[0, 0], [12, 0], [12, 8], [0, 8]],
    "height": 3.0,
    "tag_regions": [{"polygon": [[9, 2], [11, 2], [11, 6], [9, 6]], "heights": [1.0, 1.6], "spacing": 0.5}],
    "anchor_places": {"walls": [], "points": ANCHORS},
}
#: A concrete wall at x = 8 m, floor to ceiling, between the tags and every anchor.
WALL = {"id": "concrete", "points": [[8, 0], [8, 8]], "thickness": 0.2, "material": "concrete"}

SCENARIO = {
    "name": "walled",
    "site": SITE,
    "arrangements": [{"strategy": "even-fill", "options": {"planes": ["point"]}}],
    "anchors": {"minimum": 6, "maximum": 6},
    "target": {"error_thresholds": [0.2], "cdf_thresholds": [0.1, 0.2, 0.4]},
    "simulation": {"repeats": [10]},
    "seed": 3,
}


def _scenario(walls=(), **device) -> ap.Scenario:
    data = copy.deepcopy(SCENARIO)
    data["site"]["walls"] = list(walls)
    if device:
        data["devices"] = [{**ap.get_device_preset("decawave-trek1000").model_dump(), **device}]
    return ap.Scenario.model_validate(data)


def test_a_concrete_wall_between_the_tags_and_every_anchor_lowers_their_F():
    clear, walled = ap.design(_scenario()), ap.design(_scenario([WALL]))
    open_row, wall_row = clear.combinations.iloc[0], walled.combinations.iloc[0]
    assert open_row["n_anchors_los"] == 6 and wall_row["n_anchors_los"] == 0
    assert wall_row["n_anchors_in_range"] == 6  # no link margin: attenuated, not lost
    for threshold in ("0.1", "0.2", "0.4"):
        assert wall_row[f"F_{threshold}"] < open_row[f"F_{threshold}"]
    assert open_row["F_0.2"] > 0.5 and wall_row["mean_error"] > open_row["mean_error"]
    # per tag point: the wall makes most of them worse (the same random numbers beneath)
    worse = walled.errors["error"].to_numpy() > clear.errors["error"].to_numpy()
    assert worse.mean() > 0.8
    np.testing.assert_array_equal(walled.errors["n_anchors_los"], 0)


def test_the_wall_adds_its_dielectric_delay_to_every_range():
    # each path crosses the 0.2 m slab once, obliquely: bias = (√ε_r − 1) · 0.2 m / |cos θ|
    scenario = _scenario([WALL])
    tags = ap.pipeline.tag_positions(scenario)
    anchors = np.asarray(ANCHORS)
    effects = scenario.environment.path_effects(anchors, tags)
    direction = tags[:, None, :] - anchors[None, :, :]
    cos_incidence = np.abs(direction[..., 0]) / np.linalg.norm(direction, axis=-1)
    expected = DEFAULT_MATERIALS["concrete"].bias_per_metre * 0.2 / cos_incidence
    np.testing.assert_allclose(effects.bias, expected, rtol=1e-9)


def test_ranges_lost_to_the_link_margin_fail_every_tag():
    concrete = DEFAULT_MATERIALS["concrete"].attenuation_per_metre * 0.2  # [dB], the least any path takes
    lost = ap.design(_scenario([WALL], link_margin=0.5 * concrete)).combinations.iloc[0]
    assert lost["localized_fraction"] == 0.0 and lost["n_anchors_in_range"] == 0
    assert lost["F_0.4"] == 0.0 and np.isnan(lost["mean_error"])
    kept = ap.design(_scenario([WALL], link_margin=10 * concrete)).combinations.iloc[0]
    assert kept["localized_fraction"] == 1.0 and kept["n_anchors_in_range"] == 6


def test_out_of_range_anchors_leave_some_tags_unlocalized_and_count_against_F():
    # a range limit at the median distance of the tags' 4th-nearest anchor: about half keep 4
    tags = ap.pipeline.tag_positions(_scenario())
    fourth = np.sort(ap.ideal_ranges(np.asarray(ANCHORS), tags), axis=1)[:, 3]
    result = ap.design(_scenario(max_range=float(np.median(fourth))))
    row = result.combinations.iloc[0]
    per_tag = result.errors
    failed = ~np.isfinite(per_tag["error"].to_numpy())
    np.testing.assert_array_equal(failed, per_tag["n_anchors_in_range"].to_numpy() < 4)
    assert 0 < failed.mean() < 1
    assert row["localized_fraction"] == pytest.approx(1 - failed.mean())
    assert row["F_0.4"] <= 1 - failed.mean()


def test_a_clear_site_draws_exactly_what_the_device_alone_draws():
    # nothing crossed, no limits: the plain perturbation path, the same numbers as a box room
    site = ap.design(_scenario())
    box_data = {k: v for k, v in copy.deepcopy(SCENARIO).items() if k != "site"}
    tags = ap.pipeline.tag_positions(_scenario())
    box_data.update(domain={"size": [12.0, 8.0, 3.0]}, tag_region={"points": tags.tolist()},
                    anchor_places={"areas": [], "points": ANCHORS})
    box = ap.design(ap.Scenario.model_validate(box_data))
    np.testing.assert_array_equal(site.errors["error"], box.errors["error"])
    assert "localized_fraction" not in box.combinations and "n_anchors_los" not in box.errors


@pytest.mark.parametrize("change, field", [
    ({"domain": {"size": [12.0, 8.0, 3.0]}}, "site"),
    ({"site": None}, "domain"),
    ({"tag_region": {"counts": [3, 3, 3]}}, "tag_region"),
    ({"anchor_places": {"points": [[1.0, 1.0, 1.0]]}}, "anchor_places"),
    ({"site": {"file": "no-such-site.yaml"}}, "site.file"),
])
def test_bad_environment_inputs_name_their_field(change, field):
    data = {**copy.deepcopy(SCENARIO), **change}
    if data.get("site") is None:
        del data["site"]
    with pytest.raises(InputError) as caught:
        validate_model(ap.Scenario, data)
    assert caught.value.field == field
    assert "\n" not in caught.value.message


def test_the_written_scenario_of_a_site_reloads_to_the_same_site():
    scenario = _scenario([WALL])
    dumped = scenario.model_dump(mode="json")
    assert "domain" not in dumped and "tag_region" not in dumped and "anchor_places" not in dumped
    again = validate_model(ap.Scenario, dumped)
    assert again.site == scenario.site
    np.testing.assert_array_equal(again.environment.tag_points(), scenario.environment.tag_points())


def test_chunking_never_changes_results_through_walls():
    scenario = _scenario([WALL], max_range=11.0)
    whole, chunked = ap.design(scenario), ap.design(scenario, chunk_size=7)
    np.testing.assert_array_equal(chunked.errors["error"].to_numpy(), whole.errors["error"].to_numpy())


def test_the_paper_configurations_refuse_a_site_by_field():
    data = copy.deepcopy(SCENARIO)
    data["arrangements"] = [{"strategy": "configuration-1"}]
    with pytest.raises(InputError) as caught:
        ap.pipeline.anchor_layouts(ap.Scenario.model_validate(data))
    assert caught.value.field == "arrangements[0].strategy"


def test_office_floor_corridor_anchors_leave_every_room_behind_concrete_without_four_ranges():
    from anchorplan.pipeline._score import anchor_visibility

    scenario = ap.load_scenario("office-floor")
    tags = ap.pipeline.tag_positions(scenario)
    layouts = ap.pipeline.anchor_layouts(scenario)
    device = scenario.devices[0]
    in_corridor = (tags[:, 1] > 11.1) & (tags[:, 1] < 13.9)
    for n in scenario.anchors.values:
        anchors = layouts[("corridor-only", n)]
        assert ((anchors[:, 1] > 11.0) & (anchors[:, 1] < 14.0)).all()
        _, in_range = anchor_visibility(scenario.environment, anchors, tags, device)
        assert (in_range[~in_corridor] < 4).all() and (in_range[in_corridor] >= 4).all()


def test_screen_effects_carry_the_walls_the_limits_and_a_stand_in_device():
    from anchorplan.pipeline._plan import screen_effects

    stand_in = {"name": "nlos", "accuracy": 0.2, "sigma_bin_edges": [0.0, 50.0], "sigma": [0.3], "bias_offset": 0.4}
    data = copy.deepcopy(SCENARIO)
    data["site"]["walls"] = [WALL, {**WALL, "id": "shelf", "points": [[7.5, 0], [7.5, 8]], "material": "nlos-shelf"}]
    data["site"]["materials"] = {"nlos-shelf": {"device": stand_in}}
    scenario = ap.Scenario.model_validate(data)
    tags, anchors = ap.pipeline.tag_positions(scenario), np.asarray(ANCHORS)
    device = ap.get_device_preset("decawave-trek1000").model_copy(update={"max_range": 9.0})
    effects = screen_effects(scenario.environment, anchors, tags, device)
    walls = scenario.environment.path_effects(anchors, tags)
    distance = ap.ideal_ranges(anchors, tags)
    assert (walls.condition_device == 0).all()  # every path crosses the shelf
    np.testing.assert_allclose(effects.bias, walls.bias + 0.4)  # the stand-in's offset over the device's none
    sigma = device.sigma_at(distance)
    np.testing.assert_allclose(effects.sigma**2, walls.sigma**2 + 0.3**2 - sigma**2 + (0.2**2 - device.accuracy**2) / 3)
    np.testing.assert_array_equal(effects.usable, distance <= 9.0)
