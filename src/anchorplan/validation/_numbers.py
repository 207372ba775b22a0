"""Strict number types of the experiment file: finite, never coerced from text or booleans.

YAML reads ``true`` as a boolean and ``"10"`` or ``1e3`` (no decimal point) as text; pydantic's
default would quietly turn them into 1, 10 and 1000. Here they are refused by field, and text
that looks like a number says how to write it. Coordinates are bounded by ``MAX_COORDINATE``
and counts by the limits below, so no absurd value reaches numpy.

(Defined here for the experiment models; a shared finite/strict type in ``models`` may replace
these once it exists.)
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import BeforeValidator, Field, Strict

MAX_COORDINATE = 1.0e6
"""Largest |x|, |y|, |z| of any anchor, point, waypoint or box corner [m] (1 000 km)."""
MAX_REPEATS = 100_000
"""Most simulated localizations per static point or waypoint and realisation [-]."""
MAX_REALISATIONS = 10_000
"""Most accuracy realisations per point [-]."""
MAX_SEED = 2**64 - 1


def _number(value: Any) -> Any:
    if isinstance(value, bool):
        raise ValueError(f"must be a number, not the boolean {value!r}")
    if isinstance(value, str):
        try:
            float(value)
        except ValueError:
            raise ValueError(f"must be a number, not the text {value[:40]!r}") from None
        raise ValueError(
            f"must be a number, not the text {value[:40]!r} (YAML reads 1e3 without a decimal point, "
            "and anything quoted, as text: write 1.0e3)"
        )
    return value


Real = Annotated[float, BeforeValidator(_number), Field(allow_inf_nan=False)]
"""A finite float; ints are fine, booleans and text are refused."""
Coordinate = Annotated[Real, Field(ge=-MAX_COORDINATE, le=MAX_COORDINATE)]
"""A coordinate [m], |value| ≤ ``MAX_COORDINATE``."""
PositiveReal = Annotated[Real, Field(gt=0.0)]
"""A finite float > 0."""
Count = Annotated[int, Strict()]
"""An integer, never a float, boolean or text."""
Flag = Annotated[bool, Strict()]
"""A boolean, never a number or text."""
