"""Initialization: tag points and, for every arrangement and N, the anchor layout."""

from __future__ import annotations

from typing import Any, Callable, Mapping

import numpy as np
from pydantic import BaseModel, ValidationError

from anchorplan._errors import InputError
from anchorplan._plugins import resolve_step
from anchorplan.geometry import counts_from_spacing, tag_grid
from anchorplan.models._loading import first_error
from anchorplan.models._scenario import Arrangement, Scenario
from anchorplan.pipeline._limits import check_run_size
from anchorplan.pipeline._strategies import ARRANGEMENT_STRATEGIES, Candidates, scenario_candidates, strategy_domain


def tag_positions(scenario: Scenario) -> np.ndarray:
    """The scenario's tag points (n_tags, 3) [m]: explicit points, or the region's uniform grid;
    a site's come from its tag regions (``site.tag_regions``).

    The planned run's size is checked first (:func:`~anchorplan.pipeline._limits.check_run_size`),
    so an absurd grid is refused by its field instead of allocated.
    """
    check_run_size(scenario)
    if scenario.site is not None:
        return scenario.environment.tag_points()
    region = scenario.tag_region
    if region.points is not None:
        return np.asarray(region.points, float)
    bounds = scenario.environment.bounds
    low = np.asarray(region.minimum, float) if region.minimum is not None else bounds[0]
    high = np.asarray(region.maximum, float) if region.maximum is not None else bounds[1]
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
    which arrangement and N. A strategy's ``options_model`` (see ``pipeline/_strategies.py``)
    validates the options first, refusing a problem as ``arrangements[i].options.<field>``.
    Searched arrangements (a strategy with ``searches = True``, such as ``optimized``) depend on
    the device and repeats too: they are planned per ranging group and are not in this mapping.
    """
    check_run_size(scenario)
    registry = dict(ARRANGEMENT_STRATEGIES if strategies is None else strategies)
    builtin = set(map(id, ARRANGEMENT_STRATEGIES.values()))
    candidates: Candidates = scenario_candidates(scenario)
    environment, space = scenario.environment, strategy_domain(scenario)
    layouts: dict[tuple[str, int], np.ndarray] = {}
    for index, arrangement in enumerate(scenario.arrangements):
        field = f"arrangements[{index}]"
        strategy = resolve_step(arrangement.strategy, registry, f"{field}.strategy")
        if getattr(strategy, "searches", False):  # planned (and its options checked) per ranging group: _plan.py
            continue
        options = strategy_options(strategy, arrangement, field)
        for n in scenario.anchors.values:
            try:
                positions = np.asarray(strategy(n, candidates, space, **options), float)
            except InputError as exc:
                raise InputError(f"{field}.{exc.field}", exc.value, f"{exc.reason} (N = {n})") from None
            except TypeError as exc:
                raise InputError(f"{field}.options", dict(arrangement.options), f"not accepted by strategy {arrangement.strategy!r}: {exc}") from None
            except Exception as exc:
                if id(strategy) in builtin:
                    raise
                # A plug-in's own failure is reported as the plug-in's, in one line.
                raise InputError(f"{field}.strategy", arrangement.strategy,
                                 f"plug-in strategy failed for N = {n}: {type(exc).__name__}: {exc}") from None
            if positions.shape != (n, 3):
                raise InputError(field, arrangement.name, f"strategy returned shape {positions.shape} for N = {n}, expected ({n}, 3)")
            outside = ~environment.contains(positions, tolerance=1e-6)
            if outside.any():
                raise InputError(field, arrangement.name, f"anchor {positions[np.argmax(outside)].tolist()} (N = {n}) is outside the domain")
            if len(np.unique(np.round(positions, 9), axis=0)) < n:
                raise InputError(field, arrangement.name, f"two anchors share a position (N = {n})")
            layouts[(arrangement.name, n)] = positions
    return layouts


def strategy_options(strategy: Callable[..., Any], arrangement: Arrangement, field: str) -> dict[str, Any]:
    """The options to pass to ``strategy``: validated by its ``options_model`` where it has one.

    Only the options given are passed (validated and converted), so the function's own defaults
    apply to the others. Without ``options_model`` the options go as written.

    Raises
    ------
    InputError
        ``<field>.options.<path>``: the first problem the model finds.
    """
    model: type[BaseModel] | None = getattr(strategy, "options_model", None)
    if model is None:
        return dict(arrangement.options)
    try:
        validated = model.model_validate(arrangement.options)
    except ValidationError as exc:
        error = first_error(exc)
        raise InputError(f"{field}.options.{error.field}", error.value, error.reason) from None
    return {name: getattr(validated, name) for name in validated.model_fields_set}
