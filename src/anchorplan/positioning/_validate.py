"""Input checks shared by ``locate``, the start points and the registered solvers, and solver option models."""

from __future__ import annotations

import inspect
import types
import typing
from collections.abc import Callable
from typing import Annotated, Any

import numpy as np
from numpy.typing import ArrayLike
from pydantic import AllowInfNan, BaseModel, ConfigDict, Field, Strict, create_model

MIN_ANCHORS = 3


def as_anchor_positions(anchor_positions: ArrayLike) -> np.ndarray:
    """Return anchors as a C-contiguous ``(n_anchors, 3)`` float64 array [m], or raise ``ValueError``."""
    anchors = np.ascontiguousarray(anchor_positions, dtype=np.float64)
    if anchors.ndim != 2 or anchors.shape[1] != 3:
        raise ValueError(f"anchor_positions must have shape (n_anchors, 3), got {anchors.shape}")
    if anchors.shape[0] < MIN_ANCHORS:
        raise ValueError(f"anchor_positions needs at least {MIN_ANCHORS} anchors, got {anchors.shape[0]}")
    if not np.all(np.isfinite(anchors)):
        raise ValueError("anchor_positions must be finite")
    return anchors


def as_ranges(ranges: ArrayLike, n_anchors: int) -> np.ndarray:
    """Return ranges as a float64 array ``(..., n_anchors)`` [m], or raise ``ValueError``.

    NaN is accepted (a missing measurement: that anchor is masked out of that problem's
    solve); ±inf is refused.
    """
    values = np.asarray(ranges, dtype=np.float64)
    if values.ndim < 1 or values.shape[-1] != n_anchors:
        raise ValueError(f"ranges must have shape (..., n_anchors) with n_anchors = {n_anchors}, got {values.shape}")
    if np.any(np.isinf(values)):
        raise ValueError("ranges must not contain ±inf (NaN marks a missing range)")
    return values


def as_bounds(bounds: ArrayLike | None) -> np.ndarray | None:
    """Return ``None`` or bounds as a C-contiguous ``(2, 3)`` float64 array [m] (min, max corner)."""
    if bounds is None:
        return None
    box = np.ascontiguousarray(bounds, dtype=np.float64)
    if box.shape != (2, 3):
        raise ValueError(f"bounds must have shape (2, 3) (min corner, max corner), got {box.shape}")
    if not np.all(np.isfinite(box)):
        raise ValueError("bounds must be finite")
    if np.any(box[0] > box[1]):
        raise ValueError(f"bounds: min corner {box[0].tolist()} exceeds max corner {box[1].tolist()}")
    return box


def as_flat_problems(
    anchor_positions: ArrayLike, ranges: ArrayLike, initial: ArrayLike, bounds: ArrayLike | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """Coerce a registered solver's arguments to the contract's flat, contiguous float64 arrays.

    Returns
    -------
    anchors : (K, 3) array [m]
    ranges : (M, K) array [m]
    initial : (M, 3) array [m]
    bounds : (2, 3) array [m] or None
    """
    anchors = as_anchor_positions(anchor_positions)
    flat_ranges = np.ascontiguousarray(as_ranges(ranges, anchors.shape[0]))
    if flat_ranges.ndim != 2:
        raise ValueError(f"ranges must have shape (n_problems, n_anchors), got {flat_ranges.shape}")
    start = np.ascontiguousarray(initial, dtype=np.float64)
    if start.shape != (flat_ranges.shape[0], 3):
        raise ValueError(f"initial must have shape ({flat_ranges.shape[0]}, 3), got {start.shape}")
    return anchors, flat_ranges, start, as_bounds(bounds)


#: Parameters every solver takes before its options: anchor_positions, ranges, initial, bounds.
CONTRACT_PARAMETERS = 4
#: Largest magnitude of an integer solver option: far beyond any iteration budget, and safe in
#: the compiled kernels' int64 (2⁶⁴ used to raise OverflowError there).
MAX_OPTION_INTEGER = 2**62


def _strict(annotation: Any) -> Any:
    """The strict, finite, bounded version of an option's annotation (others unchanged)."""
    if annotation is bool:
        return Annotated[bool, Strict()]
    if annotation is int:
        return Annotated[int, Strict(), Field(ge=-MAX_OPTION_INTEGER, le=MAX_OPTION_INTEGER)]
    if annotation is float:
        return Annotated[float, Strict(), AllowInfNan(False)]
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        arguments = tuple(_strict(a) for a in typing.get_args(annotation))
        return typing.Union[arguments]  # type: ignore[return-value]
    return annotation


def solver_options_model(solver: Callable[..., Any]) -> type[BaseModel] | None:
    """The pydantic model of a solver's options.

    A solver may declare it as an attribute ``options_model`` (a pydantic model). Otherwise it
    is derived from the solver's signature: every parameter after the contract's four
    (anchor_positions, ranges, initial, bounds) is a field with the parameter's default and its
    annotation made strict — ``int`` a strict integer within ±:data:`MAX_OPTION_INTEGER`,
    ``float`` a strict finite number, ``bool`` only true/false, ``X | None`` likewise — so a new
    annotated option is validated with no extra code. Unknown keys are refused unless the
    solver takes ``**options``. ``None`` where the signature cannot be read (options then go
    as given).
    """
    declared = getattr(solver, "options_model", None)
    if declared is not None:
        return declared
    try:
        signature = inspect.signature(solver)
        hints = typing.get_type_hints(getattr(solver, "__wrapped__", solver))
    except (TypeError, ValueError, NameError, AttributeError):
        return None
    parameters = list(signature.parameters.values())
    if parameters[:1] and parameters[0].kind is inspect.Parameter.VAR_POSITIONAL:
        return None
    fields: dict[str, Any] = {}
    open_ended = False
    for parameter in parameters[CONTRACT_PARAMETERS:]:
        if parameter.kind is inspect.Parameter.VAR_KEYWORD:
            open_ended = True
        elif parameter.kind is not inspect.Parameter.VAR_POSITIONAL:
            default = ... if parameter.default is inspect.Parameter.empty else parameter.default
            fields[parameter.name] = (_strict(hints.get(parameter.name, Any)), default)
    config = ConfigDict(frozen=True, extra="allow" if open_ended else "forbid", allow_inf_nan=False,
                        arbitrary_types_allowed=True)
    name = getattr(solver, "__name__", "solver")
    return create_model(f"{name}_options", __config__=config, **fields)
