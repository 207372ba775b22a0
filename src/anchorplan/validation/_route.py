"""A planned route through the waypoints, for predicting a dynamic experiment.

Each leg between consecutive waypoints is sampled with ``n = round(length / (speed ·
sample_interval))`` localizations, both ends included (spacing length / (n − 1)), so the
paper's 16 m legs at 0.5 m/s every 0.1 s hold 320 and its 37.7 m legs 754. Neighbouring
legs share their corner. At each waypoint the tag stands for ``waypoint_repeats``
localizations, one of which is the corner of the route. The paper's rectangle thus counts
320 + 754 + 320 + 754 + 4 × 100 − 8 shared = 2540 localizations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from anchorplan.validation._experiment import DynamicSetup
from anchorplan.validation._limits import check_size


@dataclass(frozen=True)
class PlannedRoute:
    """Route localizations of a prediction.

    Attributes
    ----------
    time : (N,) array [s]
        Time of each route point (stops at waypoints included).
    positions : (N, 3) array [m]
        Route points, corners once.
    legs : tuple of (str, str, (n,) int array)
        Waypoint ids of each leg and the indices of its points (both corners included).
    n_localizations : int
        Distinct localizations of one run: route points plus the waypoint stops not
        already counted as corners.
    """

    time: np.ndarray
    positions: np.ndarray
    legs: tuple[tuple[str, str, np.ndarray], ...]
    n_localizations: int


def plan_route(dynamic: DynamicSetup, tag_height: float | None) -> PlannedRoute:
    """Sample the route of ``dynamic.route`` through its waypoints."""
    route = dynamic.route
    assert route is not None
    order = list(route.order or tuple(dynamic.waypoints))
    if route.closed:
        order.append(order[0])
    corners = np.array([dynamic.waypoints[w].position for w in order], float)
    if tag_height is not None:
        corners[:, 2] = tag_height
    spacing = route.speed * route.sample_interval
    stop = route.waypoint_repeats * route.sample_interval
    lengths = [float(np.linalg.norm(corners[i + 1] - corners[i])) for i in range(len(order) - 1)]
    with np.errstate(over="ignore", divide="ignore"):
        # Counted in floats: an absurd count must not reach int() or linspace.
        planned = float(np.maximum(np.round(np.asarray(lengths) / spacing), 2.0).sum())
    check_size(
        "dynamic.route.sample_interval", route.sample_interval, planned,
        f"{sum(lengths):.6g} m of route at {route.speed:g} m/s every {route.sample_interval:g} s",
    )
    pieces, times, legs = [], [], []
    clock, count = 0.0, 0
    for i in range(len(order) - 1):
        length = lengths[i]
        n = max(2, int(round(length / spacing)))
        fraction = np.linspace(0.0, 1.0, n)
        points = corners[i] + fraction[:, None] * (corners[i + 1] - corners[i])
        clock += stop  # standing at the leg's first waypoint
        leg_times = clock + fraction * (n - 1) * route.sample_interval
        clock = float(leg_times[-1])
        closing = route.closed and i == len(order) - 2
        first = 0 if i == 0 else 1  # the corner already ends the previous leg
        last = n - 1 if closing else n  # a closed route's last corner is its first point
        index = np.arange(count - first, count - first + n)
        if closing:
            index[-1] = 0
        legs.append((order[i], order[i + 1], index))
        pieces.append(points[first:last])
        times.append(leg_times[first:last])
        count += last - first
    # Each stop's first localization is the route's corner point, already counted.
    n_localizations = count + len(set(order)) * (route.waypoint_repeats - 1)
    return PlannedRoute(np.concatenate(times), np.concatenate(pieces), tuple(legs), int(n_localizations))
