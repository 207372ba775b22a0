"""``validate``: measured experiment against the simulator's prediction of it."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from anchorplan._errors import InputError
from anchorplan.calibration._invalid import DroppedRanges
from anchorplan.positioning import resolve_solver
from anchorplan.validation._dynamic import DynamicValidation, validate_dynamic
from anchorplan.validation._experiment import Experiment
from anchorplan.validation._loading import load_experiment
from anchorplan.validation._solve import SolverSetup
from anchorplan.validation._static import StaticValidation, validate_static


@dataclass(frozen=True)
class Verdict:
    """One line of the verdict table.

    Attributes
    ----------
    kind : str
        ``"point"``, ``"waypoint"``, ``"path"`` or ``"overall"``.
    name : str
    measured, measured_uncertainty : float or None
        Mean error [m] and its expanded uncertainty [m] (paths: cross-track offset of the fit
        at mid-path [m] and its band half-width).
    simulated, simulated_uncertainty : float or None
        Same for the simulated side.
    normalized_error : float or None
        E_n [-] (paths: the largest along the path).
    compatible : bool or None
    """

    kind: str
    name: str
    measured: float | None
    measured_uncertainty: float | None
    simulated: float | None
    simulated_uncertainty: float | None
    normalized_error: float | None
    compatible: bool | None


@dataclass(frozen=True)
class ValidationResult:
    """Outcome of :func:`validate`.

    Attributes
    ----------
    experiment : Experiment
    static : StaticValidation or None
    dynamic : DynamicValidation or None
    notes : list of str
        What the reader must know (prediction only, dropped epochs or ranges, planar solve).
    """

    experiment: Experiment
    static: StaticValidation | None
    dynamic: DynamicValidation | None
    notes: list[str] = field(default_factory=list)

    @property
    def dropped(self) -> DroppedRanges | None:
        """Invalid measured ranges left out (``drop_invalid``); None when not asked for."""
        part = self.static or self.dynamic
        return None if part is None else part.dropped

    @property
    def is_prediction(self) -> bool:
        """True when there were no measurements (simulated side only)."""
        return self.experiment.is_prediction

    def verdicts(self) -> list[Verdict]:
        """Every comparison, one line each."""
        lines = []
        points = self.static.points if self.static else ()
        stops = self.dynamic.waypoints if self.dynamic else ()
        for kind, items in (("point", points), ("waypoint", stops)):
            for p in items:
                m = p.measured
                lines.append(Verdict(
                    kind, p.name, None if m is None else m.mean, None if m is None else m.uncertainty,
                    p.simulated.mean, p.simulated.uncertainty, p.normalized_error, p.compatible,
                ))
        for path in self.dynamic.paths if self.dynamic else ():
            def mid(fit):
                if fit is None:
                    return None, None
                s = 0.5 * (fit.s_min + fit.s_max)
                return float(fit.predict(s)), float(fit.band(s))

            (mv, mu), (sv, su) = mid(path.measured), mid(path.simulated)
            lines.append(Verdict("path", path.name, mv, mu, sv, su, path.max_normalized_error, path.compatible))
        overall = self.static or self.dynamic
        if overall is not None:
            m, s = overall.measured, overall.simulated
            lines.append(Verdict("overall", "all localizations", None if m is None else m.mean,
                                 None if m is None else m.uncertainty, s.mean, s.uncertainty, None, None))
        return lines

    def summary(self) -> dict[str, Any]:
        """Everything of ``validation.json`` (plain types)."""
        experiment = self.experiment
        device = experiment.device
        out: dict[str, Any] = {
            "experiment": experiment.name,
            "description": experiment.description,
            "kind": experiment.kind,
            "prediction_only": self.is_prediction,
            "planar": experiment.planar,
            "tag_height": experiment.tag_height,
            "solver": experiment.solver,
            "device": {
                "name": device.name, "accuracy": device.accuracy, "sigma_bin_edges": list(device.sigma_bin_edges),
                "sigma": list(device.sigma), "bias_offset": device.bias_offset, "bias_scale": device.bias_scale,
            },
            "anchors": {name: list(p) for name, p in experiment.anchors.items()},
            "coverage_factor": experiment.comparison.coverage_factor,
            # a single simulated run leaves the key out: summaries of earlier versions stay byte-identical
            "simulation": experiment.simulation.model_dump(exclude={"run_realisations"} if experiment.simulation.run_realisations == 1 else None),
            "notes": list(self.notes),
        }
        if self.dropped is not None:
            out["invalid_ranges"] = self.dropped.as_dict()
        if self.static is not None:
            out["static"] = {
                "points": [p.as_dict() for p in self.static.points],
                "measured": None if self.static.measured is None else self.static.measured.as_dict(),
                "simulated": self.static.simulated.as_dict(),
                "compatible_points": _count(p.compatible for p in self.static.points),
            }
        if self.dynamic is not None:
            d = self.dynamic
            out["dynamic"] = {
                "n_epochs": int(len(d.epochs)),
                "n_localizations": d.n_localizations,
                "n_epochs_outside_trajectory": d.n_outside,
                "paths": [p.as_dict() for p in d.paths],
                "waypoints": [p.as_dict() for p in d.waypoints],
                "measured": None if d.measured is None else d.measured.as_dict(),
                "simulated": d.simulated.as_dict(),
                "measured_summary": d.measured_summary,
                "simulated_summary": d.simulated_summary,
                "compatible_paths": _count(p.compatible for p in d.paths),
                "compatible_waypoints": _count(p.compatible for p in d.waypoints),
            }
            if d.simulated_runs is not None:
                out["dynamic"]["simulated_runs"] = d.simulated_runs
        out["verdicts"] = [v.__dict__ for v in self.verdicts()]
        return out


def _count(flags) -> dict[str, int]:
    values = [f for f in flags if f is not None]
    return {"compatible": int(sum(values)), "compared": len(values)}


def _planar_refinement(setup: SolverSetup) -> str:
    """How the planar refinement is named in the notes."""
    objective = setup.planar_objective
    if objective.reject:
        return f"planar least squares after residual rejection (Huber scoring, f_scale {objective.f_scale:g} m)"
    if objective.loss != "linear":
        return f"planar least squares under its {objective.loss} loss (f_scale {objective.f_scale:g} m)"
    return "planar least squares"


def solver_setup(experiment: Experiment) -> SolverSetup:
    """The solve shared by the measured and the simulated side."""
    return SolverSetup(
        anchors=np.array(list(experiment.anchors.values()), float),
        solver=experiment.solver,
        start=experiment.start,
        options=dict(experiment.solver_options),
        bounds=None if experiment.domain is None else experiment.domain.environment.bounds,
        tag_height=experiment.tag_height,
    )


def validate(experiment: Experiment | str | Path, *, drop_invalid: bool = False) -> ValidationResult:
    """Compare an experiment's measured localizations with the simulated ones.

    Parameters
    ----------
    experiment : Experiment, str or Path
        A loaded experiment, an experiment file, or a bundled name.
    drop_invalid : bool
        Leave invalid measured ranges out (not a number, ≤ 0, beyond the plausible span; see
        ``calibration._invalid``), counted per anchor and reason in the notes and in
        ``summary()["invalid_ranges"]``, instead of stopping at the first.

    Returns
    -------
    ValidationResult
        Without measurements, only the simulated side (a prediction).
    """
    if not isinstance(experiment, Experiment):
        experiment = load_experiment(experiment)
    try:
        resolve_solver(experiment.solver)
    except InputError as exc:
        raise InputError("solver", experiment.solver, exc.reason) from None
    setup = solver_setup(experiment)
    notes = []
    if experiment.is_prediction:
        notes.append("prediction only: no measurements were given, so only the simulated side is shown")
    if experiment.planar:
        notes.append(
            f"planar: the tag height is fixed at {experiment.tag_height} m; positions are solved over x, y "
            f"(start from {experiment.solver}, then {_planar_refinement(setup)}) and errors are horizontal"
        )
    static = validate_static(experiment, setup, drop_invalid=drop_invalid) if experiment.static is not None else None
    dynamic = validate_dynamic(experiment, setup, drop_invalid=drop_invalid) if experiment.dynamic is not None else None
    dropped = (static or dynamic).dropped
    if dropped is not None:
        notes.append(dropped.summary_line())
    if dynamic is not None and dynamic.n_outside:
        notes.append(f"{dynamic.n_outside} epochs fall outside the trajectory's time span and were dropped")
    for label, stats in (("measured", (static or dynamic).measured), ("simulated", (static or dynamic).simulated)):
        if stats is not None and stats.n_failed:
            notes.append(
                f"{stats.n_failed} {label} localizations had fewer than {setup.min_anchors} anchors and were not solved"
            )
    return ValidationResult(experiment, static, dynamic, notes)
