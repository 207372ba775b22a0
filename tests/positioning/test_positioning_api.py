"""locate's shapes, start points, validation, registry and plug-ins."""

from __future__ import annotations

import numpy as np
import pytest
from positioning_geometry import LAYOUTS, ROOM, noisy_ranges, tag_points, true_ranges

from anchorplan._errors import InputError, UnknownNameError
from anchorplan.positioning import (
    SOLVERS,
    LocateResult,
    anchor_flatness,
    anchors_are_coplanar,
    initial_positions,
    locate,
    mirror_multistart,
    range_cost,
    resolve_solver,
)
from anchorplan.positioning._multistart import mirror_across_anchor_plane


@pytest.mark.parametrize("solver", sorted(SOLVERS))
def test_leading_batch_shape_is_kept(solver, rng):
    anchors = LAYOUTS["walls"](7, rng)
    points = tag_points(12, rng).reshape(4, 3, 3)
    ranges = noisy_ranges(anchors, np.repeat(points[:, :, None], 5, axis=2), rng)  # (4, 3, 5, 7)
    positions = locate(anchors, ranges, solver)
    assert positions.shape == (4, 3, 5, 3)
    result = locate(anchors, ranges, solver, full_output=True)
    assert isinstance(result, LocateResult)
    assert result.positions.shape == (4, 3, 5, 3)
    for field in ("converged", "iterations", "cost"):
        assert getattr(result, field).shape == (4, 3, 5)
    np.testing.assert_array_equal(result.positions, positions)
    flat = locate(anchors, ranges.reshape(-1, 7), solver, full_output=True)
    np.testing.assert_array_equal(result.cost.reshape(-1), flat.cost)
    if not solver.startswith("levenberg-marquardt-"):  # robust costs, or over the kept anchors: elsewhere
        np.testing.assert_allclose(result.cost, range_cost(anchors, ranges, positions), rtol=1e-9, atol=1e-15)


def test_single_problem_and_empty_batch(rng):
    anchors = LAYOUTS["spread"](5, rng)
    point = tag_points(1, rng)[0]
    assert locate(anchors, true_ranges(anchors, point)).shape == (3,)
    np.testing.assert_allclose(locate(anchors, true_ranges(anchors, point)), point, atol=1e-9)
    assert locate(anchors, np.empty((0, 5))).shape == (0, 3)


def test_initial_array_is_broadcast_and_used(rng):
    anchors = LAYOUTS["walls"](8, rng)
    points = tag_points(20, rng).reshape(4, 5, 3)
    ranges = true_ranges(anchors, points)
    np.testing.assert_allclose(locate(anchors, ranges, "gauss-newton", np.array([7.0, 7.0, 1.5])), points, atol=1e-6)
    one_step = locate(anchors, ranges, initial=points + 0.01, full_output=True, max_iterations=1)
    assert np.all(np.linalg.norm(one_step.positions - points, axis=-1) < 0.01)


def test_linear_start_is_exact_for_noise_free_ranges(rng):
    for layout in ("walls", "spread"):
        anchors = LAYOUTS[layout](6, rng)
        points = tag_points(50, rng)
        np.testing.assert_allclose(initial_positions(anchors, true_ranges(anchors, points)), points, atol=1e-8)


def test_linear_start_for_coplanar_anchors_picks_a_documented_side(rng):
    ceiling = LAYOUTS["ceiling"](5, rng)
    points = tag_points(30, rng)
    ranges = true_ranges(ceiling, points)
    # With bounds: the side of the box centre. Without: the side of the coordinate origin.
    np.testing.assert_allclose(initial_positions(ceiling, ranges, bounds=ROOM), points, atol=1e-8)
    np.testing.assert_allclose(initial_positions(ceiling, ranges), points, atol=1e-8)
    floor = ceiling - np.array([0.0, 0.0, 3.0])  # origin in the plane: the +z side
    np.testing.assert_allclose(initial_positions(floor, true_ranges(floor, points)), points, atol=1e-8)
    line = np.column_stack([np.linspace(0.0, 15.0, 4), np.zeros(4), np.full(4, 3.0)])
    start = initial_positions(line, true_ranges(line, points), bounds=ROOM)
    np.testing.assert_allclose(start[:, 0], points[:, 0], atol=1e-8)
    np.testing.assert_allclose(np.hypot(start[:, 1], start[:, 2] - 3.0), np.hypot(points[:, 1], points[:, 2] - 3.0))


def test_centroid_start_and_bounds_clipping(rng):
    anchors = LAYOUTS["walls"](6, rng)
    ranges = noisy_ranges(anchors, tag_points(4, rng), rng)
    np.testing.assert_allclose(initial_positions(anchors, ranges, "centroid"), np.tile(anchors.mean(axis=0), (4, 1)))
    far = ranges + 30.0
    start = initial_positions(anchors, far, bounds=ROOM)
    assert np.all(start >= ROOM[0]) and np.all(start <= ROOM[1])


def test_coplanarity_helpers(rng):
    assert anchors_are_coplanar(LAYOUTS["ceiling"](6, rng))
    assert anchor_flatness(LAYOUTS["ceiling"](6, rng)) < 1e-12
    cube = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1]], dtype=float)
    assert not anchors_are_coplanar(cube)
    assert anchor_flatness(cube) > 0.3


def test_mirror_multistart_works_with_any_solver(rng):
    """A solver that cannot move still gets the better of its start and that start's mirror."""
    anchors = LAYOUTS["ceiling"](6, rng)
    anchors[:, 2] += rng.uniform(-0.2, 0.2, 6)
    points = tag_points(30, rng)
    ranges = true_ranges(anchors, points)
    above = points * np.array([1.0, 1.0, -1.0]) + np.array([0.0, 0.0, 6.0])
    result = mirror_multistart(resolve_solver(start_only_plugin), anchors, ranges, above)
    mirrored = mirror_across_anchor_plane(anchors, above)
    expected = np.where(
        (range_cost(anchors, ranges, mirrored) < range_cost(anchors, ranges, above))[:, None], mirrored, above
    )
    np.testing.assert_array_equal(result.positions, expected)
    assert np.mean(np.all(result.positions == mirrored, axis=1)) > 0.9
    assert np.all(result.iterations == -1)


def start_only_plugin(anchor_positions, ranges, initial, bounds):
    return initial.copy()


def test_callable_plugin_returning_positions_is_wrapped(rng):
    anchors = LAYOUTS["walls"](6, rng)
    points = tag_points(8, rng)
    ranges = noisy_ranges(anchors, points, rng)
    result = locate(anchors, ranges, start_only_plugin, full_output=True)
    np.testing.assert_allclose(result.positions, initial_positions(anchors, ranges))
    assert np.all(result.iterations == -1)
    assert np.all(result.converged)
    np.testing.assert_allclose(result.cost, range_cost(anchors, ranges, result.positions))


def test_module_plugin_by_name(rng):
    anchors = LAYOUTS["walls"](6, rng)
    points = tag_points(8, rng)
    ranges = true_ranges(anchors, points)
    wrapped = locate(anchors, ranges, "positioning_plugin_example:start_only", full_output=True)
    assert np.all(wrapped.iterations == -1)
    full = locate(
        anchors, ranges, "positioning_plugin_example:scaled_levenberg_marquardt", full_output=True, max_iterations=30
    )
    np.testing.assert_allclose(full.positions, points, atol=1e-8)
    assert np.all(full.iterations >= 0)


@pytest.mark.parametrize(
    ("name", "reason"),
    [
        ("positioning_no_such_module:solve", "cannot import module"),
        ("positioning_plugin_example:missing", "has no attribute"),
        ("positioning_plugin_example:NOT_CALLABLE", "not callable"),
        (":solve", "package.module:function"),
    ],
)
def test_bad_plugin_names_raise_input_error(name, reason, rng):
    anchors = LAYOUTS["walls"](6, rng)
    with pytest.raises(InputError, match=reason) as caught:
        locate(anchors, np.ones((2, 6)), name)
    assert caught.value.field == "solver"


def test_unknown_solver_lists_the_valid_names():
    with pytest.raises(UnknownNameError) as caught:
        resolve_solver("simplex")
    assert caught.value.valid == sorted(SOLVERS)
    for name in SOLVERS:
        assert name in str(caught.value)


def test_registered_names_resolve_to_themselves():
    for name, solver in SOLVERS.items():
        assert resolve_solver(name) is solver
        assert resolve_solver(solver) is solver


def test_plugin_with_wrong_output_shape_is_refused(rng):
    anchors = LAYOUTS["walls"](6, rng)
    with pytest.raises(InputError, match="expected"):
        locate(anchors, np.ones((3, 6)), lambda a, r, i, b: np.zeros((2, 3)))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"anchor_positions": np.zeros((4, 2))}, "anchor_positions must have shape"),
        ({"anchor_positions": np.zeros((2, 3))}, "at least 3 anchors"),
        ({"anchor_positions": np.full((4, 3), np.nan)}, "anchor_positions must be finite"),
        ({"ranges": np.ones((5, 3))}, "ranges must have shape"),
        ({"ranges": np.full((5, 4), np.inf)}, "ranges must not contain"),
        ({"bounds": np.zeros((3, 3))}, "bounds must have shape"),
        ({"bounds": np.array([[1.0, 0, 0], [0, 1, 1]])}, "min corner"),
        ({"initial": np.zeros((2, 3))}, "initial of shape"),
        ({"initial": np.full(3, np.nan)}, "initial must be finite"),
    ],
)
def test_invalid_inputs_name_the_argument(kwargs, message, rng):
    arguments = {"anchor_positions": LAYOUTS["spread"](4, rng), "ranges": np.ones((5, 4))}
    arguments.update(kwargs)
    with pytest.raises(ValueError, match=message):
        locate(**arguments)


def test_unknown_start_method():
    with pytest.raises(UnknownNameError, match="centroid, linear, nearest-anchor, origin"):
        locate(np.eye(3), np.ones((2, 3)), initial="room-centre")


def test_range_cost_matches_numpy(rng):
    anchors = LAYOUTS["spread"](9, rng)
    ranges = noisy_ranges(anchors, tag_points(6, rng), rng)
    positions = tag_points(6, rng)
    expected = np.sum((np.linalg.norm(positions[:, None] - anchors, axis=2) - ranges) ** 2, axis=1)
    np.testing.assert_allclose(range_cost(anchors, ranges, positions), expected, rtol=1e-12)
    assert range_cost(anchors, ranges.reshape(2, 3, 9), positions.reshape(2, 3, 3)).shape == (2, 3)
