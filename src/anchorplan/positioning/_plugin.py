"""User solvers: loading ``"package.module:function"`` plug-ins and normalising their output."""

from __future__ import annotations

import functools
import importlib
import inspect
from collections.abc import Callable
from typing import Any

import numpy as np

from anchorplan._errors import InputError
from anchorplan.positioning._cost import range_cost
from anchorplan.positioning._result import LocateResult, mark_unlocalizable
from anchorplan.positioning._mask import unlocalizable_mask

Solver = Callable[..., LocateResult]


def load_plugin(name: str) -> Callable[..., Any]:
    """Import ``"package.module:function"`` and return the function.

    Raises
    ------
    InputError
        Field ``"solver"``: malformed name, module that fails to import, missing or
        non-callable attribute.
    """
    module_name, _, attribute = name.partition(":")
    if not module_name or not attribute:
        raise InputError("solver", name, 'a plug-in solver is named "package.module:function"')
    try:
        module = importlib.import_module(module_name)
    except Exception as error:  # any import-time failure of user code is an input problem
        raise InputError("solver", name, f"cannot import module {module_name!r}: {error}") from error
    target: Any = module
    for part in attribute.split("."):
        if not hasattr(target, part):
            raise InputError("solver", name, f"module {module_name!r} has no attribute {attribute!r}")
        target = getattr(target, part)
    if not callable(target):
        raise InputError("solver", name, f"{attribute!r} in {module_name!r} is not callable")
    return target


#: How the solver contract is written in messages.
CONTRACT = "fn(anchor_positions (K, 3), ranges (M, K), initial (M, 3), bounds (2, 3) or None, **options)"


def check_signature(function: Callable[..., Any], label: str) -> None:
    """Refuse a plug-in that cannot be called as the contract calls it (four positional arguments).

    Raises
    ------
    InputError
        Field ``"solver"``, naming the plug-in and the contract.
    """
    try:
        signature = inspect.signature(function)
    except (TypeError, ValueError):
        return  # some built-ins do not say; the first call will tell
    try:
        signature.bind(None, None, None, None)
    except TypeError as error:
        raise InputError("solver", label, f"plug-in breaks the solver contract: it must be callable as {CONTRACT}, "
                                          f"but {error}") from None


def normalise_output(output: Any, anchor_positions: np.ndarray, ranges: np.ndarray, label: str) -> LocateResult:
    """Turn a plug-in's answer into a flat ``LocateResult``.

    A ``LocateResult`` is checked and coerced; plain ``(M, 3)`` positions [m] get the cost
    computed, ``iterations = -1`` and ``converged`` = all three coordinates finite. Anything
    else is refused, naming the plug-in and the part of the contract its answer breaks.
    """
    n_problems = ranges.shape[0]
    broke = "plug-in breaks the solver contract: it must return (M, 3) positions or a LocateResult, but it"
    try:
        if isinstance(output, LocateResult):
            positions = np.asarray(output.positions, dtype=np.float64).reshape(-1, 3)
            if positions.shape[0] != n_problems:
                raise InputError("solver", label, f"returned {positions.shape[0]} positions for {n_problems} problems")
            return LocateResult(
                positions=positions,
                converged=np.asarray(output.converged, dtype=bool).reshape(n_problems),
                iterations=np.asarray(output.iterations, dtype=np.int64).reshape(n_problems),
                cost=np.asarray(output.cost, dtype=np.float64).reshape(n_problems),
            )
        positions = np.asarray(output, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as error:
        raise InputError("solver", label, f"{broke} returned {type(output).__name__} ({error})") from None
    if positions.shape != (n_problems, 3):
        raise InputError("solver", label, f"{broke} returned shape {positions.shape}, expected ({n_problems}, 3)")
    positions = np.ascontiguousarray(positions)
    return LocateResult(
        positions=positions,
        converged=np.all(np.isfinite(positions), axis=1),
        iterations=np.full(n_problems, -1, dtype=np.int64),
        cost=range_cost(anchor_positions, ranges, positions),
    )


def wrap_plugin(function: Callable[..., Any], label: str) -> Solver:
    """A contract-conforming solver around a user function (see ``resolve_solver``).

    A function that cannot take the contract's arguments is refused here; one that raises,
    or returns something other than positions, is refused at its first call, naming it.
    """
    check_signature(function, label)

    @functools.wraps(function)
    def solver(
        anchor_positions: np.ndarray,
        ranges: np.ndarray,
        initial: np.ndarray,
        bounds: np.ndarray | None = None,
        **options: Any,
    ) -> LocateResult:
        try:
            output = function(anchor_positions, ranges, initial, bounds, **options)
        except InputError:
            raise
        except TypeError as error:
            # An unexpected keyword is the caller's (an option the plug-in does not take).
            if "keyword argument" in str(error):
                raise
            raise InputError("solver", label, f"plug-in breaks the solver contract ({CONTRACT}): "
                                              f"TypeError: {error}") from None
        except Exception as error:  # the plug-in's own failure, reported as such
            raise InputError("solver", label, f"plug-in failed: {type(error).__name__}: {error}") from None
        result = normalise_output(output, anchor_positions, ranges, label)
        # The mask rule holds whoever solves: too few usable ranges is a failed localization.
        return mark_unlocalizable(result, unlocalizable_mask(np.asarray(ranges, dtype=np.float64), bounds))

    return solver
