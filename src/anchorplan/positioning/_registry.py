"""The solver registry: built-in names, plug-ins and callables."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from anchorplan._errors import UnknownNameError
from anchorplan.positioning._least_squares import gauss_newton, levenberg_marquardt
from anchorplan.positioning._nelder_mead import nelder_mead
from anchorplan.positioning._plugin import Solver, load_plugin, wrap_plugin
from anchorplan.positioning._reject import levenberg_marquardt_reject
from anchorplan.positioning._robust import (
    levenberg_marquardt_cauchy,
    levenberg_marquardt_huber,
    levenberg_marquardt_soft_l1,
)

SOLVERS: dict[str, Solver] = {
    "nelder-mead": nelder_mead,
    "gauss-newton": gauss_newton,
    "levenberg-marquardt": levenberg_marquardt,
    "levenberg-marquardt-huber": levenberg_marquardt_huber,
    "levenberg-marquardt-soft-l1": levenberg_marquardt_soft_l1,
    "levenberg-marquardt-cauchy": levenberg_marquardt_cauchy,
    "levenberg-marquardt-reject": levenberg_marquardt_reject,
}
DEFAULT_SOLVER = "levenberg-marquardt"


def resolve_solver(name_or_callable: str | Callable[..., Any]) -> Solver:
    """The batched solver for a registered name, a plug-in name or a callable.

    Parameters
    ----------
    name_or_callable : str or callable
        A key of ``SOLVERS``; or ``"package.module:function"``, imported on demand; or a
        callable. Plug-ins and callables have the signature::

            fn(anchor_positions (K, 3) [m], ranges (M, K) [m], initial (M, 3) [m],
               bounds (2, 3) [m] or None, **options) -> (M, 3) positions [m] or LocateResult

        Plain positions are wrapped: cost computed, ``iterations = -1``, ``converged`` =
        all coordinates finite.

    Returns
    -------
    callable
        ``solver(anchor_positions, ranges, initial, bounds=None, **options) -> LocateResult``
        on the flat batch.

    Raises
    ------
    UnknownNameError
        An unknown name without ``":"``; the message lists the valid names.
    InputError
        A plug-in that cannot be imported or lacks the function.
    """
    if callable(name_or_callable):
        if any(name_or_callable is solver for solver in SOLVERS.values()):
            return name_or_callable
        label = getattr(name_or_callable, "__qualname__", repr(name_or_callable))
        return wrap_plugin(name_or_callable, label)
    if not isinstance(name_or_callable, str):
        raise UnknownNameError("solver", repr(name_or_callable), list(SOLVERS))
    if name_or_callable in SOLVERS:
        return SOLVERS[name_or_callable]
    if ":" in name_or_callable:
        return wrap_plugin(load_plugin(name_or_callable), name_or_callable)
    raise UnknownNameError("solver", name_or_callable, list(SOLVERS))
