"""Reading measurement CSV files with errors that name file, row and column.

Row numbers count the header as row 1, as an editor's line numbers or a spreadsheet show
them, so ``row 12`` is the twelfth line of the file.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np
import pandas as pd

from anchorplan._errors import InputError

HEADER_ROWS = 1


def row_label(index: int) -> str:
    """``"row N"`` for the data row at 0-based position ``index`` (header is row 1)."""
    return f"row {index + HEADER_ROWS + 1}"


def _decoded_text(path: Path) -> str:
    """The file's text, or one :class:`InputError` saying why it is not a readable text CSV.

    UTF-8 only (a byte-order mark is dropped, as spreadsheets write one): guessing an
    encoding could turn a Latin-1 ``µ`` or a binary file's bytes into plausible-looking cells.
    """
    source = str(path)
    if path.is_dir():
        raise InputError("file", source, "is a directory, not a CSV file")
    if not path.exists():
        raise InputError("file", source, "no such file")
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise InputError("file", source, f"cannot be read: {exc.strerror or exc}") from None
    nul = raw.find(b"\x00")
    if nul >= 0:
        raise InputError("file", None, f"holds a NUL byte at byte {nul}: a binary file, not a CSV text file", source)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(
            "file", None,
            f"is not UTF-8 text (byte 0x{raw[exc.start]:02x} at byte {exc.start}); save it as UTF-8 CSV", source,
        ) from None
    if not text.strip():
        raise InputError("file", None, "is empty", source)
    return text


def _check_header(text: str, source: str, wanted: tuple[str, ...]) -> None:
    """Refuse a header that names a column this reader uses twice (pandas would rename one)."""
    try:
        first = next(csv.reader(io.StringIO(text)), [])
    except csv.Error as exc:
        raise InputError("file", None, f"cannot be read as CSV: the header line {exc}", source) from None
    names = [name.strip() for name in first]
    seen: dict[str, int] = {}
    for position, name in enumerate(names, start=1):
        if name in seen and name in wanted:
            raise InputError(
                f"column {name!r}", None,
                f"appears twice in the header (columns {seen[name]} and {position}); which one holds the data is ambiguous",
                source,
            )
        seen.setdefault(name, position)


def read_table(path: str | Path, required: tuple[str, ...], optional: tuple[str, ...] = ()) -> pd.DataFrame:
    """Read a CSV file and check its columns.

    Every column is read as text so nothing is silently coerced; :func:`numeric_column` and
    :func:`text_column` convert with row-level errors. Blank lines are kept (and refused by
    the converters) so that row numbers match the file; blank lines at the end are dropped.
    Cells missing at the end of a short row read as empty.

    Parameters
    ----------
    path : str or Path
        The CSV file: UTF-8 text (with or without a byte-order mark), any line ending.
    required : tuple of str
        Columns that must be there.
    optional : tuple of str
        Columns that may be there; any other column is ignored.

    Returns
    -------
    pandas.DataFrame
        String columns, index = 0-based data row position.

    Raises
    ------
    InputError
        No such file, a directory, an empty, binary or non-UTF-8 file, not a CSV, a column
        named twice, no data rows, or a missing required column.
    """
    path = Path(path)
    source = str(path)
    text = _decoded_text(path)
    _check_header(text, source, required + optional)
    try:
        table = pd.read_csv(
            io.StringIO(text), dtype=str, keep_default_na=False, skip_blank_lines=False, skipinitialspace=True
        )
    except (pd.errors.ParserError, pd.errors.EmptyDataError, csv.Error, ValueError) as exc:
        detail = " ".join(str(exc).split())[:200]
        raise InputError("file", None, f"cannot be read as CSV: {detail}", source) from None
    table = table.fillna("")
    table.columns = [str(column).strip() for column in table.columns]
    missing = [column for column in required if column not in table.columns]
    if missing:
        found = ", ".join(repr(c) for c in table.columns[:20]) or "none"
        raise InputError(
            f"column {missing[0]!r}", None, f"missing; the file needs columns {', '.join(required)} (found {found})", source
        )
    empty = (table == "").all(axis=1).to_numpy()
    # Trailing blank lines are harmless; blank lines between data rows are reported.
    last_data = int(np.flatnonzero(~empty)[-1]) if (~empty).any() else -1
    table = table.iloc[: last_data + 1]
    if table.empty:
        raise InputError("file", None, "has no data rows", source)
    keep = [c for c in table.columns if c in required or c in optional]
    return table[keep]


def numeric_column(
    table: pd.DataFrame,
    column: str,
    source: str,
    *,
    positive: bool = False,
    limit: float | None = None,
) -> np.ndarray:
    """Column ``column`` as float64; the first bad row raises.

    Parameters
    ----------
    table : pandas.DataFrame
        From :func:`read_table`.
    column : str
    source : str
        File name for the error message.
    positive : bool
        Also refuse values ≤ 0 (ranges, distances).
    limit : float, optional
        Also refuse values with ``|value| > limit`` (same unit as the column).

    Returns
    -------
    (n_rows,) float64 array

    Raises
    ------
    InputError
        Field ``"row N, column 'c'"``: empty, not a number, NaN or infinite, ≤ 0 or beyond ``limit``.
    """
    text = table[column].to_numpy(dtype=str)
    values = pd.to_numeric(pd.Series(text), errors="coerce").to_numpy(dtype=float)
    bad = ~np.isfinite(values)
    if bad.any():
        i = int(np.argmax(bad))
        shown = text[i]
        reason = "is empty" if shown.strip() == "" else "is not a finite number"
        raise InputError(f"{row_label(i)}, column {column!r}", shown, reason, source)
    if positive:
        bad = values <= 0.0
        if bad.any():
            i = int(np.argmax(bad))
            raise InputError(f"{row_label(i)}, column {column!r}", float(values[i]), "must be > 0", source)
    if limit is not None:
        bad = np.abs(values) > limit
        if bad.any():
            i = int(np.argmax(bad))
            raise InputError(f"{row_label(i)}, column {column!r}", float(values[i]), f"must be within ±{limit:g}", source)
    return values


def text_column(table: pd.DataFrame, column: str, source: str) -> np.ndarray:
    """Column ``column`` as stripped strings; an empty cell raises.

    Returns
    -------
    (n_rows,) object array of str
    """
    values = np.array([value.strip() for value in table[column].to_numpy(dtype=str)], dtype=object)
    empty = values == ""
    if empty.any():
        i = int(np.argmax(empty))
        raise InputError(f"{row_label(i)}, column {column!r}", "", "is empty", source)
    return values
