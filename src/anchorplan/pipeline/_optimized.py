"""The ``optimized`` arrangement: anchors placed by a search, screened analytically.

Unlike a fixed pattern, a searched arrangement depends on the tag points, the device and
the repeats (the screen's range variance A²/3 + σ(d)²/R does), so it is planned per ranging
group: for each (N, device, repeats) the search (:mod:`anchorplan.placement`) returns its
best ``finalists`` placements by the screen, each becomes a task of the run, and the
Monte-Carlo results decide among them (:mod:`._confirm`). In a site, the context's
``pair_effects`` carry what the walls and the range limits do to each (tag point, candidate)
pair, and the screen accounts for them (docs/placement.md, "Sites").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from anchorplan._errors import InputError
from anchorplan.models._device import DeviceModel
from anchorplan.models._scenario import Domain

if TYPE_CHECKING:  # the search's package imports numba: loaded where a search runs, not where its
    # strategy is only registered (a figure writer asks the strategies for a scenario's candidates)
    from anchorplan.placement._effects import PairEffects

Face = Literal["x-min", "x-max", "y-min", "y-max", "floor", "ceiling", "point"]

#: A fixed anchor matches a candidate place closer than this [m].
FIXED_TOLERANCE = 1e-3


class OptimizedOptions(BaseModel):
    """Options of the ``optimized`` arrangement strategy (``arrangements[i].options``)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    objective: Literal["mean-error", "log-det", "coverage"] = Field(
        default="mean-error",
        description="Screen objective the search minimises: 'mean-error' (predicted mean error over the tag "
        "points [m]), 'log-det' (maximises the regularised mean log-det of the Fisher information) or "
        "'coverage' (maximises predicted F(threshold)).",
    )
    threshold: float | None = Field(
        default=None, gt=0.0, allow_inf_nan=False,
        description="ε [m] of the 'coverage' objective; default the scenario's first error threshold.",
    )
    finalists: int = Field(default=5, ge=1, le=100, description="Best screened placements per (N, device, repeats) "
                           "confirmed by Monte-Carlo [-].")
    restarts: int = Field(default=4, ge=0, le=1000, description="Seeded restarts of the swap search [-].")
    enumeration_limit: int = Field(default=20000, ge=0, le=10_000_000,
                                   description="Enumerate every subset when there are at most this many [-].")
    min_spacing: float = Field(default=0.0, ge=0.0, allow_inf_nan=False,
                               description="Least distance between two chosen anchors [m].")
    fixed: tuple[tuple[float, float, float], ...] = Field(
        default=(), description="Anchors that already exist and must be kept [m]; each on a candidate place.")
    max_per_face: int | None = Field(default=None, ge=1, description="Most anchors on one face (wall, floor, "
                                     "ceiling; explicit points count as one face) [-].")
    faces: tuple[Face, ...] | None = Field(default=None, min_length=1,
                                           description="Use only candidates on these faces ('point': the "
                                           "explicit places); default all.")


@dataclass(frozen=True)
class SearchContext:
    """What a searched arrangement needs beyond the candidates: the ranging group it serves.

    Attributes
    ----------
    tag_positions : (n_tags, 3) array [m]
    device : DeviceModel
    n_repeats : int
    bias_mode : str
    error_thresholds : tuple of float [m]
    seed : int
        Seed of the search's restarts (derived from the run's seed and the group).
    pair_effects : PairEffects, optional
        Per (tag point, candidate place) pair, arrays (n_tags, n_candidates) over all the
        candidates the strategy is given (before its ``faces`` filter): path bias [m], added
        σ [m] (in quadrature with the device's σ(d), per measurement) and usable (bool; False:
        out of range or link lost). None: every pair in clear line of sight and in range (the
        box room's screen, unchanged).
    bounds : (2, 3) array [m], optional
        The solvers' box when the run is bounded (``simulation.bounded``): the screen then
        does not penalise coplanar anchors for mirror images outside it. None: unbounded.
    """

    tag_positions: np.ndarray
    device: DeviceModel
    n_repeats: int
    bias_mode: str
    error_thresholds: tuple[float, ...]
    seed: int
    pair_effects: PairEffects | None = None
    bounds: np.ndarray | None = None


@dataclass(frozen=True)
class ScreenedPlacement:
    """One finalist of a search.

    Attributes
    ----------
    positions : (n_anchors, 3) array [m]
    rank : int
        0 for the best screened.
    objective : float
        The search's objective value: predicted mean error [m], mean log det J [-] or
        predicted F(threshold) [-], as the options' ``objective`` says.
    predicted_mean_error : float [m]
    predicted_fraction : dict
        ε [m] → predicted F(ε) [-] at the scenario's error thresholds.
    found_by : str
        Which part of the search found it (enumeration, a greedy rule, a restart).
    predicted_localized_fraction : float [-]
        Share of the tag points the screen expects at least 4 usable anchors for.
    """

    positions: np.ndarray
    rank: int
    objective: float
    predicted_mean_error: float
    predicted_fraction: dict[float, float]
    found_by: str = ""
    predicted_localized_fraction: float = 1.0


def optimized(n_anchors: int, candidates, domain: Domain, *, context: SearchContext,
              **options) -> list[ScreenedPlacement]:
    """Anchors placed by a search over the candidate places (greedy + swap on an analytic screen).

    Returns the ``finalists`` best placements by the screen, best first; the design run
    confirms them by Monte-Carlo and keeps the best simulated one.
    """
    from anchorplan.placement import search_placements
    from anchorplan.placement._effects import check_effects

    settings = OptimizedOptions.model_validate(options)
    positions, labels = candidates.positions, np.asarray(candidates.planes, dtype=object)
    effects = context.pair_effects
    if effects is not None:
        effects = check_effects(effects, len(context.tag_positions), len(positions))
    if settings.faces is not None:
        keep = np.isin(labels, settings.faces)
        positions, labels = positions[keep], labels[keep]
        effects = None if effects is None else effects.columns(keep)
    fixed = _fixed_indices(settings.fixed, positions)
    if len(fixed) > n_anchors:
        raise InputError("options.fixed", [list(p) for p in settings.fixed],
                         f"{len(fixed)} fixed anchors for N = {n_anchors}")
    thresholds = tuple(dict.fromkeys(
        ((settings.threshold,) if settings.threshold is not None else ()) + tuple(context.error_thresholds)))
    found = search_placements(
        positions, labels, context.tag_positions, context.device, context.n_repeats, n_anchors,
        bias_mode=context.bias_mode, objective=settings.objective, threshold=thresholds,
        finalists=settings.finalists, restarts=settings.restarts, enumeration_limit=settings.enumeration_limit,
        min_spacing=settings.min_spacing, fixed=tuple(fixed), max_per_face=settings.max_per_face, seed=context.seed,
        pair_effects=effects, bounds=context.bounds,
    )
    return [
        ScreenedPlacement(
            positions=np.asarray(p.positions, float), rank=rank, objective=float(p.objective_value),
            predicted_mean_error=float(p.mean_error),
            predicted_fraction={float(t): float(f) for t, f in zip(p.thresholds, p.predicted_fraction)},
            found_by=p.found_by, predicted_localized_fraction=p.localized_fraction,
        )
        for rank, p in enumerate(found)
    ]


def _fixed_indices(fixed: tuple[tuple[float, float, float], ...], positions: np.ndarray) -> list[int]:
    indices = []
    for i, point in enumerate(fixed):
        distance = np.linalg.norm(positions - np.asarray(point, float), axis=1) if len(positions) else np.array([np.inf])
        if distance.min() > FIXED_TOLERANCE:
            raise InputError(f"options.fixed[{i}]", list(point), "not on any candidate place of the allowed faces "
                             f"(nearest is {distance.min():.3g} m away)")
        indices.append(int(np.argmin(distance)))
    if len(set(indices)) < len(indices):
        raise InputError("options.fixed", [list(p) for p in fixed], "two fixed anchors share a candidate place")
    return indices


optimized.options_model = OptimizedOptions  # type: ignore[attr-defined]
optimized.searches = True  # type: ignore[attr-defined]
