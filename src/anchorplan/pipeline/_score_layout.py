"""Score one anchor layout for a scenario: the unit a placement search calls thousands of times.

:func:`score_layout` plans one task with the scenario's steps, runs it and scores it with the
same functions the design run uses, so its numbers equal the design's row for that layout,
device, repeats, fusion, solver and random stream.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from anchorplan._errors import InputError
from anchorplan.models._scenario import Scenario
from anchorplan.pipeline._score import combination_row, reported_thresholds, threshold_label
from anchorplan.pipeline._tasks import GroupTask, run_task


@dataclass(frozen=True)
class LayoutScore:
    """What one anchor layout achieves in a scenario.

    Attributes
    ----------
    thresholds : (n_thresholds,) array [m]
        Every reported threshold (the scenario's CDF and error thresholds).
    fraction, fraction_low, fraction_up : (n_thresholds,) array [-]
        F(ε) and its confidence limits at each threshold.
    mean_error, p95_error : float [m]
    errors : (n_tags,) array [m]
        Localization error per tag point (NaN: failed).
    estimated_positions : (n_tags, 3) array [m]
    warnings : tuple of str
    row : dict
        The row ``combinations.csv`` would hold for it.
    """

    thresholds: np.ndarray
    fraction: np.ndarray
    fraction_low: np.ndarray
    fraction_up: np.ndarray
    mean_error: float
    p95_error: float
    errors: np.ndarray
    estimated_positions: np.ndarray
    warnings: tuple[str, ...]
    row: dict[str, Any]

    def at(self, threshold: float) -> tuple[float, float, float]:
        """(F, F_low, F_up) at ``threshold`` [m], one of :attr:`thresholds`."""
        label = threshold_label(threshold)
        return self.row[f"F_{label}"], self.row[f"F_low_{label}"], self.row[f"F_up_{label}"]


def _pick(value: Any, options: tuple, field: str) -> Any:
    if value is None:
        return options[0]
    if value not in options:
        raise InputError(field, value, f"not one of the scenario's ({', '.join(map(str, options))})")
    return value


def score_layout(
    scenario: Scenario,
    anchor_positions: np.ndarray,
    *,
    device: str | None = None,
    n_repeats: int | None = None,
    fusion: str | None = None,
    solver: str | None = None,
    seed: int | None = None,
    stream: int = 0,
    chain: Any = None,
) -> LayoutScore:
    """Simulate and score one anchor layout over the scenario's tag points.

    Parameters
    ----------
    scenario : Scenario
    anchor_positions : (n_anchors, 3) array [m]
    device : str, optional
        Name of one of the scenario's devices (default: its first).
    n_repeats : int, optional
        One of ``simulation.repeats`` (default: the first).
    fusion, solver : str, optional
        One of the scenario's fusion rules / solvers (default: the first of each).
    seed : int, optional
        Run seed (default ``scenario.seed``; one of them is needed, so that the numbers
        can be reproduced).
    stream : int
        Random-stream index: the ranging-group index whose ranges it draws. With the index of
        a design run's group, the numbers equal that group's row.
    chain : DesignChain, optional
        Extra registered steps (solvers, fusions, perturbation); default the registered ones.

    Returns
    -------
    LayoutScore
    """
    from anchorplan.pipeline._design import DesignChain
    from anchorplan.pipeline._plan import evaluators_for
    from anchorplan.ranging import combination_key
    from anchorplan.pipeline._layouts import tag_positions
    from anchorplan.pipeline._tasks import planned_solves

    chain = chain if chain is not None else DesignChain()
    seed = seed if seed is not None else scenario.seed
    if seed is None:
        raise InputError("seed", None, "score_layout needs a seed (argument or scenario.seed)")
    anchors = np.asarray(anchor_positions, float)
    if anchors.ndim != 2 or anchors.shape[1] != 3 or len(anchors) < 1 or not np.isfinite(anchors).all():
        raise InputError("anchor_positions", None, f"must be a finite (n_anchors, 3) array, got shape {anchors.shape}")
    sim = scenario.simulation
    devices = {d.name: d for d in scenario.devices}
    chosen_device = devices[_pick(device, tuple(devices), "device")]
    repeats = _pick(n_repeats, sim.repeats, "n_repeats")
    fusion = _pick(fusion, sim.fusion, "fusion")
    solver = _pick(solver, sim.solvers, "solver")
    steps = chain.resolve_steps(scenario)
    tags = tag_positions(scenario)
    evaluators = evaluators_for(scenario, (fusion,), (solver,), steps.solvers, steps.fusions)
    task = GroupTask(
        index=0, group=stream, anchor_positions=anchors, tag_positions=tags, device=chosen_device,
        n_repeats=repeats, key=combination_key(int(seed), stream), evaluators=evaluators, perturb=steps.perturb,
        bias_mode=sim.bias_mode, chunk_size=chain.chunk_size or sim.chunk_size,
        n_solves=planned_solves(len(tags), repeats, (fusion,), 1), motion=scenario.motion,
    )
    outcome = run_task(task)
    parameters = {"n_anchors": len(anchors), "device": chosen_device.name, "repeats": repeats,
                  "fusion": fusion, "solver": solver}
    row, errors, notes = combination_row(scenario, parameters, tags, anchors, chosen_device, outcome, (fusion, solver))
    thresholds = reported_thresholds(scenario.target)
    pick = lambda prefix: np.array([row[f"{prefix}_{threshold_label(t)}"] for t in thresholds])  # noqa: E731
    return LayoutScore(
        thresholds=np.asarray(thresholds), fraction=pick("F"), fraction_low=pick("F_low"), fraction_up=pick("F_up"),
        mean_error=row["mean_error"], p95_error=row["p95_error"], errors=errors,
        estimated_positions=outcome.positions[(fusion, solver)], warnings=tuple(notes), row=row,
    )
