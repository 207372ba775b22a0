"""Moving tags in a design (scenario ``motion:``): repeats become epochs along each tag's track."""

import numpy as np
import pytest

import anchorplan as ap
from anchorplan.models import TagMotion
from anchorplan.pipeline import score_layout
from anchorplan.ranging import tag_keys
from anchorplan.ranging._motion import tag_tracks

ANCHORS = np.array([[0, 0, 0.2], [10, 0, 2.8], [10, 10, 0.2], [0, 10, 2.8],
                    [0, 0, 2.8], [10, 0, 0.2], [10, 10, 2.8], [0, 10, 0.2]], float)


def _scenario(motion=None, latency=0.0, sigma=0.01, repeats=5, **terms):
    device = {"name": "d", "accuracy": 0.0, "sigma_bin_edges": [0.0, 30.0], "sigma": [sigma],
              "motion": {"latency": latency, **terms}}
    data = {
        "name": "moving", "domain": {"size": [10.0, 10.0, 3.0]},
        "tag_region": {"minimum": [3, 3, 1.0], "maximum": [7, 7, 2.0], "counts": [3, 3, 2], "layout": "inclusive"},
        "anchor_places": {"points": ANCHORS.tolist()}, "anchors": {"minimum": 8, "maximum": 8},
        "target": {"error_thresholds": [0.3]}, "devices": [device],
        "simulation": {"repeats": [repeats]}, "seed": 4,
    }
    if motion is not None:
        data["motion"] = motion
    return ap.Scenario.model_validate(data)


def test_a_still_tag_gives_the_static_numbers():
    static = score_layout(_scenario(latency=0.2), ANCHORS)
    still = score_layout(_scenario({"speed": 0.0}, latency=0.2), ANCHORS)
    np.testing.assert_array_equal(still.errors, static.errors)


def test_latency_adds_about_speed_times_latency_to_the_mean_error():
    speed, latency = 1.2, 0.25
    static = score_layout(_scenario(latency=latency), ANCHORS)
    moving = score_layout(_scenario({"speed": speed, "heading": 30.0}, latency=latency), ANCHORS)
    # every range is the distance from where the tag was L earlier: the solve lands there,
    # speed × latency behind each epoch's true position (0.30 m), plus the small static error
    assert static.mean_error < 0.02
    assert moving.mean_error - static.mean_error == pytest.approx(speed * latency, abs=0.02)
    without_latency = score_layout(_scenario({"speed": speed, "heading": 30.0}), ANCHORS)
    assert without_latency.mean_error == pytest.approx(static.mean_error, abs=0.005)


def test_straight_tracks_are_centred_on_the_tag_points_and_move_at_the_speed():
    tags = np.array([[2.0, 3.0, 1.0], [5.0, 5.0, 1.5]])
    motion = TagMotion(speed=2.0, update_rate=4.0, heading=90.0)
    positions, delayed, times = tag_tracks(tags, motion, 5, 0.1, tag_keys(np.uint64(7), np.arange(2)))
    np.testing.assert_allclose(times, [0.0, 0.25, 0.5, 0.75, 1.0])
    np.testing.assert_allclose(positions.mean(axis=1), tags, atol=1e-12)
    np.testing.assert_allclose(np.diff(positions, axis=1), np.broadcast_to([0.0, 0.5, 0.0], (2, 4, 3)), atol=1e-12)
    np.testing.assert_allclose(delayed - positions, np.broadcast_to([0.0, -0.2, 0.0], (2, 5, 3)), atol=1e-12)


def test_random_walk_steps_have_the_speeds_length():
    tags = np.zeros((50, 3))
    motion = TagMotion(speed=1.0, update_rate=10.0, path="random-walk", turn=20.0)
    positions, _, _ = tag_tracks(tags, motion, 30, 0.0, tag_keys(np.uint64(3), np.arange(50)))
    np.testing.assert_allclose(np.linalg.norm(np.diff(positions, axis=1), axis=-1), 0.1)
    headings = np.arctan2(*np.diff(positions, axis=1)[..., 1::-1].transpose(2, 0, 1))
    turns = np.angle(np.exp(1j * np.diff(headings, axis=1)))
    assert np.degrees(turns.std()) == pytest.approx(20.0, rel=0.05)


def test_moving_design_does_not_depend_on_the_chunking():
    scenario = _scenario({"speed": 0.8, "path": "random-walk"}, latency=0.15, sigma=0.03, sigma_in_motion=0.05,
                         outlier_probability=0.05, outlier_scale=0.5, correlation_time=0.4)
    whole = score_layout(scenario, ANCHORS)
    chunked = score_layout(scenario.model_copy(update={"simulation": scenario.simulation.model_copy(
        update={"chunk_size": 8 * 5 * 4})}), ANCHORS)
    np.testing.assert_array_equal(whole.errors, chunked.errors)
