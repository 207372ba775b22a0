"""Positioning: batched tag-position solvers, their registry and ``locate``.

Solvers follow the contract in ``docs/architecture.md``::

    solver(anchor_positions (K, 3), ranges (M, K), initial (M, 3), bounds (2, 3) | None,
           **options) -> LocateResult
"""

from anchorplan.positioning._cost import range_cost
from anchorplan.positioning._locate import locate
from anchorplan.positioning._multistart import MULTISTART_FLATNESS, mirror_multistart
from anchorplan.positioning._registry import SOLVERS, resolve_solver
from anchorplan.positioning._result import LocateResult
from anchorplan.positioning._robust import loss_terms
from anchorplan.positioning._start import anchor_flatness, anchors_are_coplanar, initial_positions

__all__ = [
    "MULTISTART_FLATNESS",
    "SOLVERS",
    "LocateResult",
    "anchor_flatness",
    "anchors_are_coplanar",
    "initial_positions",
    "locate",
    "loss_terms",
    "mirror_multistart",
    "range_cost",
    "resolve_solver",
]
