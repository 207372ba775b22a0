"""Invalid measured ranges: the plausible-span rule, and what ``--drop-invalid`` dropped.

A measured range is *invalid* when it is

* ``not a number`` — an empty cell, text, or NaN (how many loggers write a missed range);
* ``not positive`` — ≤ 0 m (0 is how many UWB logs write a dropout);
* ``implausible`` — infinite, longer than ``MAX_PLAUSIBLE_RANGE`` (1 000 m: no UWB link
  ranges that far, so such values are corrupt records or sentinels), or, where the true
  distance d is known (calibration), longer than ``2·d + PLAUSIBLE_EXCESS`` (an error larger
  than the distance itself plus 10 m: no propagation effect lengthens a range that much).

Without ``drop_invalid`` the first invalid range stops the read with its file, row, column and
value. With it, every invalid range is left out and counted per anchor and per reason
(:class:`DroppedRanges`), for the console and the written report; the rest is used. Other
columns (ids, times, true distances) are never dropped: a bad one is always an error.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from anchorplan._errors import InputError
from anchorplan.calibration._table import HEADER_ROWS, row_label

MAX_PLAUSIBLE_RANGE = 1000.0
"""Longest plausible measured range [m]."""
PLAUSIBLE_EXCESS = 10.0
"""With a known true distance d, ranges beyond 2·d + this [m] are implausible."""
REASONS = ("not a number", "not positive", "implausible")
RULE = (
    f"dropped: empty, text or NaN ranges; ranges ≤ 0 m; infinite ranges, ranges > {MAX_PLAUSIBLE_RANGE:g} m "
    f"and (true distance d known) ranges > 2·d + {PLAUSIBLE_EXCESS:g} m"
)
NO_ANCHOR = "(no anchor column)"
_FLAG_HINT = "; --drop-invalid drops and counts such ranges"


@dataclass(frozen=True)
class DroppedRanges:
    """Ranges left out by ``drop_invalid``, one entry per dropped range.

    Attributes
    ----------
    row : (m,) int array
        File row of each dropped range (the header is row 1).
    anchor : (m,) object array of str
        Its anchor id (``NO_ANCHOR`` when the file has none).
    reason : (m,) object array of str
        One of ``REASONS``.
    group : (m,) object array of str
        Its condition (calibration) or ``""``.
    read_per_group : dict of str to int
        Ranges in the file per group, dropped ones included.
    source : str
        The file.
    """

    row: np.ndarray
    anchor: np.ndarray
    reason: np.ndarray
    group: np.ndarray
    read_per_group: dict[str, int]
    source: str = ""

    @property
    def n_read(self) -> int:
        """Ranges in the file, dropped ones included."""
        return int(sum(self.read_per_group.values()))

    @property
    def n_dropped(self) -> int:
        """Number of ranges dropped."""
        return int(self.row.size)

    def counts(self, group: str | None = None) -> dict[str, dict[str, int]]:
        """Anchor → reason → ranges dropped (only ``group``'s when given), anchors in file order."""
        mask = np.ones(self.row.size, bool) if group is None else self.group == group
        out: dict[str, dict[str, int]] = {}
        for anchor, reason in zip(self.anchor[mask], self.reason[mask]):
            per_anchor = out.setdefault(str(anchor), {})
            per_anchor[str(reason)] = per_anchor.get(str(reason), 0) + 1
        return out

    def as_dict(self, group: str | None = None) -> dict[str, Any]:
        """Plain-typed report (only ``group``'s ranges when given): rule, totals, counts per anchor and reason."""
        mask = np.ones(self.row.size, bool) if group is None else self.group == group
        return {
            "rule": RULE,
            "dropped": int(mask.sum()),
            "of": self.n_read if group is None else int(self.read_per_group.get(group, 0)),
            "by_reason": {r: int((self.reason[mask] == r).sum()) for r in REASONS if (self.reason[mask] == r).any()},
            "by_anchor": self.counts(group),
        }

    def summary_line(self) -> str:
        """One line for the console: total, then each anchor's count and reasons."""
        if not self.n_dropped:
            return f"--drop-invalid: no invalid ranges among {self.n_read} in {self.source}"
        parts = [
            f"{anchor}: {sum(reasons.values())} ({', '.join(f'{n} {r}' for r, n in reasons.items())})"
            for anchor, reasons in self.counts().items()
        ]
        return (f"--drop-invalid: dropped {self.n_dropped} of {self.n_read} ranges in {self.source} — "
                + "; ".join(parts))


def screen_ranges(
    table: pd.DataFrame,
    column: str,
    source: str,
    *,
    drop_invalid: bool,
    anchor: np.ndarray | None = None,
    group: np.ndarray | None = None,
    true_distance: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, DroppedRanges | None]:
    """Measured ranges of ``column``, checked against the plausible-span rule.

    Parameters
    ----------
    table : pandas.DataFrame
        From :func:`~anchorplan.calibration._table.read_table` (text cells).
    column : str
        The range column [m].
    source : str
        File name for messages.
    drop_invalid : bool
        Leave invalid ranges out and count them, instead of raising on the first.
    anchor, group : (n,) object arrays of str, optional
        Anchor id and condition of each row, for the counts.
    true_distance : (n,) array [m], optional
        Known true distance of each row (enables the 2·d + 10 m rule).

    Returns
    -------
    values : (n,) float64 array [m]
        Ranges (NaN where dropped).
    keep : (n,) bool array
        Rows kept.
    dropped : DroppedRanges or None
        None unless ``drop_invalid``.

    Raises
    ------
    InputError
        Without ``drop_invalid``: field ``"row N, column 'c'"`` of the first invalid range.
    """
    text = table[column].to_numpy(dtype=str)
    values = pd.to_numeric(pd.Series(text), errors="coerce").to_numpy(dtype=float)
    with np.errstate(invalid="ignore"):
        limit = np.full(values.shape, MAX_PLAUSIBLE_RANGE)
        if true_distance is not None:
            limit = np.minimum(limit, 2.0 * np.asarray(true_distance, float) + PLAUSIBLE_EXCESS)
        reason = np.select(
            [np.isnan(values), values <= 0.0, ~np.isfinite(values) | (values > limit)],
            [REASONS[0], REASONS[1], REASONS[2]],
            default="",
        )
    bad = reason != ""
    if not drop_invalid:
        if bad.any():
            i = int(np.argmax(bad))
            where = f"{row_label(i)}, column {column!r}"
            if reason[i] == REASONS[0]:
                explain = "is empty" if text[i].strip() == "" else "is not a finite number"
                raise InputError(where, text[i], explain + _FLAG_HINT, source)
            if reason[i] == REASONS[1]:
                raise InputError(where, float(values[i]), "must be > 0" + _FLAG_HINT, source)
            if not np.isfinite(values[i]):
                raise InputError(where, text[i], "is not a finite number" + _FLAG_HINT, source)
            span = (f"2 × true distance + {PLAUSIBLE_EXCESS:g} m = {limit[i]:g} m"
                    if limit[i] < MAX_PLAUSIBLE_RANGE else f"{MAX_PLAUSIBLE_RANGE:g} m")
            raise InputError(where, float(values[i]), f"is beyond the plausible span (at most {span})" + _FLAG_HINT, source)
        return values, np.ones(values.size, bool), None
    n = values.size
    anchors = np.full(n, NO_ANCHOR, dtype=object) if anchor is None else np.asarray(anchor, dtype=object)
    groups = np.full(n, "", dtype=object) if group is None else np.asarray(group, dtype=object)
    rows = np.flatnonzero(bad)
    names, sizes = np.unique(groups.astype(str), return_counts=True)
    read = {str(name): int(size) for name, size in zip(names, sizes)}
    dropped = DroppedRanges(rows + HEADER_ROWS + 1, anchors[rows], reason[rows].astype(object), groups[rows], read, source)
    return np.where(bad, np.nan, values), ~bad, dropped
