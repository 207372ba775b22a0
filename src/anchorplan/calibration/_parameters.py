"""Checks of the calibration's numeric parameters, before any work.

Every check raises :class:`InputError` with the parameter's name as the field, so a command
can put its own option name on it (``calibrate`` maps ``outlier_threshold`` to
``--outlier-threshold``). Limits:

* ``bin_edges``: finite, starting at 0 m, strictly increasing, 2 … ``MAX_BIN_EDGES`` values;
* ``confidence``, ``coverage``: in (0, 1) and (0, 1];
* ``outlier_threshold``, ``tolerance``, ``bias_tolerance``: finite and > 0;
* ``max_samples``, ``repeats_per_point``: integers ≥ 1; ``n_subsets``: 1 … ``MAX_SUBSETS``;
* ``seed``: an integer in 0 … 2⁶⁴ − 1.
"""

from __future__ import annotations

import math
from numbers import Integral, Real

from anchorplan._errors import InputError

MAX_BIN_EDGES = 1001
"""Most σ bin edges [-] (1 000 bins)."""
MAX_SUBSETS = 10_000
"""Most random subsets per sample size [-]."""
MAX_SEED = 2**64 - 1


def _number(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, Real):
        raise InputError(name, value, "must be a number")
    number = float(value)
    if not math.isfinite(number):
        raise InputError(name, value, "must be a finite number")
    return number


def check_positive(name: str, value: object) -> float:
    """``value`` as a finite float > 0, else :class:`InputError` naming ``name``."""
    number = _number(name, value)
    if number <= 0.0:
        raise InputError(name, value, "must be > 0")
    return number


def check_fraction(name: str, value: object, *, closed: bool = False) -> float:
    """``value`` in (0, 1) — or (0, 1] when ``closed`` — else :class:`InputError`."""
    number = _number(name, value)
    if not (0.0 < number < 1.0 or (closed and number == 1.0)):
        raise InputError(name, value, f"must be between 0 and 1 ({'0 < x ≤ 1' if closed else '0 < x < 1'})")
    return number


def check_count(name: str, value: object, maximum: int | None = None, minimum: int = 1) -> int:
    """``value`` as an int in ``minimum`` … ``maximum``, else :class:`InputError`."""
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise InputError(name, value, "must be an integer")
    if value < minimum or (maximum is not None and value > maximum):
        bound = f"{minimum} … {maximum}" if maximum is not None else f"≥ {minimum}"
        raise InputError(name, value, f"must be {bound}")
    return int(value)


def check_bin_edges(name: str, edges: tuple[object, ...]) -> tuple[float, ...]:
    """σ bin edges [m] as floats: finite, from 0, strictly increasing, 2 … ``MAX_BIN_EDGES`` values."""
    shown = list(edges)[:8] + (["…"] if len(edges) > 8 else [])
    if not 2 <= len(edges) <= MAX_BIN_EDGES:
        raise InputError(name, shown, f"must have 2 … {MAX_BIN_EDGES} edges, got {len(edges)}")
    values = []
    for edge in edges:
        if isinstance(edge, bool) or not isinstance(edge, Real) or not math.isfinite(float(edge)):
            raise InputError(name, shown, f"edge {edge!r} is not a finite number of metres")
        values.append(float(edge))
    if values[0] != 0.0 or any(b <= a for a, b in zip(values, values[1:])):
        raise InputError(name, shown, "must start at 0 and increase strictly, with at least two edges")
    return tuple(values)


def check_fit_parameters(
    *, bin_edges: tuple[object, ...] | None, confidence: object, outlier_threshold: object,
    max_samples: object, repeats_per_point: object, seed: object,
) -> None:
    """Check the parameters of ``calibrate_device`` (see the module docstring for the limits)."""
    if bin_edges is not None:
        check_bin_edges("bin_edges", tuple(bin_edges))
    check_fraction("confidence", confidence)
    check_positive("outlier_threshold", outlier_threshold)
    if max_samples is not None:
        check_count("max_samples", max_samples)
    check_count("repeats_per_point", repeats_per_point)
    check_count("seed", seed, MAX_SEED, minimum=0)


def check_study_parameters(
    *, largest: object, n_subsets: object, repeats_per_point: object, tolerance: object,
    bias_tolerance: object, seed: object, coverage: object = None, outlier_threshold: object = None,
) -> None:
    """Check the parameters of ``sample_size_study`` (see the module docstring for the limits)."""
    if largest is not None:
        check_count("max_samples", largest)
    check_count("n_subsets", n_subsets, MAX_SUBSETS)
    check_count("repeats_per_point", repeats_per_point)
    check_positive("tolerance", tolerance)
    check_positive("bias_tolerance", bias_tolerance)
    if coverage is not None:
        check_fraction("coverage", coverage, closed=True)
    check_count("seed", seed, MAX_SEED, minimum=0)
    if outlier_threshold is not None:
        check_positive("outlier_threshold", outlier_threshold)
