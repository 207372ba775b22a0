"""Where to put the anchors: an analytic screen of placements and a search over candidate places.

:func:`screen_placements` predicts, without simulating, the mean error, F(ε) and the
information log-det of many anchor placements from the Fisher information of the ranges;
:func:`search_placements` picks the best N of a set of candidate places on that screen. See
``docs/placement.md`` for the formulas, the treatment of the affine bias and of weak geometry,
the search and its guarantee, the site's per-pair effects (:class:`PairEffects`: NLOS bias and
σ, lost ranges) and the measured figures.
"""

from anchorplan.placement._effects import PairEffects
from anchorplan.placement._screen import ScreenResult, failure_error, screen_placements
from anchorplan.placement._search import OBJECTIVES, Placement, objective_keys, search_placements

__all__ = ["OBJECTIVES", "PairEffects", "Placement", "ScreenResult", "failure_error", "objective_keys",
           "screen_placements", "search_placements"]
