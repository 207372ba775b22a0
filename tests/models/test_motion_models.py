"""Motion terms and accuracy distributions: off by default, absent from dumps while off, refused by name."""

import pytest

import anchorplan as ap
from anchorplan._errors import InputError
from anchorplan.models import DeviceModel, MotionTerms, TagMotion
from anchorplan.models._loading import validate_model

BASE = {"name": "d", "accuracy": 0.1, "sigma_bin_edges": [0.0, 30.0], "sigma": [0.02]}


def test_static_dumps_do_not_name_the_extensions():
    # outputs of existing scenarios (scenario.yaml, fingerprints) must stay byte-identical
    device = DeviceModel(**BASE)
    assert set(device.model_dump()) == {"name", "description", "accuracy", "sigma_bin_edges", "sigma",
                                        "bias_offset", "bias_scale", "source", "calibration"}
    scenario = ap.load_scenario("small-office")
    assert "motion" not in scenario.model_dump(mode="json")


def test_dumps_with_the_extensions_load_back():
    device = DeviceModel(**BASE, accuracy_distribution="normal", motion=MotionTerms(latency=0.2, correlation_time=0.5))
    assert DeviceModel.model_validate(device.model_dump(mode="json")) == device
    data = ap.load_scenario("small-office").model_dump(mode="json")
    data["motion"] = TagMotion(speed=1.0, path="random-walk").model_dump()
    assert ap.Scenario.model_validate(data).motion.path == "random-walk"


@pytest.mark.parametrize("field, value, fragment", [
    ("latency", -0.1, "greater than or equal to 0"),
    ("outlier_probability", 1.5, "less than or equal to 1"),
    ("outlier_distribution", "cauchy", "'exponential' or 'uniform'"),
    ("correlation_time", "1", "valid number"),
])
def test_bad_motion_terms_are_refused_by_name(field, value, fragment):
    with pytest.raises(InputError) as caught:
        validate_model(DeviceModel, {**BASE, "motion": {field: value}}, "device.yaml")
    assert f"motion.{field}" in str(caught.value) and fragment in str(caught.value)


def test_scenario_motion_needs_a_positive_update_rate():
    data = ap.load_scenario("small-office").model_dump(mode="json")
    data["motion"] = {"speed": 1.0, "update_rate": 0}
    with pytest.raises(InputError, match="motion.update_rate"):
        validate_model(ap.Scenario, data, "scenario.yaml")
