"""Seeing a site: heat maps over the plan and the plan view (matplotlib, Agg), and their files.

:func:`write_heatmaps` puts into a results folder, for every map of
:func:`anchorplan.analysis.heatmaps`, ``heatmap_<quantity>[_<arrangement>].csv`` (the table the
figure draws) and, with figures, ``heatmap_<quantity>[_<arrangement>].png`` and
``site_plan.png``. The plan (outline, walls by material, openings, obstacles) comes from
:func:`plan_drawing`: the box's outline for a box scenario. matplotlib is imported only when a
figure is drawn, so a run with ``--no-figures`` never loads it. What the plan view shows, and the
materials' colours, are :mod:`anchorplan.frontends._plan`'s (the report draws the same plan).
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from anchorplan.analysis import heatmap_grid, heatmaps
from anchorplan.analysis._heatmaps import COUNT_COLUMNS, HeatMap
from anchorplan.frontends._png import DPI, TITLE_Y, Backdrop, save_png  # noqa: F401  (DPI: its historical home)
from anchorplan.pipeline._result import DesignResult
from anchorplan.frontends._plan import PlanDrawing, candidate_places, material_colours, plan_drawing

#: Colour of a location where no tag height was localized (a black zone).
FAILED_COLOUR = "black"


# --- drawing ---------------------------------------------------------------------------------


def _edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges [m] around sorted cell centres: midway between neighbours, half a step beyond the ends."""
    if len(centres) == 1:
        return np.array([centres[0] - 0.5, centres[0] + 0.5])
    middle = 0.5 * (centres[1:] + centres[:-1])
    return np.concatenate([[2 * centres[0] - middle[0]], middle, [2 * centres[-1] - middle[-1]]])


def draw_plan(ax: Any, plan: PlanDrawing) -> list[Any]:
    """Outline in black, walls coloured by material (width ∝ thickness), openings white, obstacles
    hatched, keep-out zones dashed red; returns the artists."""
    from matplotlib.patches import Polygon

    drawn: list[Any] = []
    for ring in plan.outline:
        drawn += ax.plot(ring[:, 0], ring[:, 1], color="black", linewidth=1.6, zorder=4)
    colours = material_colours([m for _, _, m in plan.walls] + [m for _, m in plan.obstacles])
    for points, thickness, material in plan.walls:
        drawn += ax.plot(points[:, 0], points[:, 1], color=colours[material], linewidth=max(1.0, 8 * thickness),
                         solid_capstyle="butt", zorder=4)
    for segment in plan.openings:
        drawn += ax.plot(segment[:, 0], segment[:, 1], color="white", linewidth=3.0, zorder=5)
    for footprint, material in plan.obstacles:
        drawn.append(ax.add_patch(Polygon(footprint, closed=True, facecolor=colours[material], edgecolor="black",
                                          alpha=0.55, hatch="//", linewidth=0.6, zorder=4)))
    for zone in plan.keep_out:
        drawn.append(ax.add_patch(Polygon(zone, closed=True, fill=False, edgecolor="tab:red", linestyle="--",
                                          linewidth=0.9, zorder=4)))
    return drawn


def _material_legend(ax: Any, plan: PlanDrawing) -> bool:
    """A legend of the plan's materials right of the axes; False (none) for a plan without walls or obstacles."""
    from matplotlib.patches import Patch

    colours = material_colours([m for _, _, m in plan.walls] + [m for _, m in plan.obstacles])
    if colours:
        ax.legend(handles=[Patch(color=c, label=name) for name, c in colours.items()], fontsize=7,
                  loc="upper left", bbox_to_anchor=(1.02, 1.0), title="material", title_fontsize=7)
    return bool(colours)


def _oriented(ring: np.ndarray, counter_clockwise: bool) -> np.ndarray:
    """``ring`` turned to run counter-clockwise (the outer boundary) or clockwise (a hole), so holes clip out."""
    x, y = ring[:, 0], ring[:, 1]
    area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    return ring if (area > 0) == counter_clockwise else ring[::-1]


def _clip_to_plan(ax: Any, plan: PlanDrawing, artists: Sequence[Any]) -> None:
    """Clip ``artists`` to the plan's outline (holes cut out): a cell never shows outside the walls."""
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path as MplPath

    rings = [_oriented(np.asarray(ring, float), i == 0) for i, ring in enumerate(plan.outline)]
    codes = np.concatenate([[MplPath.MOVETO] + [MplPath.LINETO] * (len(r) - 2) + [MplPath.CLOSEPOLY] for r in rings])
    patch = PathPatch(MplPath(np.concatenate(rings), codes), transform=ax.transData, facecolor="none", edgecolor="none")
    ax.add_patch(patch)
    for artist in artists:
        artist.set_clip_path(patch)


def _draw_anchors(ax: Any, anchors: np.ndarray) -> list[Any]:
    """Anchors as red triangles numbered A1, A2, … in their order; returns the artists."""
    drawn = [ax.scatter(anchors[:, 0], anchors[:, 1], marker="^", s=46, color="tab:red", edgecolors="white",
                        linewidths=0.6, zorder=6, label="anchors")]
    drawn += [ax.annotate(f"A{k + 1}", (p[0], p[1]), fontsize=6, xytext=(3, 3), textcoords="offset points", zorder=7)
              for k, p in enumerate(anchors)]
    return drawn


#: Inches around the plan's axes: left (tick labels), bottom, top (a two-line title).
_MARGINS = (0.75, 0.55, 0.6)


def _plan_axes(plan: PlanDrawing, right: float, width: float = 5.2) -> tuple[Any, Any]:
    """A figure with one equal-aspect axes spanning the plan (2 % margin), ``right`` inches free beside it.

    The axes are sized to the plan's aspect, so nothing is resized at saving time: the figure
    is drawn once (no tight bounding box, which draws twice).
    """
    from matplotlib.figure import Figure

    points = np.concatenate(plan.outline)
    low, high = points.min(axis=0), points.max(axis=0)
    pad = 0.02 * np.max(high - low)
    low, high = low - pad, high + pad
    aspect = (high[1] - low[1]) / (high[0] - low[0])
    height = float(np.clip(width * aspect, 2.0, 8.0))
    width = height / aspect
    left, bottom, top = _MARGINS
    inches = (left + width + right, bottom + height + top)
    fig = Figure(figsize=inches)
    ax = fig.add_axes((left / inches[0], bottom / inches[1], width / inches[0], height / inches[1]))
    ax.set_xlim(low[0], high[0])
    ax.set_ylim(low[1], high[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]", fontsize=8)
    ax.set_ylabel("y [m]", fontsize=8)
    ax.tick_params(labelsize=7)
    return fig, ax


class HeatmapFigure:
    """Heat maps over one plan and one set of tag locations, drawn one after another on one figure.

    Making axes and their ticks is most of what a small figure costs; every map of a run shares
    the plan and the locations, so the figure is built once and each :meth:`draw` only changes
    the cells' values, colour scale, anchors and title (as the comparison figure does).

    Parameters
    ----------
    plan : PlanDrawing
    locations : pandas.DataFrame
        ``x``, ``y`` [m] of the tag locations (any heat map's table).
    """

    def __init__(self, plan: PlanDrawing, locations: Any) -> None:
        from matplotlib.colors import ListedColormap

        x, y, present = heatmap_grid(locations.assign(_present=1.0), "_present")
        self.present = np.isfinite(present)
        self.figure, self.ax = _plan_axes(plan, right=1.1)
        edges_x, edges_y = _edges(x), _edges(y)
        empty = np.full(self.present.shape, np.nan)
        self.failed = self.ax.pcolormesh(edges_x, edges_y, empty, cmap=ListedColormap([FAILED_COLOUR]), vmin=0, vmax=1,
                                         zorder=1)
        self.mesh = self.ax.pcolormesh(edges_x, edges_y, np.ma.masked_invalid(empty), zorder=2)
        _clip_to_plan(self.ax, plan, [self.failed, self.mesh])
        box, width = self.ax.get_position(), self.figure.get_figwidth()
        self._bar_box = (box.x1 + 0.15 / width, box.y0, 0.18 / width, box.height)
        # a colour bar per colour scale, made when first shown (the maps of one quantity share
        # theirs); updating one bar for every map redrew it three times per map
        self._bars: dict[tuple[Any, ...], Any] = {}
        self.bar: Any = None
        # the plan lies over the cells, so it is drawn with them for every file; the axes' ticks
        # and labels, off the cells (clipped to the outline, inside the axes' 2 % margin), once;
        # the colour bars are added later, so they are drawn for every file too
        self.backdrop = Backdrop(self.figure, [self.failed, self.mesh, *draw_plan(self.ax, plan), self.ax.title])
        self._anchors: list[Any] = []

    def draw(self, heatmap: HeatMap, anchors: np.ndarray, title: str, limits: tuple[float, float] | None = None) -> Any:
        """Show one map; returns the figure.

        Cells are centred on the locations and clipped to the outline. Locations where no tag
        height was localized (the quantity is NaN there) are black; cells with no location stay
        blank. ``limits`` (low, high) fixes the colour scale, so the maps of one quantity compare
        across arrangements. Errors: yellow is small; F and anchor counts: yellow is large.
        """
        from matplotlib.colors import BoundaryNorm, Normalize

        values = heatmap_grid(heatmap.data, heatmap.quantity)[2]
        failed = self.present & ~np.isfinite(values)
        self.failed.set_array(np.where(failed, 1.0, np.nan).ravel())
        finite = values[np.isfinite(values)]
        low, high = limits if limits is not None else ((finite.min(), finite.max()) if finite.size else (0.0, 1.0))
        counts = heatmap.quantity in {column for column, _, _ in COUNT_COLUMNS}
        if counts:  # whole anchors: one colour per count, ticks on the integers
            norm = BoundaryNorm(np.arange(-0.5, max(high, 1.0) + 1.0), 256)
        else:
            norm = Normalize(low, high if high > low else low + 1e-9)
        cmap = "viridis_r" if heatmap.quantity.endswith("_error") else "viridis"
        self.mesh.set_array(np.ma.masked_invalid(values).ravel())
        self.mesh.set_cmap(cmap)
        self.mesh.set_norm(norm)
        self._show_bar((cmap, counts, float(low), float(high), heatmap.label), norm)
        for artist in self._anchors:
            artist.remove()
        self._anchors = _draw_anchors(self.ax, anchors)
        heights = int(heatmap.data["n_heights"].max())
        note = f"{heights} tag heights pooled per location" if heights > 1 else "one tag height"
        if finite.size and finite.max() > high and not counts:
            note += f"; top colour: ≥ {high:.3g}"
        self.ax.set_title(f"{title}\n{note}" + ("; black: no height localized" if failed.any() else ""), fontsize=8,
                          y=TITLE_Y)
        return self.figure

    def _show_bar(self, key: tuple[Any, ...], norm: Any) -> None:
        """Show the colour bar of ``key`` (colour map, counts or not, low, high, label), made the first time."""
        from matplotlib.cm import ScalarMappable

        cmap, counts, _, high, label = key
        if key not in self._bars:
            bar = self.figure.colorbar(ScalarMappable(norm, cmap), cax=self.figure.add_axes(self._bar_box))
            bar.ax.tick_params(labelsize=7)
            if counts:  # whole anchors: ticks on the integers
                bar.set_ticks(np.arange(0, max(high, 1.0) + 1.0, max(1, int(np.ceil((high + 1) / 12)))))
            bar.set_label(label, fontsize=8)
            self._bars[key] = bar
        self.bar = self._bars[key]
        for bar in self._bars.values():
            bar.ax.set_visible(bar is self.bar)

    def save(self, heatmap: HeatMap, anchors: np.ndarray, title: str, limits: tuple[float, float] | None,
             path: str | Path) -> Path:
        """:meth:`draw` and write the PNG, drawing over the backdrop only what changes; returns ``path``."""
        self.draw(heatmap, anchors, title, limits)
        return self.backdrop.save(path)


def plot_heatmap(heatmap: HeatMap, plan: PlanDrawing, anchors: np.ndarray, title: str,
                 limits: tuple[float, float] | None = None) -> Any:
    """One quantity over the plan (see :meth:`HeatmapFigure.draw`) on a figure of its own."""
    return HeatmapFigure(plan, heatmap.data).draw(heatmap, anchors, title, limits)


def plot_site_plan(plan: PlanDrawing, candidates: tuple[np.ndarray, np.ndarray], anchors: np.ndarray, tags: np.ndarray,
                   title: str) -> Any:
    """Plan view: outline, walls by material, openings, obstacles, keep-out zones (dashed red),
    candidate places (squares on walls and faces, crosses on the ceiling), chosen anchors, tag points.

    ``candidates`` is (positions (n, 3) [m], surface labels (n,)) as :func:`candidate_places` gives it.
    """
    fig, ax = _plan_axes(plan, right=1.8)
    ax.scatter(tags[:, 0], tags[:, 1], s=4, color="tab:blue", alpha=0.35, label="tag points", zorder=2)
    positions, surfaces = candidates
    ceiling = np.asarray(surfaces) == "ceiling"
    if (~ceiling).any():
        ax.scatter(positions[~ceiling, 0], positions[~ceiling, 1], s=9, marker="s", facecolors="none", edgecolors="0.45",
                   linewidths=0.6, label="candidate places", zorder=3)
    if ceiling.any():
        ax.scatter(positions[ceiling, 0], positions[ceiling, 1], s=12, marker="x", color="0.45", linewidths=0.6,
                   label="ceiling places", zorder=3)
    draw_plan(ax, plan)
    _draw_anchors(ax, anchors)
    ax.set_title(title, fontsize=8, y=TITLE_Y)
    points = ax.legend(fontsize=7, loc="lower left", bbox_to_anchor=(1.02, 0.0))
    if _material_legend(ax, plan):
        ax.add_artist(points)  # a second legend replaces the first unless it is kept as an artist
    return fig


# --- writing ---------------------------------------------------------------------------------


def configuration_label(row: dict[str, Any], recommended: int) -> str:
    """``<arrangement>, N = <n>, <device>``, marked when the row is the ``recommended`` combination."""
    which = " (recommended)" if int(row["combination"]) == recommended else ""
    return f"{row['arrangement']}, N = {int(row['n_anchors'])}, {row['device']}{which}"


def configuration_title(result: DesignResult, heatmap: HeatMap, recommended: int) -> str:
    """``<scenario>: <quantity>, <arrangement>, N = <n>, <device>`` (see :func:`configuration_label`)."""
    return (f"{result.scenario.name}: {heatmap.label.rsplit(' [', 1)[0]}, "
            f"{configuration_label(heatmap.configuration, recommended)}")


def scale_limits(maps: Sequence[HeatMap]) -> dict[str, tuple[float, float]]:
    """One colour scale per quantity over all its maps: F over [0, 1]; counts from 0 to the most;
    errors from 0 to the 95th percentile of every map's cells, so that a few cells far off
    (the colour bar's top colour) leave the rest of the scale to the others."""
    limits = {}
    for quantity in dict.fromkeys(m.quantity for m in maps):
        values = np.concatenate([m.data[quantity].to_numpy(float) for m in maps if m.quantity == quantity])
        values = values[np.isfinite(values)]
        if quantity.startswith("F_"):
            limits[quantity] = (0.0, 1.0)
        elif not values.size:
            limits[quantity] = (0.0, 1.0)
        else:
            top = float(np.percentile(values, 95)) if quantity.endswith("_error") else float(values.max())
            limits[quantity] = (0.0, max(top, 1e-9))
    return limits


def write_heatmaps(result: DesignResult, folder: str | Path, figures: bool = True) -> list[Path]:
    """Write every heat map's CSV, and with ``figures`` its PNG and ``site_plan.png``, into ``folder``.

    Returns
    -------
    list of Path
        The files written.
    """
    folder = Path(folder)
    threshold = result.scenario.target.error_thresholds[0]
    best = result.best
    maps = heatmaps(result.errors, result.combinations, best.combination, threshold)
    written = []
    for heatmap in maps:
        path = folder / f"{heatmap.name}.csv"
        heatmap.data.to_csv(path, index=False)
        written.append(path)
    if not figures:
        return written
    plan = plan_drawing(result.scenario)
    limits = scale_limits(maps)
    figure = HeatmapFigure(plan, maps[0].data)
    drawn: dict[tuple[int, str], Path] = {}
    for heatmap in maps:
        row = heatmap.configuration
        path = folder / f"{heatmap.name}.png"
        key = (int(row["combination"]), heatmap.quantity)
        if key in drawn:  # the recommended combination's map again, under its arrangement's name
            shutil.copyfile(drawn[key], path)
        else:
            anchors = result.anchors_of(str(row["arrangement"]), int(row["n_anchors"]), str(row["device"]),
                                        int(row["repeats"]))
            title = configuration_title(result, heatmap, best.combination)
            drawn[key] = figure.save(heatmap, anchors, title, limits[heatmap.quantity], path)
        written.append(path)
    title = (f"{result.scenario.name}: plan, recommended anchors ({best.arrangement}, N = {best.n_anchors}, "
             f"{best.device})")
    fig = plot_site_plan(plan, candidate_places(result.scenario), np.asarray(best.anchor_positions), result.tag_positions,
                         title)
    written.append(save_png(fig, folder / "site_plan.png"))
    return written

