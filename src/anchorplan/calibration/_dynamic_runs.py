"""Ranges of dynamic runs with their truth, and their residuals against a device's static model.

The residual of a range stamped t to anchor a_k, for a latency L [s], is

    e(L) = r − [d(t − L) + bias_offset + bias_scale · d(t − L)],   d(t) = ‖p(t) − a_k‖,

p(t) the truth interpolated linearly (z = tag height in a planar experiment).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from anchorplan.models._device import DeviceModel


@dataclass(frozen=True)
class RunRanges:
    """Ranges of one dynamic run with the geometry to compute their true distances.

    Attributes
    ----------
    time : (n,) array [s]
        Stamp of each range, non-decreasing.
    anchor : (n,) int array
        Anchor index of each range.
    range : (n,) array [m]
    anchors : (K, 3) array [m]
    truth_time : (m,) array [s], strictly increasing
    truth : (m, 3) array [m]
        Ground truth; z replaced by the tag height in a planar run.
    anchor_run : (K,) int array or None
        Run of each anchor group when several runs are fitted together (:func:`combine_runs`);
        None: one run.
    """

    time: np.ndarray
    anchor: np.ndarray
    range: np.ndarray
    anchors: np.ndarray
    truth_time: np.ndarray
    truth: np.ndarray
    anchor_run: np.ndarray | None = None

    def positions(self, times: np.ndarray) -> np.ndarray:
        """Truth (…, 3) [m] linearly interpolated at ``times`` [s] (held at the ends)."""
        t = np.asarray(times, float)
        return np.stack([np.interp(t, self.truth_time, self.truth[:, i]) for i in range(3)], axis=-1)

    def distances(self, latency: np.ndarray | float) -> np.ndarray:
        """True distances (G, n) [m] at t − L for each latency L [s] of ``latency`` (G,)."""
        lat = np.atleast_1d(np.asarray(latency, float))
        where = self.positions(self.time[None, :] - lat[:, None])
        return np.linalg.norm(where - self.anchors[self.anchor][None, :, :], axis=-1)

    def speed(self) -> np.ndarray:
        """True speed (n,) [m/s] at each range's stamp (finite differences of the truth)."""
        velocity = np.gradient(self.truth, self.truth_time, axis=0)
        return np.linalg.norm(np.stack([np.interp(self.time, self.truth_time, velocity[:, i]) for i in range(3)], axis=-1), axis=-1)

    def select(self, keep: np.ndarray) -> "RunRanges":
        """The ranges where ``keep`` (n,) is true; the truth unchanged."""
        return RunRanges(self.time[keep], self.anchor[keep], self.range[keep], self.anchors, self.truth_time, self.truth,
                         self.anchor_run)


RUN_GAP = 100.0
"""Gap [s] put between runs fitted together (longer than any latency or AR(1) step)."""


def combine_runs(runs: Sequence[RunRanges], latency_span: tuple[float, float]) -> RunRanges:
    """Several runs as one: each trimmed to the ranges whose t − L stays inside its truth for
    every L in ``latency_span`` (first, last) [s], then placed one after another in time
    (``RUN_GAP`` apart) with their own anchors (an anchor of two runs is two groups: the
    per-pair accuracy term is drawn per run)."""
    low, high = latency_span
    offset, first_anchor = 0.0, 0
    times, anchors, ranges, anchor_positions, truth_time, truth, anchor_run = [], [], [], [], [], [], []
    for index, run in enumerate(runs):
        keep = (run.time - high >= run.truth_time[0]) & (run.time - low <= run.truth_time[-1])
        shift = offset - run.truth_time[0]
        times.append(run.time[keep] + shift)
        anchors.append(run.anchor[keep] + first_anchor)
        ranges.append(run.range[keep])
        anchor_positions.append(run.anchors)
        anchor_run.append(np.full(run.anchors.shape[0], index))
        truth_time.append(run.truth_time + shift)
        truth.append(run.truth)
        first_anchor += run.anchors.shape[0]
        offset = float(truth_time[-1][-1]) + RUN_GAP
    return RunRanges(np.concatenate(times), np.concatenate(anchors), np.concatenate(ranges),
                     np.concatenate(anchor_positions), np.concatenate(truth_time), np.concatenate(truth),
                     np.concatenate(anchor_run))


def run_ranges_from_experiment(experiment: Any, *, drop_invalid: bool = False) -> RunRanges:
    """:class:`RunRanges` of a measured dynamic :class:`~anchorplan.validation.Experiment`."""
    from anchorplan._errors import InputError
    from anchorplan.validation._measured import read_timed_ranges, read_trajectory

    dynamic = experiment.dynamic
    if dynamic is None or dynamic.measurements is None or dynamic.trajectory is None:
        raise InputError("dynamic", None, "the experiment needs a dynamic part with trajectory and measurements files")
    trajectory = read_trajectory(dynamic.trajectory)
    timed = read_timed_ranges(dynamic.measurements, list(experiment.anchors), drop_invalid=drop_invalid)
    truth = trajectory.positions.copy()
    if experiment.tag_height is not None:
        truth[:, 2] = experiment.tag_height
    inside = (timed.time >= trajectory.time[0]) & (timed.time <= trajectory.time[-1])
    return RunRanges(
        timed.time[inside], timed.anchor_index[inside], timed.range[inside],
        np.array(list(experiment.anchors.values()), float), trajectory.time, truth,
    )


def residuals(data: RunRanges, device: DeviceModel, latency: np.ndarray | float) -> np.ndarray:
    """Residuals (G, n) [m] of the ranges against the device's static bias line, for each latency [s]."""
    return data.range[None, :] - device.biased(data.distances(latency))


def static_variance(data: RunRanges, device: DeviceModel, bias_mode: str = "per-pair") -> float:
    """Mean range variance [m²] about each anchor's mean that the static device already gives.

    σ(d)² always; plus the accuracy term's variance (A²/3, the same for 'normal'; the samples'
    variance for 'empirical') in 'per-measurement' mode only: 'per-pair' draws it once per
    anchor for a whole run (``ranging.motion_ranges``), an offset of the anchor's mean, which
    the fit's per-anchor core means absorb.
    """
    d = data.distances(0.0)[0]
    variance = float(np.mean(device.sigma_at(d) ** 2))
    if bias_mode == "per-measurement":
        if device.accuracy_distribution == "empirical" and device.accuracy_samples:
            variance += float(np.var(device.accuracy_samples))
        else:
            variance += device.accuracy**2 / 3.0
    return variance
