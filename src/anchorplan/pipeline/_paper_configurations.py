"""The paper's case study (Section V): configurations 1 and 2, and the verdict of its comparison maps.

The two arrangement strategies follow the text of Section V-A and the captions of Figs. 11–12;
the paper prints no coordinates, so the ones below are our choice, derived from the domain box
alone and explained in ``docs/case-study.md``:

- The walls are walked counter-clockwise seen from above, in the paper's order: y-min (plane xz
  at y = 0), x-max (yz at x = 15 m), y-max (xz at y = 15 m), x-min (yz at x = 0). A point of a
  wall is given by ``along`` (0 … 1 of the wall's length in walking direction) and its height.
- **configuration-1** gives each wall the four cell centres of a 2 × 2 partition (along 1/4 and
  3/4, heights 1/4 and 3/4 of the room's height), listed diagonal pair first, and fills walls
  one after another: 4 on y-min, 4 on x-max, then 2 on y-max and 2 on x-min.
- **configuration-2** puts A1–A4 in the middle of each wall (along 1/2), at alternating heights
  so that they span a tetrahedron rather than one horizontal plane, then occupies the eight
  corners of the box, alternating heights and diagonals so every prefix stays balanced.

:func:`comparison_verdicts` is the decision behind the comparison maps of Figs. 13–15 (a).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Sequence

import numpy as np
from pydantic import Field

from anchorplan._errors import InputError
from anchorplan.models._scenario import Domain
from anchorplan.models._types import Coordinate, Options
from anchorplan.statistics import compare_means, normalized_error

if TYPE_CHECKING:  # _strategies registers this module's strategies: a runtime import would be circular
    from anchorplan.pipeline._strategies import Candidates

#: The fewest and most anchors either configuration defines (paper Table III: 4 to 12).
FEWEST_ANCHORS = 4
MOST_ANCHORS = 12

#: Walls in the paper's order of filling (configuration 1) and of A1–A4 (configuration 2).
WALL_ORDER: tuple[str, ...] = ("y-min", "x-max", "y-max", "x-min")

#: Configuration 1: how many anchors each wall of :data:`WALL_ORDER` holds when all 12 are used.
CONFIGURATION_1_PER_WALL: tuple[int, ...] = (4, 4, 2, 2)

#: Configuration 1: the four places of a wall as (along, which height), diagonal pair first, so
#: that a partly filled wall (N = 5, 6, 7, and the last two walls) spans its width and height.
CONFIGURATION_1_SLOTS: tuple[tuple[float, int], ...] = ((0.25, 1), (0.75, 0), (0.75, 1), (0.25, 0))

#: Configuration 2: the corners of the floor plan (counter-clockwise from the origin) and the
#: height (0 low, 1 high) at which A5–A12 occupy them: diagonal corners first, heights alternating.
CONFIGURATION_2_CORNERS: tuple[tuple[int, int], ...] = (
    (0, 1), (2, 1), (1, 0), (3, 0), (0, 0), (2, 0), (1, 1), (3, 1),
)


def wall_points(domain: Domain, walls: Sequence[str], along: Sequence[float], heights: Sequence[float]) -> np.ndarray:
    """Points on the walls of a box domain.

    Parameters
    ----------
    domain : Domain
    walls : sequence of str
        One of ``"y-min"``, ``"x-max"``, ``"y-max"``, ``"x-min"`` per point.
    along : sequence of float
        Fraction [-] of the wall's length, walking the walls counter-clockwise seen from above
        (y-min with x rising, x-max with y rising, y-max with x falling, x-min with y falling).
    heights : sequence of float
        z [m] of each point.

    Returns
    -------
    (n, 3) array [m]
    """
    low, high = domain.minimum, domain.maximum
    along = np.asarray(along, float)
    x_rising = low[0] + along * (high[0] - low[0])
    y_rising = low[1] + along * (high[1] - low[1])
    x_falling = high[0] - along * (high[0] - low[0])
    y_falling = high[1] - along * (high[1] - low[1])
    coordinates = {
        "y-min": (x_rising, np.full_like(along, low[1])),
        "x-max": (np.full_like(along, high[0]), y_rising),
        "y-max": (x_falling, np.full_like(along, high[1])),
        "x-min": (np.full_like(along, low[0]), y_falling),
    }
    points = np.empty((len(along), 3))
    for i, wall in enumerate(walls):
        points[i, 0], points[i, 1] = coordinates[wall][0][i], coordinates[wall][1][i]
    points[:, 2] = np.asarray(heights, float)
    return points


def _check_box(domain: object, strategy: str) -> None:
    # the paper's layouts are defined on the faces of a box room; a floor plan has no such faces
    if not isinstance(domain, Domain):
        raise InputError("strategy", strategy, "places anchors on the faces of a box domain; a site has none "
                         "(use even-fill, explicit or optimized)")


def _check_count(n_anchors: int, strategy: str) -> None:
    if not FEWEST_ANCHORS <= n_anchors <= MOST_ANCHORS:
        raise InputError("options", n_anchors,
                         f"{strategy} defines layouts for {FEWEST_ANCHORS} to {MOST_ANCHORS} anchors only (paper Sec. V-A)")


def _heights(value: Sequence[float] | None, default: Sequence[float], domain: Domain, field: str,
             count: int, distinct: bool) -> np.ndarray:
    """Validated heights [m]: ``count`` values inside the domain's z range."""
    heights = np.asarray(default if value is None else value, float).ravel()
    low, high = domain.minimum[2], domain.maximum[2]
    if heights.size != count:
        raise InputError(field, heights.tolist(), f"needs {count} heights [m]")
    if np.any(heights < low - 1e-9) or np.any(heights > high + 1e-9):
        raise InputError(field, heights.tolist(), f"every height must lie within the domain, {low:g} … {high:g} m")
    if distinct and heights[0] == heights[1]:
        raise InputError(field, heights.tolist(), "the two heights must differ, or the anchors of a wall would coincide")
    return heights


def configuration_1(n_anchors: int, candidates: Candidates, domain: Domain,
                    heights: Sequence[float] | None = None) -> np.ndarray:
    """Paper configuration 1: fill the walls one after another (Sec. V-A, Fig. 11).

    A1–A4 on the plane xz at y = min, A5–A8 on yz at x = max, A9–A10 on xz at y = max and
    A11–A12 on yz at x = min. On each wall the anchors take the cell centres of a 2 × 2
    partition: along 1/4 and 3/4 of the wall, at the two ``heights``, diagonal pair first.
    With N = 4 all anchors lie in one plane: the range equations cannot tell a tag from its
    mirror image behind that wall, and with the anchors only half the room's height apart
    the tag's height is poorly determined (docs/case-study.md, weak geometries).

    Parameters
    ----------
    n_anchors : int
        4 to 12.
    candidates : Candidates
        Ignored: the places follow from the domain box.
    domain : Domain
    heights : (2,) sequence of float, optional
        Low and high mounting height [m]; default 1/4 and 3/4 of the domain's height
        (0.75 m and 2.25 m in a 3 m room).

    Returns
    -------
    (n_anchors, 3) array [m]
    """
    _check_box(domain, "configuration-1")
    _check_count(n_anchors, "configuration-1")
    low, high = domain.minimum[2], domain.maximum[2]
    levels = _heights(heights, (low + 0.25 * (high - low), low + 0.75 * (high - low)), domain,
                      "options.heights", 2, distinct=True)
    walls, along, z = [], [], []
    for wall, count in zip(WALL_ORDER, CONFIGURATION_1_PER_WALL):
        for fraction, level in CONFIGURATION_1_SLOTS[:count]:
            walls.append(wall)
            along.append(fraction)
            z.append(levels[level])
    return wall_points(domain, walls[:n_anchors], along[:n_anchors], z[:n_anchors])


def configuration_2(n_anchors: int, candidates: Candidates, domain: Domain,
                    centre_heights: Sequence[float] | None = None,
                    corner_heights: Sequence[float] | None = None) -> np.ndarray:
    """Paper configuration 2: spread the anchors evenly over all four walls (Sec. V-A, Fig. 12).

    A1–A4 in the middle of the walls y = min, x = max, y = max, x = min; A5–A12 then occupy the
    eight corners of the box: (x_min, y_min, high), (x_max, y_max, high), (x_max, y_min, low),
    (x_min, y_max, low), then the same four corners at the other height.

    Parameters
    ----------
    n_anchors : int
        4 to 12.
    candidates : Candidates
        Ignored: the places follow from the domain box.
    domain : Domain
    centre_heights : (4,) sequence of float, optional
        Heights [m] of A1–A4. Default: 3/4, 1/4, 3/4, 1/4 of the domain's height (2.25, 0.75,
        2.25, 0.75 m in a 3 m room), so that the four span a tetrahedron. Four equal heights
        (the literal "middle of each plane", e.g. ``[1.5, 1.5, 1.5, 1.5]``) put A1–A4 in one
        horizontal plane: with N = 4 a tag and its mirror image across that plane then give
        the same ranges, and z is not determined.
    corner_heights : (2,) sequence of float, optional
        Low and high height [m] of the corner anchors; default the floor and the ceiling, the
        corners of the box itself.

    Returns
    -------
    (n_anchors, 3) array [m]
    """
    _check_box(domain, "configuration-2")
    _check_count(n_anchors, "configuration-2")
    low, high = domain.minimum[2], domain.maximum[2]
    quarter, three_quarters = low + 0.25 * (high - low), low + 0.75 * (high - low)
    centres_z = _heights(centre_heights, (three_quarters, quarter, three_quarters, quarter), domain,
                         "options.centre_heights", 4, distinct=False)
    corners_z = _heights(corner_heights, (low, high), domain, "options.corner_heights", 2, distinct=True)
    centres = wall_points(domain, WALL_ORDER, (0.5,) * 4, centres_z)
    plan = np.array([[domain.minimum[0], domain.minimum[1]], [domain.maximum[0], domain.minimum[1]],
                     [domain.maximum[0], domain.maximum[1]], [domain.minimum[0], domain.maximum[1]]])
    corner, level = np.asarray(CONFIGURATION_2_CORNERS).T
    corners = np.column_stack([plan[corner], corners_z[level]])
    return np.concatenate([centres, corners])[:n_anchors]


class Configuration1Options(Options):
    """Options of ``configuration-1``."""

    heights: tuple[Coordinate, Coordinate] | None = Field(
        default=None, description="Low and high mounting height [m]; default 1/4 and 3/4 of the domain's height.")


class Configuration2Options(Options):
    """Options of ``configuration-2``."""

    centre_heights: tuple[Coordinate, Coordinate, Coordinate, Coordinate] | None = Field(
        default=None, description="Heights [m] of A1–A4; default 3/4, 1/4, 3/4, 1/4 of the domain's height.")
    corner_heights: tuple[Coordinate, Coordinate] | None = Field(
        default=None, description="Low and high height [m] of the corner anchors; default floor and ceiling.")


configuration_1.options_model = Configuration1Options  # type: ignore[attr-defined]
configuration_2.options_model = Configuration2Options  # type: ignore[attr-defined]


def comparison_verdicts(
    mean_x: np.ndarray, uncertainty_x: np.ndarray, mean_y: np.ndarray, uncertainty_y: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Every pairing of the variant on the x axis with the variant on the y axis (Figs. 13–15 a).

    For each pair of anchor counts (N_y, N_x) the mean errors are compared by the normalized
    error E_n = |m_x − m_y| / sqrt(U_x² + U_y²). With U the expanded uncertainty of each mean
    (coverage factor k = 2, ≈ 95 %), E_n ≤ 1 means the two are compatible at 95 % confidence;
    otherwise the lower mean error is the better one.

    Parameters
    ----------
    mean_x, uncertainty_x : (n_x,) arrays [m]
        Mean error and its expanded uncertainty U of the x-axis variant, per anchor count.
    mean_y, uncertainty_y : (n_y,) arrays [m]
        The same for the y-axis variant.

    Returns
    -------
    normalized_errors : (n_y, n_x) array [-]
        E_n of each pairing; NaN where a mean or an uncertainty is NaN (no verdict possible).
    verdicts : (n_y, n_x) int array
        ``+1`` the x-axis variant is better (green in the paper), ``0`` compatible (yellow),
        ``-1`` the y-axis variant is better (red); ``0`` also where E_n is NaN.
    """
    mean_y_grid, mean_x_grid = np.meshgrid(np.asarray(mean_y, float), np.asarray(mean_x, float), indexing="ij")
    u_y_grid, u_x_grid = np.meshgrid(np.asarray(uncertainty_y, float), np.asarray(uncertainty_x, float), indexing="ij")
    known = np.isfinite(mean_x_grid) & np.isfinite(mean_y_grid) & np.isfinite(u_x_grid) & np.isfinite(u_y_grid)
    en = np.where(known, normalized_error(mean_y_grid, u_y_grid, mean_x_grid, u_x_grid), np.nan)
    verdicts = np.where(known, compare_means(mean_y_grid, u_y_grid, mean_x_grid, u_x_grid), 0)
    return en, verdicts.astype(int)


#: Device preset standing for each column of the paper's Tables IV–V.
PAPER_DEVICES: dict[str, str] = {"DecaWave": "decawave-trek1000", "BeSpoon": "bespoon", "Ubisense": "ubisense"}

#: The paper's Tables IV (configuration 1) and V (configuration 2) as printed: F, F_low, F_up [%]
#: at ε_th = 0.6 m for N = 4 … 12, per device. Reference values to compare with, never inputs.
PAPER_TABLES: dict[str, dict[str, tuple[tuple[float, float, float], ...]]] = {
    "configuration-1": {
        "DecaWave": ((50.5, 43.8, 57.1), (58.8, 52.2, 65.4), (84.3, 79.4, 89.1), (96.3, 93.8, 98.8), (97.2, 95.0, 99.4),
                     (98.6, 97.0, 100.0), (100.0, 100.0, 100.0), (99.5, 98.6, 100.0), (100.0, 100.0, 100.0)),
        "BeSpoon": ((28.2, 22.2, 34.2), (27.8, 21.8, 33.7), (79.6, 74.2, 85.0), (88.9, 84.7, 93.1), (91.2, 87.4, 94.9),
                    (95.4, 92.6, 98.2), (99.5, 98.6, 100.0), (99.1, 97.8, 100.0), (98.6, 97.5, 100.0)),
        "Ubisense": ((13.9, 9.3, 18.5), (12.9, 8.5, 17.4), (52.8, 46.1, 59.4), (78.2, 72.7, 83.7), (81.9, 76.8, 87.1),
                     (87.5, 83.1, 91.9), (93.1, 89.7, 96.4), (93.8, 90.8, 97.1), (94.9, 91.9, 97.8)),
    },
    "configuration-2": {
        "DecaWave": ((91.2, 87.4, 94.9), (89.8, 85.8, 93.8), (88.9, 84.7, 93.1), (88.9, 84.7, 93.1), (86.6, 82.0, 91.1),
                     (92.6, 89.1, 96.1), (96.7, 94.4, 99.1), (99.5, 98.6, 100.0), (100.0, 100.0, 100.0)),
        "BeSpoon": ((87.0, 82.6, 91.5), (86.6, 82.0, 91.1), (86.1, 81.5, 90.7), (88.4, 84.1, 92.7), (86.1, 81.5, 90.7),
                    (91.2, 87.4, 94.9), (93.1, 89.7, 96.4), (96.7, 94.4, 99.1), (99.5, 98.6, 100.0)),
        "Ubisense": ((81.9, 76.8, 87.1), (75.9, 70.2, 81.6), (79.6, 74.2, 85.0), (81.9, 76.8, 87.1), (80.1, 74.7, 85.4),
                     (83.8, 78.8, 88.7), (85.6, 80.9, 90.3), (90.7, 86.8, 94.6), (93.9, 90.8, 97.1)),
    },
}

#: Error threshold ε_th [m] of the paper's Tables IV–V.
PAPER_TABLE_THRESHOLD = 0.6
