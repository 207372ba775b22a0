"""Size limits of a validation run, checked before anything is simulated.

The simulated side holds every localization's ranges at once (arrays of localizations ×
anchors), so its size is bounded: at most ``MAX_LOCALIZATIONS`` simulated localizations per
run (static points × realisations × repeats, route points, waypoint stops × realisations ×
repeats). The paper's experiments need 30 000 and 14 540.
"""

from __future__ import annotations

from anchorplan._errors import InputError

MAX_LOCALIZATIONS = 1_000_000
"""Most simulated localizations of one validation run [-]."""


def check_size(field: str, value: object, count: float, what: str) -> None:
    """Refuse a run of more than ``MAX_LOCALIZATIONS`` localizations, naming the field to lower.

    Parameters
    ----------
    field : str
        The experiment field that sets the size (e.g. ``"simulation.bias_realisations"``).
    value : object
        Its value, for the message.
    count : float
        Simulated localizations the run would need [-] (a float: it may be astronomically large).
    what : str
        How ``count`` comes about, e.g. ``"10 points × 30 realisations × 100 repeats"``.
    """
    if not count <= MAX_LOCALIZATIONS:  # NaN included
        shown = f"{count:,.0f}" if count < 1e15 else f"{count:.3g}"
        raise InputError(
            field, value,
            f"{what} = {shown} simulated localizations, {count / MAX_LOCALIZATIONS:.3g} × the limit of "
            f"{MAX_LOCALIZATIONS:,}; lower it",
        )
