"""Where to put the anchors: an analytic screen of placements and a search over candidate places.

See ``docs/placement.md`` for the formulas, the treatment of the affine bias and of weak
geometry, and the search with its guarantee.
"""

from anchorplan.placement._screen import ScreenResult, screen_placements

__all__ = ["ScreenResult", "screen_placements"]
