"""Arrangement strategies: how N anchors are chosen from the candidate places, for each N.

A strategy is a function ``strategy(n_anchors, candidates, domain, **options) -> (n_anchors, 3)``
[m]. Register it in :data:`ARRANGEMENT_STRATEGIES`, or name it as 'package.module:function'.

A strategy declares its options by an attribute ``options_model``: a frozen pydantic model
with ``extra="forbid"`` (subclass :class:`anchorplan.models._types.Options`). The scenario's
``arrangements[i].options`` are validated against it before the strategy is called, and only
the options given are passed on (the function's defaults apply to the others); a problem is
refused as ``arrangements[i].options.<field path>``. A strategy without ``options_model`` gets
the options as written.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any, Callable, Literal

import numpy as np
from pydantic import Field

from anchorplan._errors import InputError
from anchorplan.geometry import plane_grid
from anchorplan.models._scenario import AnchorPlaces, Domain, Scenario
from anchorplan.models._types import Integer, Options, Point


@dataclass(frozen=True)
class Candidates:
    """Candidate anchor places.

    Attributes
    ----------
    positions : (n_candidates, 3) array [m]
    planes : (n_candidates,) array of str
        The face each candidate lies on, or ``"point"`` for explicit places.
    """

    positions: np.ndarray
    planes: np.ndarray

    def __len__(self) -> int:
        return len(self.positions)


def build_candidates(places: AnchorPlaces, domain: Domain) -> Candidates:
    """All candidate places of a scenario, duplicates (shared edges of faces) removed."""
    blocks, labels = [], []
    for area in places.areas:
        grid = plane_grid(area.plane, domain.minimum, domain.maximum, dict(area.extent), area.counts, area.spacing)
        blocks.append(grid)
        labels.append(np.full(len(grid), area.plane, dtype=object))
    if places.points:
        blocks.append(np.asarray(places.points, float))
        labels.append(np.full(len(places.points), "point", dtype=object))
    if not blocks:
        return Candidates(np.empty((0, 3)), np.empty(0, dtype=object))
    positions = np.concatenate(blocks)
    planes = np.concatenate(labels)
    _, first = np.unique(np.round(positions, 9), axis=0, return_index=True)
    keep = np.sort(first)
    return Candidates(positions[keep], planes[keep])


def scenario_candidates(scenario: Scenario) -> Candidates:
    """The candidate places of a scenario: for a box, the grids on the faces of ``anchor_places``
    and its explicit points (:func:`build_candidates`); for a site, its environment's places
    (labels ``wall:<id>``, ``ceiling``, ``point``)."""
    if scenario.site is not None:
        return scenario.environment.candidate_places()
    return build_candidates(scenario.anchor_places, scenario.domain)


def strategy_domain(scenario: Scenario) -> Any:
    """The third argument of a strategy: the :class:`Domain` of a box scenario (as before the
    environment seam, so plug-ins written for boxes keep working), the environment of a site
    (it has ``bounds`` and ``contains`` too)."""
    return scenario.domain if scenario.domain is not None else scenario.environment


def farthest_point_order(positions: np.ndarray, count: int, tolerance: float = 1e-6) -> np.ndarray:
    """Indices of ``count`` points chosen greedily, each the farthest from those already chosen.

    The first is the point farthest from the points' centroid (ties: the lowest index), so the
    order is deterministic and each prefix spreads as evenly as a greedy choice can. While the
    chosen points all lie on one plane, candidates on that plane are passed over whenever any
    other is left: a box's corners invite four coplanar picks, and four coplanar anchors only
    locate a tag up to its mirror image.
    """
    centre = positions.mean(axis=0)
    chosen = [int(np.argmax(np.linalg.norm(positions - centre, axis=1)))]
    nearest = np.linalg.norm(positions - positions[chosen[0]], axis=1)
    while len(chosen) < count:
        score = nearest.copy()
        if len(chosen) >= 3:
            off_plane = _distance_to_plane(positions[chosen], positions) > tolerance
            if off_plane.any() and not (_distance_to_plane(positions[chosen], positions[chosen]) > tolerance).any():
                score[~off_plane] = -1.0
        nxt = int(np.argmax(score))
        chosen.append(nxt)
        nearest = np.minimum(nearest, np.linalg.norm(positions - positions[nxt], axis=1))
    return np.asarray(chosen)


def _distance_to_plane(plane_points: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Distance [m] of ``points`` to the best-fit plane of ``plane_points``."""
    centre = plane_points.mean(axis=0)
    normal = np.linalg.svd(plane_points - centre)[2][-1]
    return np.abs((points - centre) @ normal)


class EvenFillOptions(Options):
    """Options of ``even-fill``."""

    planes: tuple[Literal["x-min", "x-max", "y-min", "y-max", "floor", "ceiling", "point"], ...] | None = Field(
        default=None, min_length=1,
        description="Faces whose candidates may be used, and 'point' for the explicit places; default all.",
    )


def even_fill(n_anchors: int, candidates: Candidates, domain: Domain, planes: list[str] | None = None) -> np.ndarray:
    """Fill the candidate grid evenly: farthest-point sampling, nested in N.

    Parameters
    ----------
    n_anchors : int
    candidates : Candidates
    domain : Domain
    planes : list of str, optional
        Use only candidates on these faces (and ``"point"`` for explicit places).
    """
    pool = candidates.positions
    if planes is not None:
        pool = pool[np.isin(candidates.planes, planes)]
    if len(pool) < n_anchors:
        raise InputError("options.planes" if planes else "anchor_places", None,
                         f"{len(pool)} candidate places for {n_anchors} anchors")
    return pool[farthest_point_order(pool, n_anchors)]


class ExplicitOptions(Options):
    """Options of ``explicit``."""

    layouts: dict[Annotated[Integer, Field(ge=1)], tuple[Point, ...]] = Field(
        min_length=1, description="Anchor coordinates [m] per number of anchors N: {N: [[x, y, z], ...]}.",
    )


def explicit(n_anchors: int, candidates: Candidates, domain: Domain, layouts: dict[Any, Any] | None = None) -> np.ndarray:
    """Explicit coordinates per number of anchors: ``options: {layouts: {4: [[x, y, z], ...], ...}}``."""
    if not layouts:
        raise InputError("options.layouts", None, "explicit needs {N: [[x, y, z], ...]} for every N")
    table = {int(k): v for k, v in layouts.items()}
    if n_anchors not in table:
        raise InputError(f"options.layouts.{n_anchors}", None, f"no layout for {n_anchors} anchors (given: {sorted(table)})")
    positions = np.asarray(table[n_anchors], dtype=float)
    if positions.shape != (n_anchors, 3):
        raise InputError(f"options.layouts.{n_anchors}", None, f"must be {n_anchors} points [x, y, z], got shape {positions.shape}")
    return positions


even_fill.options_model = EvenFillOptions  # type: ignore[attr-defined]
explicit.options_model = ExplicitOptions  # type: ignore[attr-defined]

StrategyFunction = Callable[..., np.ndarray]

# Imported here, after Candidates is defined: the paper's strategies are plain strategy functions.
from anchorplan.pipeline._paper_configurations import configuration_1, configuration_2  # noqa: E402
from anchorplan.pipeline._optimized import optimized  # noqa: E402

ARRANGEMENT_STRATEGIES: dict[str, StrategyFunction] = {
    "even-fill": even_fill,
    "explicit": explicit,
    "configuration-1": configuration_1,
    "configuration-2": configuration_2,
    "optimized": optimized,
}
