"""Dynamic validation (paper Sec. IV-C-2): path line fits (Fig. 8), waypoints (Fig. 9), error in time."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from anchorplan.calibration._invalid import DroppedRanges
from anchorplan.statistics import error_summary
from anchorplan.validation._epochs import group_epochs
from anchorplan.validation._experiment import DynamicSetup, Experiment
from anchorplan.validation._limits import check_size
from anchorplan.validation._measured import read_timed_ranges, read_trajectory
from anchorplan.validation._paths import PathComparison, compare_path, path_coordinates, path_members
from anchorplan.validation._points import (
    ErrorStatistics,
    PointComparison,
    compare_point,
    comparison_table,
    measured_statistics,
)
from anchorplan.validation._route import PlannedRoute, plan_route
from anchorplan.validation._simulate import simulate_epoch_positions, simulate_point_errors, stream_key
from anchorplan.validation._solve import SolverSetup, position_errors, solve_epochs


@dataclass(frozen=True)
class DynamicValidation:
    """Results of a dynamic experiment.

    Attributes
    ----------
    waypoints : tuple of PointComparison
    paths : tuple of PathComparison
    measured, simulated : ErrorStatistics or None
        Over every epoch (measured None for a prediction).
    measured_summary, simulated_summary : dict or None
        ``error_summary`` (mean, std, median, 95th percentile, max [m]) over every epoch.
    epochs : pandas.DataFrame
        One row per epoch: time [s], true / measured / simulated (run 0) x, y, z [m], errors [m],
        anchors used, paths and waypoint it belongs to.
    path_points : pandas.DataFrame
        Along-/cross-track coordinates [m] of every path epoch, by source.
    path_grid : pandas.DataFrame
        Fitted lines, bands (widened for the residuals' lag-1 autocorrelation, see
        ``validation._paths``) and E_n along each path.
    n_outside : int
        Measured epochs outside the trajectory's time span (dropped).
    n_localizations : int
        Localizations of one run (route points and waypoint stops, shared ones once).
    dropped : DroppedRanges or None
        Invalid measured ranges left out (``drop_invalid``); None when not asked for.
    simulated_runs : dict or None
        With R ≥ 2 simulated runs: each run's own mean, median and 95th percentile [m] (lists of
        R), the spread a single run's statistics have under the model; None for one run.
    """

    waypoints: tuple[PointComparison, ...]
    paths: tuple[PathComparison, ...]
    measured: ErrorStatistics | None
    simulated: ErrorStatistics
    measured_summary: dict | None
    simulated_summary: dict
    epochs: pd.DataFrame
    path_points: pd.DataFrame
    path_grid: pd.DataFrame
    n_outside: int
    n_localizations: int
    dropped: DroppedRanges | None = None
    simulated_runs: dict | None = None

    def waypoints_table(self) -> pd.DataFrame:
        """The numbers behind Fig. 9: one row per waypoint."""
        return comparison_table(self.waypoints, "waypoint", spread=False)

    def paths_table(self) -> pd.DataFrame:
        """One row per path: fits and verdict."""
        rows = []
        for p in self.paths:
            row = {"path": p.name, "length": p.length, "max_normalized_error": p.max_normalized_error,
                   "compatible": p.compatible, "bands_overlap": p.bands_overlap}
            for label, fit in (("measured", p.measured), ("simulated", p.simulated), ("truth", p.truth)):
                row[f"{label}_n"] = None if fit is None else fit.n
                row[f"{label}_intercept"] = None if fit is None else fit.intercept
                row[f"{label}_slope"] = None if fit is None else fit.slope
                row[f"{label}_residual_std"] = None if fit is None else fit.residual_std
                row[f"{label}_autocorrelation"] = None if fit is None else fit.autocorrelation
                row[f"{label}_n_effective"] = None if fit is None else fit.n_effective
            rows.append(row)
        return pd.DataFrame(rows)


def _waypoint_members(dynamic: DynamicSetup, time: np.ndarray, truth: np.ndarray, planar: bool) -> dict[str, np.ndarray]:
    members = {}
    for name, waypoint in dynamic.waypoints.items():
        if waypoint.start_time is not None:
            members[name] = (time >= waypoint.start_time) & (time <= waypoint.end_time)
        else:
            offset = truth - np.asarray(waypoint.position)
            if planar:
                offset = offset[:, :2]
            members[name] = np.linalg.norm(offset, axis=1) <= dynamic.waypoint_radius
    return members


def _route_path_members(dynamic: DynamicSetup, route: PlannedRoute, truth: np.ndarray, time: np.ndarray) -> dict[str, np.ndarray]:
    """Route points of each path: its leg when the path joins two consecutive waypoints."""
    n = truth.shape[0]
    members = {}
    if not dynamic.paths:
        for i, (_, _, index) in enumerate(route.legs):
            mask = np.zeros(n, dtype=bool)
            mask[index] = True
            members[f"path{i + 1}"] = mask
        return members
    for name, path in dynamic.paths.items():
        leg = next(
            (index for a, b, index in route.legs if {a, b} == {path.start, path.end}),
            None,
        ) if isinstance(path.start, str) and isinstance(path.end, str) else None
        if leg is not None:
            mask = np.zeros(n, dtype=bool)
            mask[leg] = True
        else:
            start, end = dynamic.path_ends(name)
            mask = path_members(truth, time, np.asarray(start), np.asarray(end), dynamic.corridor, path.start_time, path.end_time)
        members[name] = mask
    return members


def _path_ends(dynamic: DynamicSetup, name: str, route: PlannedRoute | None, truth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    if name in dynamic.paths:
        start, end = dynamic.path_ends(name)
        return np.asarray(start, float), np.asarray(end, float)
    assert route is not None
    index = route.legs[int(name.removeprefix("path")) - 1][2]
    return truth[index[0]], truth[index[-1]]


def validate_dynamic(experiment: Experiment, setup: SolverSetup, *, drop_invalid: bool = False) -> DynamicValidation:
    """Solve the measured epochs, simulate the same run, compare paths and waypoints.

    ``drop_invalid`` leaves invalid measured ranges out, counted (see ``calibration._invalid``).
    """
    dynamic = experiment.dynamic
    assert dynamic is not None
    planar, k = experiment.planar, experiment.comparison.coverage_factor
    sim = experiment.simulation
    n_anchors = len(experiment.anchors)
    route = None
    n_outside = 0
    dropped = None
    trajectory = None
    if dynamic.measurements is not None:
        assert dynamic.trajectory is not None
        trajectory = read_trajectory(dynamic.trajectory)
        timed = read_timed_ranges(dynamic.measurements, list(experiment.anchors), drop_invalid=drop_invalid)
        dropped = timed.dropped
        epochs = group_epochs(timed, trajectory, n_anchors, dynamic.epoch_window)
        time, truth, n_outside = epochs.time, epochs.truth.copy(), epochs.n_outside
        available = np.isfinite(epochs.ranges)
        measured_positions = solve_epochs(setup, epochs.ranges)
    else:
        route = plan_route(dynamic, experiment.tag_height)
        time, truth = route.time, route.positions.copy()
        available = None
        measured_positions = None
    if planar:
        truth[:, 2] = experiment.tag_height
    # Waypoint stops: as many simulated localizations per stop as were measured, or the route's.
    waypoint_members = _waypoint_members(dynamic, time, truth, planar) if route is None else {}
    names = list(dynamic.waypoints)
    if route is None:
        repeats = np.array([max(1, int(waypoint_members[w].sum())) for w in names], dtype=int)
    else:
        assert dynamic.route is not None
        repeats = np.full(len(names), dynamic.route.waypoint_repeats, dtype=int)
    most = int(repeats.max()) if names else 0
    runs = sim.run_realisations
    check_size(
        "simulation.run_realisations", runs, float(runs) * time.size,
        f"{runs} runs × {time.size} epochs",
    )
    check_size(
        "simulation.bias_realisations", sim.bias_realisations, float(runs) * time.size + float(len(names)) * sim.bias_realisations * most,
        f"{runs} × {time.size} epochs + {len(names)} waypoints × {sim.bias_realisations} realisations × {most} repeats",
    )
    # (R, E, 3): R independent simulated runs along the same epochs; run 0 is the one-run result
    simulated_runs = simulate_epoch_positions(
        setup, experiment.device, truth, available, sim.bias_mode, stream_key(sim.seed, "epochs"), time, trajectory, runs
    )
    simulated_positions = simulated_runs[0]
    # pooled over the runs: the statistics of one run as the model predicts it, less one draw's luck
    simulated_errors = position_errors(truth[None], simulated_runs, planar)
    measured_errors = None if measured_positions is None else position_errors(truth, measured_positions, planar)

    # Waypoints: measured epochs of the stop against B simulated stops of the same length.
    positions = np.array([dynamic.waypoints[w].position for w in names], float).reshape(-1, 3)
    if planar and names:
        positions[:, 2] = experiment.tag_height
    waypoints: tuple[PointComparison, ...] = ()
    if names:
        stops = simulate_point_errors(setup, experiment.device, positions, repeats, sim.bias_realisations, sim.bias_mode, stream_key(sim.seed, "points"))
        waypoints = tuple(
            compare_point(
                w, positions[i],
                None if measured_errors is None else measured_errors[waypoint_members[w]],
                stops[i], k, int(repeats[i]),
            )
            for i, w in enumerate(names)
        )
    at_waypoint = np.zeros(time.size, dtype=bool)
    for mask in waypoint_members.values():
        at_waypoint |= mask

    # Paths.
    if route is None:
        path_masks = {}
        for name, path in dynamic.paths.items():
            start, end = dynamic.path_ends(name)
            path_masks[name] = path_members(
                truth, time, np.asarray(start), np.asarray(end), dynamic.corridor, path.start_time, path.end_time
            ) & ~at_waypoint
    else:
        path_masks = _route_path_members(dynamic, route, truth, time)
    paths, point_frames, grid_frames = [], [], []
    for name, mask in path_masks.items():
        start, end = _path_ends(dynamic, name, route, truth)
        comparison = compare_path(
            name, start, end,
            None if measured_positions is None else measured_positions[mask],
            simulated_runs[:, mask] if runs > 1 else simulated_positions[mask], truth[mask], experiment.comparison.path_confidence,
        )
        paths.append(comparison)
        for source, points in (("truth", truth), ("measured", measured_positions), ("simulated", simulated_positions)):
            if points is None:
                continue
            s, c = path_coordinates(points[mask], start, end)
            point_frames.append(pd.DataFrame({"path": name, "source": source, "time": time[mask], "along_track": s, "cross_track": c}))
        grid = comparison.grid
        frame = {"path": name, "along_track": grid}
        for label, fit in (("measured", comparison.measured), ("simulated", comparison.simulated), ("truth", comparison.truth)):
            frame[f"{label}_cross_track"] = np.nan if fit is None else fit.predict(grid)
            frame[f"{label}_band"] = np.nan if fit is None else fit.band(grid)
        frame["normalized_error"] = comparison.normalized_error if comparison.normalized_error.size else np.nan
        grid_frames.append(pd.DataFrame(frame))

    # One row per epoch.
    table = {"time": time, "true_x": truth[:, 0], "true_y": truth[:, 1], "true_z": truth[:, 2]}
    if measured_positions is not None:
        table.update({"measured_x": measured_positions[:, 0], "measured_y": measured_positions[:, 1],
                      "measured_z": measured_positions[:, 2], "measured_error": measured_errors})
    table.update({"simulated_x": simulated_positions[:, 0], "simulated_y": simulated_positions[:, 1],
                  "simulated_z": simulated_positions[:, 2], "simulated_error": simulated_errors[0]})
    table["n_anchors"] = n_anchors if available is None else available.sum(axis=1)
    labels = np.full(time.size, "", dtype=object)
    for name, mask in path_masks.items():
        labels[mask] = np.where(labels[mask] == "", name, labels[mask] + ";" + name)
    table["paths"] = labels
    stop_labels = np.full(time.size, "", dtype=object)
    for name, mask in waypoint_members.items():
        stop_labels[mask] = name
    table["waypoint"] = stop_labels

    return DynamicValidation(
        waypoints=waypoints,
        paths=tuple(paths),
        measured=None if measured_errors is None else measured_statistics(measured_errors, k),
        simulated=measured_statistics(simulated_errors, k),
        measured_summary=None if measured_errors is None else error_summary(measured_errors),
        simulated_summary=error_summary(simulated_errors),
        epochs=pd.DataFrame(table),
        path_points=pd.concat(point_frames, ignore_index=True) if point_frames else pd.DataFrame(),
        path_grid=pd.concat(grid_frames, ignore_index=True) if grid_frames else pd.DataFrame(),
        n_outside=n_outside,
        n_localizations=int(route.n_localizations if route is not None else time.size),
        dropped=dropped,
        simulated_runs=None if runs == 1 else {
            key: [error_summary(e)[key] for e in simulated_errors] for key in ("mean_error", "median_error", "p95_error")
        },
    )
