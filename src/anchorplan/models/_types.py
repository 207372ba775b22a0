"""Field types shared by every model: strict (no strings or booleans taken as numbers) and finite.

YAML gives ``true`` and ``"10"`` as readily as ``10``; pydantic's lax mode would turn them into
numbers without a word, and would take ``.inf`` / ``.nan`` as floats. Every numeric field of
the scenario and device models uses these types instead, so such values are refused by name.
A field that may be infinite says so in its description and uses a plain ``float``.
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import AfterValidator, AllowInfNan, BaseModel, ConfigDict, Field, Strict

#: Largest coordinate or length [m] a scenario may hold: an indoor tool never needs more, and
#: it keeps sums of coordinates (corners, grid lines) far from float overflow.
MAX_COORDINATE = 1.0e6

#: A finite real number; integers are accepted (YAML writes ``3`` for 3.0), booleans and strings not.
Real = Annotated[float, Strict(), AllowInfNan(False)]
#: An integer; booleans, strings and floats (even ``4.0``) are refused.
Integer = Annotated[int, Strict()]
#: A boolean: only ``true`` / ``false``, not ``1`` or ``"yes"``.
Flag = Annotated[bool, Strict()]
#: A coordinate [m], finite and within ± :data:`MAX_COORDINATE`.
Coordinate = Annotated[Real, Field(ge=-MAX_COORDINATE, le=MAX_COORDINATE)]
#: A length [m] > 0, at most :data:`MAX_COORDINATE`.
PositiveMetres = Annotated[Real, Field(gt=0.0, le=MAX_COORDINATE)]
#: A finite quantity ≥ 0 (energy [J], time [s], length [m]).
NonNegative = Annotated[Real, Field(ge=0.0)]
#: A length [m] ≥ 0.
NonNegativeMetres = NonNegative
#: Longest name [characters]: names become parts of file names (results folder, figures).
MAX_NAME_LENGTH = 64


def _plain_name(text: str) -> str:
    if any(c in text for c in "/\\") or any(ord(c) < 32 for c in text) or text.strip(".") == "":
        raise ValueError("must be a plain name: no '/', '\\' or control characters, not '.' or '..'")
    return text


#: A name used in file names: 1 to :data:`MAX_NAME_LENGTH` characters, no path separators.
Name = Annotated[str, Field(min_length=1, max_length=MAX_NAME_LENGTH), AfterValidator(_plain_name)]
#: A point (x, y, z) [m].
Point = tuple[Coordinate, Coordinate, Coordinate]


class Frozen(BaseModel):
    """Base of the value models: frozen, no unknown keys, no infinite or NaN numbers."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


class Options(Frozen):
    """Base of the option models of pipeline steps (strategies, solvers): frozen, no unknown keys.

    A step declares its options as such a model (``strategy.options_model``); they are
    validated against it, by field path, before the step runs.
    """


def without_defaults(data: Any, defaults: dict[str, Any]) -> Any:
    """``data`` (a model dump) without the keys of ``defaults`` whose value equals the default.

    Optional extensions (motion terms, accuracy distributions) are left out of dumps while
    they are off, so scenario files, fingerprints and results of models that do not use them
    stay byte-identical to those written before the extensions existed.
    """
    if isinstance(data, dict):
        for name, default in defaults.items():
            if name in data and data[name] == default:
                del data[name]
    return data
