"""What a plan view of a scenario shows (outline, walls by material, openings, obstacles,
keep-out zones, candidate anchor places) and the materials' colours: plain data that the heat-map
PNGs (:mod:`anchorplan.frontends._heatmap_figures`) and the report (:mod:`anchorplan.frontends._report_data`)
draw alike. No matplotlib here."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from anchorplan.pipeline._strategies import scenario_candidates


@dataclass(frozen=True)
class PlanDrawing:
    """What a plan view draws, in plan coordinates [m].

    Attributes
    ----------
    outline : tuple of (n, 2) arrays [m]
        Closed rings: the outer boundary first, then holes.
    walls : tuple of ((n, 2) array [m], thickness [m], material name)
        Wall pieces, outer and interior, as polylines (centre lines).
    openings : tuple of (2, 2) arrays [m]
        Doors and windows: the stretch of wall left open.
    obstacles : tuple of ((n, 2) array [m], material name)
        Footprints of racks, machines, pillars.
    keep_out : tuple of (n, 2) arrays [m]
        Zones where no anchor may be mounted.
    """

    outline: tuple[np.ndarray, ...]
    walls: tuple[tuple[np.ndarray, float, str], ...] = field(default=())
    openings: tuple[np.ndarray, ...] = field(default=())
    obstacles: tuple[tuple[np.ndarray, str], ...] = field(default=())
    keep_out: tuple[np.ndarray, ...] = field(default=())


def plan_drawing(scenario: Any) -> PlanDrawing:
    """The plan of a scenario: a site's (:func:`site_drawing`), else the box's rectangle (x, y) [m]."""
    if getattr(scenario, "site", None) is not None:
        return site_drawing(scenario.environment)
    low, high = scenario.domain.minimum, scenario.domain.maximum
    ring = np.array([[low[0], low[1]], [high[0], low[1]], [high[0], high[1]], [low[0], high[1]], [low[0], low[1]]])
    return PlanDrawing(outline=(ring,))


def site_drawing(environment: Any) -> PlanDrawing:
    """A :class:`~anchorplan.environment.SiteEnvironment`'s plan: its wall pieces (outer walls
    included) with their materials, the openings cut into them, and the obstacles' footprints."""
    site = environment.site
    outline = tuple(np.vstack([ring, ring[:1]]) for ring in (np.asarray(r, float) for r in (site.outline, *site.holes)))
    walls, openings = [], []
    for piece in environment.segments:
        a, b = np.asarray(piece.a, float), np.asarray(piece.b, float)
        walls.append((np.vstack([a, b]), 2.0 * piece.half, piece.material))
        unit = (b - a) / np.linalg.norm(b - a)
        openings += [np.vstack([a + start * unit, a + end * unit]) for start, end, _, _ in piece.openings]
    obstacles = tuple((np.asarray(o.polygon, float), o.material) for o in site.obstacles)
    keep_out = tuple(np.asarray(zone.polygon, float) for zone in site.keep_out)
    return PlanDrawing(outline, tuple(walls), tuple(openings), obstacles, keep_out)


def candidate_places(scenario: Any) -> tuple[np.ndarray, np.ndarray]:
    """Every candidate anchor place of a scenario (:func:`~anchorplan.pipeline._strategies.scenario_candidates`):
    positions (n, 3) [m] and the surface of each (a face, ``wall:<id>``, ``ceiling``, ``point``)."""
    candidates = scenario_candidates(scenario)
    return candidates.positions, candidates.planes


#: Colours of the default materials (others take the tab10 colours in turn).
MATERIAL_COLOURS = {"concrete": "#555555", "brick": "#b5523b", "plasterboard": "#e6a532", "partition": "#e6a532",
                    "wood": "#8c5a2b", "wooden-shelf": "#a0522d", "glass": "#4fb3d9", "metal": "#3b5ba5"}


#: Colours of materials without one of their own, in turn (matplotlib's tab10).
OTHER_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22",
                 "#17becf")


def material_colours(names: Sequence[str]) -> dict[str, str]:
    """A colour (hex) per material name, the default materials' own, others in turn; the PNGs and the report share them."""
    unknown = [name for name in dict.fromkeys(names) if name not in MATERIAL_COLOURS]
    return {name: MATERIAL_COLOURS.get(name) or OTHER_COLOURS[unknown.index(name) % len(OTHER_COLOURS)]
            for name in dict.fromkeys(names)}
