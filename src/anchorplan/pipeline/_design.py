"""One pipeline: the design run of the paper's Fig. 2, with every step replaceable.

Like pvlib's ModelChain, :class:`DesignChain` holds the steps — arrangement strategies,
perturbation, fusion rules, solvers, confidence limits — each a registered name or a callable,
and :meth:`DesignChain.run` plans the work (:mod:`._plan`: plain, picklable tasks), hands the
tasks to an executor (:mod:`._execute`; checkpointing wraps any executor), scores each outcome
(:mod:`._score`) and selects (eq. 3–4, :mod:`._select`).
:func:`design` is the one-call form.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from anchorplan._errors import InputError
from anchorplan._plugins import resolve_step
from anchorplan.models._scenario import Scenario
from anchorplan.pipeline._assemble import assemble_result
from anchorplan.pipeline._checkpoint import Checkpoint
from anchorplan.pipeline._execute import CheckpointedExecutor, Executor, make_executor
from anchorplan.pipeline._fusion import FUSIONS
from anchorplan.pipeline._plan import DesignPlan, ResolvedSteps, plan_design
from anchorplan.pipeline._result import DesignResult
from anchorplan.pipeline._score import COPLANAR_TOLERANCE
from anchorplan.pipeline._strategies import ARRANGEMENT_STRATEGIES
from anchorplan.positioning import SOLVERS, locate
from anchorplan.ranging import perturb_ranges

__all__ = ["COPLANAR_TOLERANCE", "PERTURBATIONS", "DesignChain", "design"]

PERTURBATIONS: dict[str, Callable[..., np.ndarray]] = {"uniform-gaussian": perturb_ranges}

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
    executor : str or Executor, optional
        Runs the planned tasks: ``"serial"`` (default, this process), ``"processes"`` (a local
        pool) or ``"dask"`` (a ``dask.distributed`` cluster), or any object with
        ``run(tasks, on_progress, on_done) -> outcomes in plan order``. The numbers do not
        depend on it (nor on ``workers``).
    workers : int, optional
        Worker processes of ``"processes"`` or of dask's embedded ``LocalCluster`` (default:
        one per core).
    scheduler : str, optional
        Address of a running Dask scheduler (``"tcp://host:8786"``), with ``executor="dask"``;
        without it an embedded ``LocalCluster`` runs the tasks.
    """

    strategies: Mapping[str, Callable[..., np.ndarray]] = field(default_factory=dict)
    solvers: Mapping[str, Callable[..., Any]] = field(default_factory=dict)
    fusions: Mapping[str, Callable[..., Any]] = field(default_factory=dict)
    perturbation: str | Callable[..., np.ndarray] = "uniform-gaussian"
    chunk_size: int | None = None
    executor: str | Executor | None = None
    workers: int | None = None
    scheduler: str | None = None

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

    def resolve_steps(self, scenario: Scenario) -> ResolvedSteps:
        """The scenario's steps resolved to callables; unknown names and options refused."""
        strategies, solvers, fusions = self._registries()
        sim = scenario.simulation
        perturb = resolve_step(self.perturbation, PERTURBATIONS, "perturbation")
        solver_steps = {name: resolve_step(name, solvers, "simulation.solvers") for name in sim.solvers}
        _check_solver_options(solver_steps, sim.solver_options)
        fusion_steps = {name: resolve_step(name, fusions, "simulation.fusion") for name in sim.fusion}
        return ResolvedSteps(strategies, solver_steps, fusion_steps, perturb)

    def plan(self, scenario: Scenario, seed: int | None = None,
             search_progress: Callable[[int, int], None] | None = None) -> DesignPlan:
        """Resolve the steps and plan the run: layouts, groups, combinations and tasks.

        Everything that can refuse an input does so here, before anything is simulated.
        ``seed`` overrides ``scenario.seed``; with neither, fresh entropy (kept in the plan).
        ``search_progress(done, total)`` follows the placement searches of searched arrangements.
        """
        entropy = seed if seed is not None else scenario.seed
        if entropy is None:
            entropy = int(np.random.SeedSequence().entropy)  # type: ignore[arg-type]
        steps = self.resolve_steps(scenario)
        return plan_design(scenario, int(entropy), steps, self.chunk_size or scenario.simulation.chunk_size,
                           search_progress)

    def run(
        self,
        scenario: Scenario,
        seed: int | None = None,
        *,
        progress: ProgressCallback | None = None,
        checkpoint_dir: str | Path | None = None,
        search_progress: ProgressCallback | None = None,
    ) -> DesignResult:
        """Plan, execute every task, score each outcome and select the optimum (eq. 3–4).

        Parameters
        ----------
        scenario : Scenario
        seed : int, optional
            Overrides ``scenario.seed``; with neither, fresh entropy (reported in the result).
        progress : callable, optional
            ``progress(solves_done, solves_total)`` after each chunk.
        checkpoint_dir : path, optional
            Folder where each finished task is saved; a rerun of the same scenario and seed
            loads them instead of recomputing, so an interrupted run loses nothing it had
            finished.
        search_progress : callable, optional
            ``search_progress(searches_done, searches_total)`` while placements are searched.
        """
        if self.executor is None or isinstance(self.executor, str):
            # built first: a bad name or a missing extra is refused before anything is planned
            executor = make_executor(self.executor or "serial", self.workers, self.scheduler)
        elif self.workers is not None or self.scheduler is not None:
            raise InputError("workers" if self.workers is not None else "scheduler", self.workers or self.scheduler,
                             "set on the executor object itself (given only with an executor name)")
        else:
            executor = self.executor
        plan = self.plan(scenario, seed, search_progress)
        total, done = plan.total_solves, 0

        def advance(n: int) -> None:
            nonlocal done
            done += n
            if progress is not None:
                progress(done, total)

        store = Checkpoint(checkpoint_dir, self.fingerprint(scenario, plan.seed)) if checkpoint_dir else None
        if store is not None:
            executor = CheckpointedExecutor(executor, store)
        outcomes = executor.run(plan.tasks, advance)
        result = assemble_result(plan, outcomes)
        if store is not None and store.recovered:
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


def design(
    scenario: Scenario,
    seed: int | None = None,
    *,
    progress: ProgressCallback | None = None,
    checkpoint_dir: str | Path | None = None,
    search_progress: ProgressCallback | None = None,
    **steps: Any,
) -> DesignResult:
    """Run the design tool on ``scenario`` (paper Fig. 2) and return a :class:`DesignResult`.

    ``steps`` are :class:`DesignChain` parameters (``strategies``, ``solvers``, ``fusions``,
    ``perturbation``, ``chunk_size``, ``executor``, ``workers``, ``scheduler``), e.g.
    ``design(scenario, executor="processes", workers=2)`` or
    ``design(scenario, executor="dask", scheduler="tcp://host:8786")``.
    """
    return DesignChain(**steps).run(scenario, seed, progress=progress, checkpoint_dir=checkpoint_dir,
                                    search_progress=search_progress)
