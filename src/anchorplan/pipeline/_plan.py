"""Planning a design run: the resolved steps, layouts, groups and tasks, as plain data.

:func:`plan_design` does everything that comes before simulating — resolve the steps, build
the tag points and the layouts of every arrangement and N, enumerate the groups and
combinations (Fig. 2), give each group its random-stream key — and returns a
:class:`DesignPlan` whose :attr:`~DesignPlan.tasks` an executor runs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np

from anchorplan._errors import InputError
from anchorplan._plugins import resolve_step
from anchorplan.models._scenario import Scenario
from anchorplan.pipeline._combinations import Combination, RangingGroup, enumerate_combinations
from anchorplan.pipeline._evaluate import Evaluator
from anchorplan.pipeline._layouts import anchor_layouts, strategy_options, tag_positions
from anchorplan.pipeline._optimized import SearchContext
from anchorplan.pipeline._strategies import build_candidates
from anchorplan.ranging import combination_key
from anchorplan.pipeline._tasks import GroupTask, SolveStep, planned_solves


@dataclass(frozen=True)
class ResolvedSteps:
    """A run's steps resolved to callables: strategies, the scenario's solvers and fusion
    rules by name, and the perturbation."""

    strategies: Mapping[str, Callable[..., np.ndarray]]
    solvers: Mapping[str, Callable[..., Any]]
    fusions: Mapping[str, Callable[..., Any]]
    perturb: Callable[..., np.ndarray]


@dataclass(frozen=True)
class SearchedGroup:
    """The finalists a searched arrangement planned for one ranging group.

    Attributes
    ----------
    group : int
        Ranging-group index.
    finalists : tuple of ScreenedPlacement
        Best screened first.
    tasks : tuple of int
        The task confirming each finalist (same order).
    """

    group: int
    finalists: tuple
    tasks: tuple[int, ...]


@dataclass(frozen=True)
class DesignPlan:
    """Everything a design run will do, before any of it is done.

    Attributes
    ----------
    scenario : Scenario
    seed : int
        Entropy of the run's SeedSequence.
    tag_positions : (n_tags, 3) array [m]
    layouts : dict
        (arrangement label, N) → anchor positions (N, 3) [m].
    groups : list of RangingGroup
    combinations : list of Combination
    tasks : list of GroupTask
        One per group of a fixed arrangement, one per finalist of a searched one, in group order.
    searches : list of SearchedGroup
        The groups of searched arrangements and their finalists.
    """

    scenario: Scenario
    seed: int
    tag_positions: np.ndarray
    layouts: dict[tuple[str, int], np.ndarray]
    groups: list[RangingGroup]
    combinations: list[Combination]
    tasks: list[GroupTask]
    searches: list[SearchedGroup] = field(default_factory=list)

    @property
    def total_solves(self) -> int:
        """Position solves of the whole run."""
        return int(sum(task.n_solves for task in self.tasks))


def evaluators_for(scenario: Scenario, fusions, solvers, solver_steps, fusion_steps) -> tuple[Evaluator, ...]:
    """The (fusion, solver) pairs of a task, fusion outer, solver inner (the table's order)."""
    sim = scenario.simulation
    bounds = scenario.domain.bounds if sim.bounded else None
    return tuple(
        Evaluator(fusion, solver, fusion_steps[fusion],
                  SolveStep(solver_steps[solver], solver, sim.start, bounds, dict(sim.solver_options.get(solver, {}))))
        for fusion in fusions
        for solver in solvers
    )


def plan_design(scenario: Scenario, seed: int, steps: ResolvedSteps, chunk_size: int,
                search_progress: Callable[[int, int], None] | None = None) -> DesignPlan:
    """Plan a design run (resolved steps in, plain tasks out).

    Parameters
    ----------
    scenario : Scenario
    seed : int
        Entropy of the run.
    steps : ResolvedSteps
    chunk_size : int
        Most simulated ranges held at once.
    search_progress : callable, optional
        ``search_progress(searches_done, searches_total)`` after each placement search (one
        per ranging group of a searched arrangement).
    """
    sim = scenario.simulation
    tags = tag_positions(scenario)
    layouts = anchor_layouts(scenario, steps.strategies)
    groups, combinations = enumerate_combinations(scenario)
    evaluators = evaluators_for(scenario, sim.fusion, sim.solvers, steps.solvers, steps.fusions)
    searched = searched_arrangements(scenario, steps.strategies)
    candidates = build_candidates(scenario.anchor_places, scenario.domain) if searched else None
    tasks: list[GroupTask] = []
    searches: list[SearchedGroup] = []

    def add_task(group: RangingGroup, anchors: np.ndarray, finalist: int | None = None) -> int:
        tasks.append(GroupTask(
            index=len(tasks), group=group.index, anchor_positions=anchors, tag_positions=tags,
            device=group.device, n_repeats=group.n_repeats, key=combination_key(seed, group.index),
            evaluators=evaluators, perturb=steps.perturb, bias_mode=sim.bias_mode, chunk_size=chunk_size,
            n_solves=planned_solves(len(tags), group.n_repeats, sim.fusion, len(sim.solvers)), finalist=finalist,
            motion=scenario.motion,
        ))
        return len(tasks) - 1

    n_searches = sum(1 for g in groups if g.arrangement in searched)
    for group in groups:
        if group.arrangement not in searched:
            add_task(group, layouts[(group.arrangement, group.n_anchors)])
            continue
        index, strategy, options = searched[group.arrangement]
        context = SearchContext(tags, group.device, group.n_repeats, sim.bias_mode,
                                tuple(scenario.target.error_thresholds), int(combination_key(seed, group.index)))
        field_name = f"arrangements[{index}]"
        try:
            finalists = tuple(strategy(group.n_anchors, candidates, scenario.domain, context=context, **options))
        except InputError as exc:
            raise InputError(f"{field_name}.{exc.field}", exc.value, f"{exc.reason} (N = {group.n_anchors})") from None
        if not finalists:
            raise InputError(field_name, scenario.arrangements[index].name,
                             f"the search found no placement for N = {group.n_anchors}")
        for finalist in finalists:
            if np.shape(finalist.positions) != (group.n_anchors, 3):
                raise InputError(field_name, scenario.arrangements[index].name, f"search returned shape "
                                 f"{np.shape(finalist.positions)} for N = {group.n_anchors}")
        numbers = tuple(add_task(group, np.asarray(f.positions, float), rank) for rank, f in enumerate(finalists))
        searches.append(SearchedGroup(group.index, finalists, numbers))
        if search_progress is not None:
            search_progress(len(searches), n_searches)
    return DesignPlan(scenario, int(seed), tags, layouts, groups, combinations, tasks, searches)


def searched_arrangements(scenario: Scenario, strategies: Mapping[str, Callable[..., Any]]) -> dict[str, tuple[int, Callable[..., Any], dict[str, Any]]]:
    """Arrangements whose strategy searches per ranging group (it has ``searches = True``):
    label → (index, strategy, validated options)."""
    found = {}
    for index, arrangement in enumerate(scenario.arrangements):
        field_name = f"arrangements[{index}]"
        strategy = resolve_step(arrangement.strategy, strategies, f"{field_name}.strategy")
        if getattr(strategy, "searches", False):
            found[arrangement.name] = (index, strategy, strategy_options(strategy, arrangement, field_name))
    return found
