"""Initialization: tag points and, for every arrangement and N, the anchor layout."""

from __future__ import annotations

from typing import Callable, Mapping

import numpy as np

from anchorplan._errors import InputError
from anchorplan._plugins import resolve_step
from anchorplan.geometry import counts_from_spacing, tag_grid
from anchorplan.models._scenario import Scenario
from anchorplan.pipeline._strategies import ARRANGEMENT_STRATEGIES, Candidates, build_candidates


def tag_positions(scenario: Scenario) -> np.ndarray:
    """The scenario's tag points (n_tags, 3) [m]: explicit points, or the region's uniform grid."""
    region = scenario.tag_region
    if region.points is not None:
        return np.asarray(region.points, float)
    low = np.asarray(region.minimum, float) if region.minimum is not None else scenario.domain.minimum
    high = np.asarray(region.maximum, float) if region.maximum is not None else scenario.domain.maximum
    if region.counts is not None:
        counts = region.counts
    elif region.spacing is not None:
        counts = counts_from_spacing(low, high, region.spacing, region.layout)
    else:
        counts = (5, 5, 3)
    return tag_grid(low, high, counts, region.layout)


def anchor_layouts(
    scenario: Scenario,
    strategies: Mapping[str, Callable[..., np.ndarray]] | None = None,
) -> dict[tuple[str, int], np.ndarray]:
    """Anchor positions for every (arrangement label, N), checked before anything runs.

    Every layout must have N distinct points inside the domain; a strategy that fails says
    which arrangement and N. Searched arrangements (a strategy with ``searches = True``, such
    as ``optimized``) depend on the device and repeats too: they are planned per ranging group
    and are not in this mapping.
    """
    registry = dict(ARRANGEMENT_STRATEGIES if strategies is None else strategies)
    candidates: Candidates = build_candidates(scenario.anchor_places, scenario.domain)
    layouts: dict[tuple[str, int], np.ndarray] = {}
    for index, arrangement in enumerate(scenario.arrangements):
        field = f"arrangements[{index}]"
        strategy = resolve_step(arrangement.strategy, registry, f"{field}.strategy")
        if getattr(strategy, "searches", False):  # planned per ranging group (pipeline/_plan.py)
            continue
        for n in scenario.anchors.values:
            try:
                positions = np.asarray(strategy(n, candidates, scenario.domain, **arrangement.options), float)
            except InputError as exc:
                raise InputError(f"{field}.{exc.field}", exc.value, f"{exc.reason} (N = {n})") from None
            except TypeError as exc:
                raise InputError(f"{field}.options", dict(arrangement.options), f"not accepted by strategy {arrangement.strategy!r}: {exc}") from None
            if positions.shape != (n, 3):
                raise InputError(field, arrangement.name, f"strategy returned shape {positions.shape} for N = {n}, expected ({n}, 3)")
            outside = ~scenario.domain.contains(positions, tolerance=1e-6)
            if outside.any():
                raise InputError(field, arrangement.name, f"anchor {positions[np.argmax(outside)].tolist()} (N = {n}) is outside the domain")
            if len(np.unique(np.round(positions, 9), axis=0)) < n:
                raise InputError(field, arrangement.name, f"two anchors share a position (N = {n})")
            layouts[(arrangement.name, n)] = positions
    return layouts
