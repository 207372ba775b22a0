"""Size of a planned design run, estimated from the scenario alone and checked before any work.

A scenario that validates can still ask for 10¹⁸ tag points or 2⁶² anchors; without this check
such a run dies later in ``range()`` or a numpy allocation, after a while, with a traceback. The
estimate uses only arithmetic on the scenario's numbers (grid sizes are computed as floats, so an
absurd spacing gives a large or infinite count, never an allocation), and each limit below is
refused by the field that exceeds it, with the size and how far above the limit it is.

Limits (documented in docs/architecture.md):

- :data:`MAX_ANCHORS` anchors, :data:`MAX_REPEATS` repeats, :data:`MAX_TAG_POINTS` tag points,
  :data:`MAX_CANDIDATES` candidate places per area;
- :data:`MAX_COMBINATIONS` combinations and :data:`MAX_SOLVES` position solves per run;
- at least :data:`MIN_TAG_POINTS` tag points: F(ε_th) and its confidence limits from fewer points
  say nothing (one point gives "F = 100 % (100 %, 100 %)");
- estimated peak memory at most :data:`MEMORY_FRACTION` of the machine's physical memory.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

from anchorplan._errors import InputError
from anchorplan.geometry import plane_grid_counts, spacing_counts
from anchorplan.models._scenario import Scenario

#: Fewest tag points a run accepts [-]: below it one point moves F by more than 10 percentage
#: points and the normal-approximation limits of the ECDF collapse onto F.
MIN_TAG_POINTS = 10
MAX_TAG_POINTS = 10_000_000
MAX_CANDIDATES = 1_000_000
MAX_ANCHORS = 1_000
MAX_REPEATS = 1_000_000
MAX_COMBINATIONS = 1_000_000
MAX_SOLVES = 10**10
#: Share of the physical memory a run may plan to use.
MEMORY_FRACTION = 0.8
#: Bytes held per simulated range of a chunk (ideal, perturbed, averaged copies) [B].
BYTES_PER_RANGE = 24
#: Bytes held per position solve of a chunk (start, answer, diagnostics, multistart copy) [B].
BYTES_PER_SOLVE = 256
#: Bytes kept per (combination, tag point) for the results (the errors table and its copy) [B].
BYTES_PER_RESULT_ROW = 200


@dataclass(frozen=True)
class RunSize:
    """What a design run will do and hold (floats: sizes may be beyond any integer type).

    Attributes
    ----------
    tag_points : float
    candidates : float
        Candidate anchor places, shared edges counted twice (an upper bound).
    layouts : float
        Arrangements × anchor counts.
    combinations : float
    solves : float
        Position solves of the whole run.
    peak_bytes : float
        Estimated peak memory [B]: the largest chunk plus the kept results.
    """

    tag_points: float
    candidates: float
    layouts: float
    combinations: float
    solves: float
    peak_bytes: float


def physical_memory() -> float:
    """The machine's physical memory [B] (8 GiB where the system does not say)."""
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, OSError, ValueError):
        return 8.0 * 2**30


def _tag_point_count(scenario: Scenario) -> tuple[float, str]:
    """Tag points [-] and the field that sets them."""
    if scenario.site is not None:
        return float(len(scenario.environment.tag_points())), "site.tag_regions"
    region = scenario.tag_region
    if region.points is not None:
        return float(len(region.points)), "tag_region.points"
    if region.counts is not None:
        return math.prod(float(c) if c < 1e300 else math.inf for c in region.counts), "tag_region.counts"
    if region.spacing is not None:
        bounds = scenario.environment.bounds
        low = region.minimum if region.minimum is not None else bounds[0]
        high = region.maximum if region.maximum is not None else bounds[1]
        with_inf = spacing_counts(low, high, region.spacing, region.layout)
        return float(math.prod(float(c) for c in with_inf)), "tag_region.spacing"
    return 75.0, "tag_region"  # the default 5 × 5 × 3 grid


def _check_counts(scenario: Scenario) -> None:
    """The integer inputs, before any arithmetic with them (an int of 10⁴⁰⁰ overflows a float)."""
    anchors = scenario.anchors
    if anchors.maximum > MAX_ANCHORS:
        raise _too_large("anchors.maximum", anchors.maximum, "anchors", anchors.maximum, MAX_ANCHORS)
    for index, repeats in enumerate(scenario.simulation.repeats):
        if repeats > MAX_REPEATS:
            raise _too_large(f"simulation.repeats[{index}]", repeats, "repeats", repeats, MAX_REPEATS)


def planned_run(scenario: Scenario, chunk_size: int | None = None) -> RunSize:
    """Estimate the size of ``scenario``'s design run without doing any of it.

    Parameters
    ----------
    scenario : Scenario
    chunk_size : int, optional
        Most ranges simulated at once; default ``scenario.simulation.chunk_size``.

    Returns
    -------
    RunSize
        ``solves = T · A · N_count · D · Σ_R Σ_f (R if f = mean-position else 1) · S`` and
        ``peak_bytes = BYTES_PER_RANGE · T_c·R·K + BYTES_PER_SOLVE · T_c·R + BYTES_PER_RESULT_ROW · C·T``
        with T tag points, A arrangements, D devices, S solvers, C combinations, K the most
        anchors, R the most repeats and T_c = min(T, max(1, chunk // (R·K))) tags per chunk.
    """
    _check_counts(scenario)
    sim = scenario.simulation
    tags, _ = _tag_point_count(scenario)
    candidates = float(len(scenario.anchor_places.points))
    for area in () if scenario.site is not None else scenario.anchor_places.areas:
        u, v = plane_grid_counts(area.plane, *scenario.environment.bounds,
                                 dict(area.extent), area.counts, area.spacing)
        candidates += u * v
    if scenario.site is not None:
        candidates = float(len(scenario.environment.candidate_places()))
    counts = float(len(scenario.anchors.values))
    layouts = len(scenario.arrangements) * counts
    groups = layouts * len(scenario.devices) * len(sim.repeats)
    combinations = groups * len(sim.fusion) * len(sim.solvers)
    per_group_solves = sum(r if f == "mean-position" else 1 for r in sim.repeats for f in sim.fusion)
    solves = tags * layouts * len(scenario.devices) * per_group_solves * len(sim.solvers)
    most_anchors, most_repeats = scenario.anchors.maximum, max(sim.repeats)
    chunk = chunk_size or sim.chunk_size
    tags_per_chunk = min(tags, float(min(max(1, chunk // (most_repeats * most_anchors)), 10**15)))
    chunk_ranges = tags_per_chunk * most_repeats * most_anchors
    peak = (BYTES_PER_RANGE * chunk_ranges + BYTES_PER_SOLVE * tags_per_chunk * most_repeats
            + BYTES_PER_RESULT_ROW * combinations * tags)
    return RunSize(tags, candidates, layouts, combinations, solves, peak)


def check_run_size(scenario: Scenario, chunk_size: int | None = None) -> RunSize:
    """:func:`planned_run`, refusing a run beyond a limit of this module or this machine's memory.

    Raises
    ------
    InputError
        Naming the field that makes the run too large, its size and how far above the limit.
    """
    size = planned_run(scenario, chunk_size)
    tags, field = _tag_point_count(scenario)
    if tags > MAX_TAG_POINTS:
        raise _too_large(field, None, "tag points", tags, MAX_TAG_POINTS)
    if tags < MIN_TAG_POINTS:
        raise InputError(field, None, f"{tags:.0f} tag point{'s' if tags != 1 else ''}: F(ε_th) and its confidence "
                         f"limits from fewer than {MIN_TAG_POINTS} points say nothing; use at least {MIN_TAG_POINTS}")
    for index, area in enumerate(() if scenario.site is not None else scenario.anchor_places.areas):
        u, v = plane_grid_counts(area.plane, *scenario.environment.bounds,
                                 dict(area.extent), area.counts, area.spacing)
        if u * v > MAX_CANDIDATES:
            which = "counts" if area.counts is not None else "spacing"
            raise _too_large(f"anchor_places.areas[{index}].{which}", None, "candidate places", u * v, MAX_CANDIDATES)
    breakdown = (f"{len(scenario.arrangements)} arrangements × {size.layouts / len(scenario.arrangements):.0f} "
                 f"anchor counts × {len(scenario.devices)} devices × {len(scenario.simulation.repeats)} repeats "
                 f"× {len(scenario.simulation.fusion)} fusions × {len(scenario.simulation.solvers)} solvers")
    if size.combinations > MAX_COMBINATIONS:
        raise _too_large("anchors", None, f"combinations ({breakdown})", size.combinations, MAX_COMBINATIONS)
    if size.solves > MAX_SOLVES:
        raise _too_large("simulation.repeats", None, f"position solves ({tags:.3g} tag points, {breakdown})",
                         size.solves, MAX_SOLVES)
    budget = MEMORY_FRACTION * physical_memory()
    if size.peak_bytes > budget:
        raise InputError(
            "simulation", None,
            f"the planned run needs about {size.peak_bytes / 2**30:.3g} GiB ({tags:.3g} tag points, {breakdown}, "
            f"up to {scenario.anchors.maximum} anchors × {max(scenario.simulation.repeats)} repeats per tag point), "
            f"{size.peak_bytes / budget:.3g} times the {budget / 2**30:.3g} GiB this machine allows "
            f"({MEMORY_FRACTION:.0%} of its memory); use fewer tag points, repeats or combinations")
    return size


def _too_large(field: str, value: object, what: str, size: float, limit: int) -> InputError:
    amount = "infinitely many" if math.isinf(size) else f"{size:.4g}"
    factor = "" if math.isinf(size) else f", {size / limit:.3g} times too many"
    return InputError(field, value, f"{amount} {what}; the limit is {limit:,}{factor}")
