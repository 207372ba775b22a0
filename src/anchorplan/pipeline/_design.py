"""One pipeline: the design run of the paper's Fig. 2, with every step replaceable.

Like pvlib's ModelChain, :class:`DesignChain` holds the steps — arrangement strategies,
perturbation, fusion rules, solvers, confidence limits — each a registered name or a callable,
and :meth:`DesignChain.run` walks the combinations, evaluates each and selects (eq. 3–4).
:func:`design` is the one-call form.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np
import pandas as pd

from anchorplan._plugins import resolve_step
from anchorplan.geometry import outside_hull, planarity
from anchorplan.models._scenario import Scenario
from anchorplan.pipeline._checkpoint import Checkpoint
from anchorplan.pipeline._combinations import Combination, RangingGroup, enumerate_combinations
from anchorplan.pipeline._evaluate import Evaluator, GroupOutcome, evaluate_group
from anchorplan.pipeline._fusion import FUSIONS
from anchorplan.pipeline._layouts import anchor_layouts, tag_positions
from anchorplan.pipeline._result import DesignResult, threshold_label
from anchorplan.pipeline._select import select_combination
from anchorplan.pipeline._strategies import ARRANGEMENT_STRATEGIES
from anchorplan.positioning import SOLVERS, locate
from anchorplan.ranging import combination_keys, perturb_ranges
from anchorplan.statistics import (
    ecdf,
    ecdf_limits,
    error_summary,
    expanded_uncertainty_of_mean,
    localization_errors,
)

PERTURBATIONS: dict[str, Callable[..., np.ndarray]] = {"uniform-gaussian": perturb_ranges}

#: Anchors thinner than this [m] (smallest principal std) count as one plane.
COPLANAR_TOLERANCE = 1e-3

ProgressCallback = Callable[[int, int], None]


def _step_name(step: Any) -> str:
    return step if isinstance(step, str) else f"{getattr(step, '__module__', '?')}.{getattr(step, '__qualname__', repr(step))}"


@dataclass
class DesignChain:
    """The design run's replaceable steps.

    Parameters
    ----------
    strategies : mapping, optional
        Extra arrangement strategies by name (added to the registered ones).
    solvers : mapping, optional
        Extra solvers by name (added to :data:`anchorplan.SOLVERS`).
    fusions : mapping, optional
        Extra fusion rules by name (added to :data:`anchorplan.FUSIONS`).
    perturbation : str or callable
        Registered perturbation (``"uniform-gaussian"``, Fig. 3) or a callable
        ``perturb(ideal (T, K) [m], device, n_repeats, keys (T,) uint64, bias_mode) -> (T, R, K) [m]``.
    chunk_size : int, optional
        Most simulated ranges held at once; default the scenario's ``simulation.chunk_size``.
    """

    strategies: Mapping[str, Callable[..., np.ndarray]] = field(default_factory=dict)
    solvers: Mapping[str, Callable[..., Any]] = field(default_factory=dict)
    fusions: Mapping[str, Callable[..., Any]] = field(default_factory=dict)
    perturbation: str | Callable[..., np.ndarray] = "uniform-gaussian"
    chunk_size: int | None = None

    def _registries(self) -> tuple[dict, dict, dict]:
        return (
            {**ARRANGEMENT_STRATEGIES, **self.strategies},
            {**SOLVERS, **self.solvers},
            {**FUSIONS, **self.fusions},
        )

    def fingerprint(self, scenario: Scenario, seed: int) -> str:
        """Identity of a run: equal fingerprints give identical numbers (used for resuming)."""
        payload = {
            "scenario": scenario.model_dump(mode="json", exclude={"simulation": {"chunk_size"}}),
            "seed": seed,
            "steps": [_step_name(self.perturbation)]
            + sorted(f"{k}={_step_name(v)}" for k, v in {**self.strategies, **self.solvers, **self.fusions}.items()),
        }
        return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:16]

    def run(
        self,
        scenario: Scenario,
        seed: int | None = None,
        *,
        progress: ProgressCallback | None = None,
        checkpoint_dir: str | Path | None = None,
    ) -> DesignResult:
        """Walk every combination, evaluate it, and select the optimum (eq. 3–4).

        Parameters
        ----------
        scenario : Scenario
        seed : int, optional
            Overrides ``scenario.seed``; with neither, fresh entropy (reported in the result).
        progress : callable, optional
            ``progress(solves_done, solves_total)`` after each chunk.
        checkpoint_dir : path, optional
            Folder where each finished ranging group is saved; a rerun of the same scenario
            and seed loads them instead of recomputing, so an interrupted run loses nothing
            it had finished.
        """
        strategies, solvers, fusions = self._registries()
        entropy = seed if seed is not None else scenario.seed
        if entropy is None:
            entropy = int(np.random.SeedSequence().entropy)  # type: ignore[arg-type]
        sim = scenario.simulation
        perturb = resolve_step(self.perturbation, PERTURBATIONS, "perturbation")
        solver_steps = {name: resolve_step(name, solvers, "simulation.solvers") for name in sim.solvers}
        _check_solver_options(solver_steps, sim.solver_options)
        fusion_steps = {name: resolve_step(name, fusions, "simulation.fusion") for name in sim.fusion}
        tags = tag_positions(scenario)
        layouts = anchor_layouts(scenario, strategies)
        groups, combinations = enumerate_combinations(scenario)
        keys = combination_keys(np.random.SeedSequence(entropy), len(groups))
        bounds = scenario.domain.bounds if sim.bounded else None
        chunk = self.chunk_size or sim.chunk_size

        per_group_solves = [
            len(tags) * sum(g.n_repeats if f == "mean-position" else 1 for f in sim.fusion) * len(sim.solvers)
            for g in groups
        ]
        total = int(sum(per_group_solves))
        done = 0

        def advance(n: int) -> None:
            nonlocal done
            done += n
            if progress is not None:
                progress(done, total)

        store = Checkpoint(checkpoint_dir, self.fingerprint(scenario, entropy)) if checkpoint_dir else None
        outcomes: list[GroupOutcome] = []
        for group in groups:
            keys_of_group = [(f, s) for f in sim.fusion for s in sim.solvers]
            cached = store.load(group.index, keys_of_group, len(tags)) if store else None
            if cached is not None:
                outcomes.append(cached)
                advance(per_group_solves[group.index])
                continue
            anchors = layouts[(group.arrangement, group.n_anchors)]
            evaluators = [
                Evaluator(fusion, solver, fusion_steps[fusion],
                          _solve_with(solver_steps[solver], solver, sim.start, bounds, sim.solver_options.get(solver, {})))
                for fusion in sim.fusion
                for solver in sim.solvers
            ]
            outcome = evaluate_group(
                anchors, tags, group.device, group.n_repeats, keys[group.index], evaluators,
                perturb, sim.bias_mode, chunk, advance,
            )
            if store:
                store.save(group.index, outcome)
            outcomes.append(outcome)
        result = _assemble(scenario, int(entropy), tags, layouts, groups, combinations, outcomes)
        if store and store.recovered:
            result = replace(result, warnings=tuple(store.recovered) + result.warnings)
        return result


def _check_solver_options(solver_steps: dict[str, Callable[..., Any]], options: dict[str, dict[str, Any]]) -> None:
    """Refuse options for solvers the run does not use, options a solver's model refuses, and
    solvers that break the solver contract (one tiny solve each, before any work)."""
    from pydantic import ValidationError

    from anchorplan._errors import InputError
    from anchorplan.models._loading import first_error
    from anchorplan.positioning._validate import solver_options_model

    for name, given in options.items():
        field = f"simulation.solver_options.{name}"
        if name not in solver_steps:
            raise InputError(field, given, f"not one of the run's solvers ({', '.join(solver_steps)})")
        if not isinstance(given, dict):
            raise InputError(field, given, "must map option names to values")
    anchors = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    for index, (name, step) in enumerate(solver_steps.items()):
        field = f"simulation.solver_options.{name}"
        given = options.get(name, {})
        model = solver_options_model(step)
        if model is not None:
            try:
                model.model_validate(given)
            except ValidationError as exc:
                error = first_error(exc)
                raise InputError(f"{field}.{error.field}", error.value, error.reason) from None
        try:  # one tiny solve: the solver itself shows it keeps the contract and takes the options
            locate(anchors, np.ones((1, 4)), solver=step, **given)
        except InputError as exc:
            raise InputError(f"simulation.solvers[{index}]", name, exc.reason) from None
        except TypeError as exc:
            raise InputError(field, given, str(exc)) from None


def _solve_with(solver: Callable[..., Any], name: str, start: str, bounds: np.ndarray | None,
                options: dict[str, Any]):
    def solve(anchor_positions: np.ndarray, ranges: np.ndarray):
        return locate(anchor_positions, ranges, solver=solver, initial=start, bounds=bounds, full_output=True, **options)

    solve.__name__ = f"solve_{name}"
    return solve


def _assemble(
    scenario: Scenario,
    seed: int,
    tags: np.ndarray,
    layouts: dict[tuple[str, int], np.ndarray],
    groups: list[RangingGroup],
    combinations: list[Combination],
    outcomes: list[GroupOutcome],
) -> DesignResult:
    target = scenario.target
    thresholds = sorted(set(target.cdf_thresholds) | set(target.error_thresholds))
    geometry = {
        key: (planarity(anchors), float(outside_hull(anchors, tags).mean()))
        for key, anchors in layouts.items()
    }
    rows, error_blocks, warnings = [], [], []
    for combo in combinations:
        group = combo.group
        outcome = outcomes[group.index]
        key = (combo.fusion, combo.solver)
        estimated = outcome.positions[key]
        errors = localization_errors(tags, estimated)
        stats = error_summary(errors)
        fractions = ecdf(errors, np.asarray(thresholds))
        low, up = ecdf_limits(fractions, len(errors), target.confidence_limits, target.confidence)
        thickness, outside = geometry[(group.arrangement, group.n_anchors)]
        notes = []
        if thickness < COPLANAR_TOLERANCE:
            notes.append("anchors coplanar: mirror solutions across their plane")
        if outside > 0:
            notes.append(f"{outside:.0%} of tag points outside the anchors' convex hull")
        if outcome.beyond_sigma_fraction > 0:
            notes.append(f"{outcome.beyond_sigma_fraction:.1%} of ranges beyond the σ table ({group.device.max_modelled_range:g} m): last σ used")
        if outcome.n_nonconverged[key]:
            notes.append(f"{outcome.n_nonconverged[key]} of {outcome.n_solves[key]} solves not converged")
        row: dict[str, Any] = {
            "combination": combo.index,
            "arrangement": group.arrangement,
            "n_anchors": group.n_anchors,
            "device": group.device.name,
            "repeats": group.n_repeats,
            "fusion": combo.fusion,
            "solver": combo.solver,
        }
        for t, f, lo, hi in zip(thresholds, fractions, low, up):
            label = threshold_label(t)
            row[f"F_{label}"], row[f"F_low_{label}"], row[f"F_up_{label}"] = float(f), float(lo), float(hi)
        row.update(stats)
        row["mean_error_expanded_uncertainty"] = expanded_uncertainty_of_mean(errors, 2.0)
        row["energy"] = scenario.energy.localization_energy(group.n_anchors, group.n_repeats)
        row["time"] = scenario.energy.localization_time(group.n_anchors, group.n_repeats)
        row["n_solves"] = outcome.n_solves[key]
        row["n_nonconverged"] = outcome.n_nonconverged[key]
        row["anchor_planarity"] = thickness
        row["tags_outside_hull"] = outside
        row["ranges_beyond_sigma_table"] = outcome.beyond_sigma_fraction
        row["warnings"] = "; ".join(notes)
        rows.append(row)
        for note in notes:
            warnings.append(f"{group.arrangement}, N={group.n_anchors}, {group.device.name}, "
                            f"{group.n_repeats} repeats, {combo.fusion}, {combo.solver}: {note}")
        error_blocks.append(pd.DataFrame({
            "combination": combo.index,
            "tag": np.arange(len(tags)),
            "x": tags[:, 0], "y": tags[:, 1], "z": tags[:, 2],
            "x_estimated": estimated[:, 0], "y_estimated": estimated[:, 1], "z_estimated": estimated[:, 2],
            "error": errors,
        }))
    table = pd.DataFrame(rows)
    objective = {"anchors": table["n_anchors"], "energy": table["energy"], "time": table["time"]}[scenario.energy.objective]
    objective_name = {"anchors": "number of anchors", "energy": "energy [J]", "time": "time [s]"}[scenario.energy.objective]
    selections = tuple(
        select_combination(
            table[f"F_{threshold_label(t)}"].to_numpy(), objective.to_numpy(float),
            table["n_anchors"].to_numpy(), target.coverage, t, objective_name,
        )
        for t in target.error_thresholds
    )
    return DesignResult(
        scenario=scenario,
        seed=seed,
        tag_positions=tags,
        layouts=layouts,
        combinations=table,
        errors=pd.concat(error_blocks, ignore_index=True),
        selections=selections,
        warnings=tuple(warnings),
    )


def design(
    scenario: Scenario,
    seed: int | None = None,
    *,
    progress: ProgressCallback | None = None,
    checkpoint_dir: str | Path | None = None,
    **steps: Any,
) -> DesignResult:
    """Run the design tool on ``scenario`` (paper Fig. 2) and return a :class:`DesignResult`.

    ``steps`` are :class:`DesignChain` parameters (``strategies``, ``solvers``, ``fusions``,
    ``perturbation``, ``chunk_size``).
    """
    return DesignChain(**steps).run(scenario, seed, progress=progress, checkpoint_dir=checkpoint_dir)
