"""Variant columns of a combinations table: which vary, how their values read, how rows group.

A *variant column* is one of arrangement, device, solver, repeats and fusion; it *varies* when the
run has more than one value of it, and a *context* is one combination of values of the varying
columns other than the one being compared.
"""

from __future__ import annotations

import re
from typing import Any, Sequence

import pandas as pd

VARIANT_COLUMNS: tuple[str, ...] = ("arrangement", "device", "solver", "repeats", "fusion")


def varying_columns(table: pd.DataFrame, columns: Sequence[str] = VARIANT_COLUMNS) -> list[str]:
    """The ``columns`` of a combinations table that take more than one value, in ``columns``' order."""
    return [column for column in columns if table[column].nunique() > 1]


def value_text(column: str, value: Any) -> str:
    """How a variant value reads in titles and file names (``100`` repeats → ``"100 repeats"``)."""
    return f"{value} repeats" if column == "repeats" else str(value)


def context_label(context: dict[str, Any]) -> str:
    """Comma-separated values of a context; empty for the empty context."""
    return ", ".join(value_text(column, value) for column, value in context.items())


def slug(text: str) -> str:
    """``text`` made safe for a file name: runs of other characters become one hyphen."""
    return re.sub(r"[^A-Za-z0-9._-]+", "-", text).strip("-") or "all"


def context_suffix(context: dict[str, Any]) -> str:
    """File-name suffix of a context: ``_<value>`` per column, empty for the empty context."""
    return "".join(f"_{slug(value_text(column, value))}" for column, value in context.items())


def split_by(table: pd.DataFrame, columns: Sequence[str]) -> list[tuple[dict[str, Any], pd.DataFrame]]:
    """Rows of ``table`` grouped by ``columns`` in order of first appearance, each with its values."""
    if not columns:
        return [({}, table)]
    groups = []
    for key, part in table.groupby(list(columns), sort=False):
        values = key if isinstance(key, tuple) else (key,)
        groups.append((dict(zip(columns, values)), part))
    return groups


def with_context(data: pd.DataFrame, context: dict[str, Any]) -> pd.DataFrame:
    """``data`` with the context's values as leading columns."""
    return data.assign(**context)[list(context) + list(data.columns)] if context else data


def by_anchors(rows: pd.DataFrame) -> pd.DataFrame:
    """Rows sorted by ``n_anchors`` (stable: ties keep their order)."""
    return rows.sort_values("n_anchors", kind="stable")
