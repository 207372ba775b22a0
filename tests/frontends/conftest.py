"""Shared runs of the figure tests."""

import pytest

import anchorplan as ap

#: Two arrangements × N = 4..5 × two devices on a 3 × 3 × 2 tag grid, fixed seed: small enough to
#: draw every figure kind in a second, with a second arrangement, N and device to compare.
TWO_ARRANGEMENTS = {
    "name": "two-arrangements",
    "domain": {"size": [8.0, 6.0, 3.0]},
    "tag_region": {"counts": [3, 3, 2]},
    "arrangements": [{"strategy": "configuration-1"}, {"strategy": "configuration-2"}],
    "anchors": {"minimum": 4, "maximum": 5},
    "target": {"error_thresholds": [0.3]},
    "devices": ["decawave-trek1000", "ubisense"],
    "simulation": {"repeats": [5], "solvers": ["levenberg-marquardt"]},
    "seed": 3,
}


@pytest.fixture(scope="session")
def two_arrangement_run():
    """The design run of :data:`TWO_ARRANGEMENTS`."""
    return ap.design(ap.Scenario.model_validate(TWO_ARRANGEMENTS))
