"""Reading measured ranges and ground truth of an experiment, with file/row/column errors."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from anchorplan._errors import InputError
from anchorplan.calibration._invalid import DroppedRanges, screen_ranges
from anchorplan.calibration._table import numeric_column, read_table, row_label, text_column
from anchorplan.validation._numbers import MAX_COORDINATE


@dataclass(frozen=True)
class StaticEpochs:
    """Measured epochs of a static experiment.

    Attributes
    ----------
    point_index : (E,) int array
        Index of the tag point (in the experiment's point order) of each epoch.
    ranges : (E, K) float64 array [m]
        Ranges of each epoch to each anchor (experiment order); NaN where not measured.
    dropped : DroppedRanges or None
        Invalid ranges left out (``drop_invalid``); None when not asked for.
    """

    point_index: np.ndarray
    ranges: np.ndarray
    dropped: DroppedRanges | None = None


@dataclass(frozen=True)
class TimedRanges:
    """Ranges of a dynamic run, sorted by time.

    Attributes
    ----------
    time : (n,) float64 array [s]
    anchor_index : (n,) int array
        Index of the anchor (experiment order).
    range : (n,) float64 array [m]
    dropped : DroppedRanges or None
        Invalid ranges left out (``drop_invalid``); None when not asked for.
    """

    time: np.ndarray
    anchor_index: np.ndarray
    range: np.ndarray
    dropped: DroppedRanges | None = None


@dataclass(frozen=True)
class Trajectory:
    """Ground truth of a dynamic run: time [s] strictly increasing, positions (n, 3) [m]."""

    time: np.ndarray
    positions: np.ndarray

    def at(self, times: np.ndarray) -> np.ndarray:
        """Linearly interpolated positions (m, 3) [m] at ``times`` [s]; NaN outside the record."""
        times = np.asarray(times, float)
        out = np.column_stack([np.interp(times, self.time, self.positions[:, i]) for i in range(3)])
        outside = (times < self.time[0]) | (times > self.time[-1])
        out[outside] = np.nan
        return out


def _ids(table: pd.DataFrame, column: str, known: list[str], what: str, source: str) -> np.ndarray:
    labels = text_column(table, column, source)
    lookup = {name: i for i, name in enumerate(known)}
    index = np.array([lookup.get(label, -1) for label in labels], dtype=np.int64)
    unknown = index < 0
    if unknown.any():
        i = int(np.argmax(unknown))
        raise InputError(
            f"{row_label(i)}, column {column!r}", labels[i], f"unknown {what} id; the experiment has: {', '.join(known)}", source
        )
    return index


def read_static_measurements(
    path: str | Path, point_ids: list[str], anchor_ids: list[str], *, drop_invalid: bool = False
) -> StaticEpochs:
    """Read a static measurements CSV into epochs.

    Columns: ``point``, ``anchor``, ``range`` [m], optional ``sample``. With ``sample``, the
    ranges sharing (point, sample) form one epoch; without it, the n-th range of each anchor
    at a point belongs to that point's n-th epoch (repeats in file order). Epochs are formed
    before invalid ranges are dropped (``drop_invalid``), so a dropped range leaves its epoch
    one anchor short instead of shifting later ranges into other epochs; an epoch left with
    no range disappears.

    Raises
    ------
    InputError
        Missing column, unknown point or anchor id, an invalid range (not a number, ≤ 0,
        beyond the plausible span; without ``drop_invalid``), every range invalid, or an
        anchor ranged twice within one (point, sample).
    """
    source = str(path)
    table = read_table(path, ("point", "anchor", "range"), ("sample",))
    point = _ids(table, "point", point_ids, "point", source)
    anchor = _ids(table, "anchor", anchor_ids, "anchor", source)
    ranges, keep, dropped = screen_ranges(
        table, "range", source, drop_invalid=drop_invalid, anchor=np.array(anchor_ids, dtype=object)[anchor]
    )
    _refuse_all_dropped(keep, source)
    if "sample" in table.columns:
        sample = text_column(table, "sample", source)
        epoch_key = pd.MultiIndex.from_arrays([point, sample])
    else:
        rank = pd.Series(np.zeros(point.size)).groupby([point, anchor]).cumcount().to_numpy()
        epoch_key = pd.MultiIndex.from_arrays([point, rank])
    epoch, _ = pd.factorize(epoch_key)
    duplicate = pd.MultiIndex.from_arrays([epoch, anchor]).duplicated()
    if duplicate.any():
        i = int(np.argmax(duplicate))
        raise InputError(
            f"{row_label(i)}, column 'anchor'", anchor_ids[anchor[i]],
            f"ranged twice in sample {table['sample'].iloc[i]!r} of point {point_ids[point[i]]!r}", source,
        )
    epoch, keys = pd.factorize(epoch[keep])
    out = np.full((len(keys), len(anchor_ids)), np.nan)
    out[epoch, anchor[keep]] = ranges[keep]
    point_of_epoch = np.empty(len(keys), dtype=np.int64)
    point_of_epoch[epoch] = point[keep]
    return StaticEpochs(point_of_epoch, out, dropped)


def _refuse_all_dropped(keep: np.ndarray, source: str) -> None:
    if not keep.any():
        raise InputError("column 'range'", None, f"all {keep.size} ranges are invalid and were dropped", source)


def _check_increasing(time: np.ndarray, source: str, strictly: bool) -> None:
    steps = np.diff(time)
    bad = steps <= 0 if strictly else steps < 0
    if bad.any():
        i = int(np.argmax(bad)) + 1
        word = "increase" if strictly else "decrease"
        reason = (
            f"must increase strictly; the previous row has {time[i - 1]!r}" if strictly
            else f"goes back in time from {time[i - 1]!r}; rows must not {word}"
        )
        raise InputError(f"{row_label(i)}, column 'time'", float(time[i]), reason, source)


def read_trajectory(path: str | Path) -> Trajectory:
    """Read a ground-truth CSV: ``time`` [s] strictly increasing, ``x``, ``y``, ``z`` [m] within ±``MAX_COORDINATE``."""
    source = str(path)
    table = read_table(path, ("time", "x", "y", "z"))
    time = numeric_column(table, "time", source)
    _check_increasing(time, source, strictly=True)
    positions = np.column_stack([numeric_column(table, axis, source, limit=MAX_COORDINATE) for axis in ("x", "y", "z")])
    if time.size < 2:
        raise InputError("file", None, "a trajectory needs at least two rows", source)
    return Trajectory(time, positions)


def read_timed_ranges(path: str | Path, anchor_ids: list[str], *, drop_invalid: bool = False) -> TimedRanges:
    """Read a dynamic measurements CSV: ``time`` [s] not decreasing, ``anchor``, ``range`` [m].

    Ranges must be valid (a number, > 0, within the plausible span of ``calibration._invalid``);
    with ``drop_invalid`` invalid ones are left out and counted instead.
    """
    source = str(path)
    table = read_table(path, ("time", "anchor", "range"))
    time = numeric_column(table, "time", source)
    _check_increasing(time, source, strictly=False)
    anchor = _ids(table, "anchor", anchor_ids, "anchor", source)
    ranges, keep, dropped = screen_ranges(
        table, "range", source, drop_invalid=drop_invalid, anchor=np.array(anchor_ids, dtype=object)[anchor]
    )
    _refuse_all_dropped(keep, source)
    return TimedRanges(time[keep], anchor[keep], ranges[keep], dropped)
