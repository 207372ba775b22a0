"""Measured ranges against known distances: the input of a calibration."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from anchorplan._errors import InputError
from anchorplan.calibration._invalid import MAX_PLAUSIBLE_RANGE, NO_ANCHOR, DroppedRanges, screen_ranges
from anchorplan.calibration._table import numeric_column, read_table, text_column

REQUIRED_COLUMNS = ("true_distance", "range")
OPTIONAL_COLUMNS = ("anchor", "condition")
DEFAULT_CONDITION = "all"
DISTANCE_DECIMALS = 6
"""True distances are grouped after rounding to this many decimals [m] (1 µm): float noise
from a spreadsheet must not split one measurement point into several."""


@dataclass(frozen=True)
class RangeMeasurements:
    """Ranges measured against known true distances.

    Attributes
    ----------
    true_distance : (n,) float64 array [m]
        Known anchor–tag distance of each range.
    range : (n,) float64 array [m]
        Measured range.
    anchor : (n,) object array of str
        Anchor id (``""`` when the file has no anchor column).
    condition : (n,) object array of str
        Propagation condition (e.g. LOS, NLOS); ``"all"`` when the file has no condition column.
    has_conditions : bool
        Whether the file had a condition column (then a calibration is fitted per condition).
    source : str
        The file the ranges came from (or a description).
    dropped : DroppedRanges or None
        Invalid ranges left out when read with ``drop_invalid`` (None: none were dropped
        because dropping was not asked for).
    """

    true_distance: np.ndarray
    range: np.ndarray
    anchor: np.ndarray
    condition: np.ndarray
    has_conditions: bool = False
    source: str = ""
    dropped: DroppedRanges | None = None

    def __post_init__(self) -> None:
        n = self.true_distance.shape[0]
        for name in ("range", "anchor", "condition"):
            if getattr(self, name).shape != (n,):
                raise ValueError(f"{name} must have shape ({n},), got {getattr(self, name).shape}")

    @property
    def size(self) -> int:
        """Number of ranges."""
        return int(self.true_distance.shape[0])

    @property
    def error(self) -> np.ndarray:
        """Range error, measured minus true (n,) [m]."""
        return self.range - self.true_distance

    @property
    def conditions(self) -> list[str]:
        """Distinct conditions in order of first appearance."""
        _, first = np.unique(self.condition, return_index=True)
        return [str(self.condition[i]) for i in np.sort(first)]

    def group_ids(self) -> np.ndarray:
        """Measurement point of each range (n,) int: same condition, anchor and true distance.

        Ranges of one group are repeats of one anchor–tag setup: their spread is the
        repeatability σ, their mean the setup's systematic error.
        """
        codes = np.stack(
            [
                np.unique(self.condition.astype(str), return_inverse=True)[1].ravel(),
                np.unique(self.anchor.astype(str), return_inverse=True)[1].ravel(),
                np.unique(np.round(self.true_distance, DISTANCE_DECIMALS), return_inverse=True)[1].ravel(),
            ],
            axis=1,
        )
        _, inverse = np.unique(codes, axis=0, return_inverse=True)
        return inverse.ravel()

    def subset(self, mask_or_index: np.ndarray) -> "RangeMeasurements":
        """The ranges selected by a boolean mask or an index array."""
        return RangeMeasurements(
            self.true_distance[mask_or_index],
            self.range[mask_or_index],
            self.anchor[mask_or_index],
            self.condition[mask_or_index],
            self.has_conditions,
            self.source,
            self.dropped,
        )

    @classmethod
    def from_arrays(
        cls,
        true_distance: np.ndarray,
        measured_range: np.ndarray,
        anchor: np.ndarray | None = None,
        condition: np.ndarray | None = None,
        source: str = "",
    ) -> "RangeMeasurements":
        """Build from arrays [m]; ``anchor`` / ``condition`` optional (n,) labels."""
        distance = np.asarray(true_distance, dtype=float).ravel()
        n = distance.size
        labels = np.full(n, "", dtype=object) if anchor is None else np.asarray(anchor).astype(str).astype(object)
        conditions = (
            np.full(n, DEFAULT_CONDITION, dtype=object)
            if condition is None
            else np.asarray(condition).astype(str).astype(object)
        )
        return cls(distance, np.asarray(measured_range, dtype=float).ravel(), labels, conditions, condition is not None, source)


def read_range_measurements(path: str | Path, *, drop_invalid: bool = False) -> RangeMeasurements:
    """Read a calibration CSV: one row per measured range.

    Columns: ``true_distance`` [m] (finite, > 0, ≤ ``MAX_PLAUSIBLE_RANGE``) and ``range`` [m],
    optional ``anchor`` (id) and ``condition`` (e.g. LOS / NLOS; a calibration is fitted per
    condition). Ranges must be valid in the sense of ``calibration._invalid`` (a number,
    > 0, within the plausible span).

    Parameters
    ----------
    path : str or Path
        The CSV file (UTF-8).
    drop_invalid : bool
        Leave invalid ranges out, counted per anchor and reason in ``dropped``, instead of
        stopping at the first.

    Raises
    ------
    InputError
        Unreadable file, missing column, empty cell, non-numeric, NaN, non-positive or
        implausible value (without ``drop_invalid``), or every range invalid; the message names
        the file, row and column.
    """
    source = str(path)
    table = read_table(path, REQUIRED_COLUMNS, OPTIONAL_COLUMNS)
    distance = numeric_column(table, "true_distance", source, positive=True, limit=MAX_PLAUSIBLE_RANGE)
    anchor = text_column(table, "anchor", source) if "anchor" in table.columns else None
    condition = text_column(table, "condition", source) if "condition" in table.columns else None
    measured, keep, dropped = screen_ranges(
        table, "range", source, drop_invalid=drop_invalid,
        anchor=anchor if anchor is not None else np.full(distance.size, NO_ANCHOR, dtype=object),
        group=condition, true_distance=distance,
    )
    if not keep.any():
        raise InputError("column 'range'", None, f"all {keep.size} ranges are invalid and were dropped", source)
    result = RangeMeasurements.from_arrays(distance, measured, anchor, condition, source)
    return RangeMeasurements(
        result.true_distance[keep], result.range[keep], result.anchor[keep], result.condition[keep],
        result.has_conditions, source, dropped,
    )
