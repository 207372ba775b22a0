"""CLI commands ``calibrate`` and ``validate``: measured data against the model.

Both write into a staging folder beside the destination and move the files into place only
when everything succeeded, so a bad input leaves nothing behind; a killed run's staging folder
is deleted by the next run (:mod:`anchorplan.frontends.results`).
"""

from __future__ import annotations

import os
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator, Optional

import typer
import yaml
from rich.markup import escape
from rich.table import Table

from anchorplan._errors import InputError
from anchorplan.frontends._app import app, console, reports_input_errors


#: Parameter names of the calibration functions → the ``calibrate`` options that set them.
CALIBRATE_OPTIONS = {
    "bin_edges": "--bins", "confidence": "--confidence", "outlier_threshold": "--outlier-threshold",
    "max_samples": "--max-samples", "repeats_per_point": "--repeats-per-point", "seed": "--seed",
    "n_subsets": "--subsets", "tolerance": "--tolerance", "bias_tolerance": "--bias-tolerance",
}


@contextmanager
def _named_as_options(options: dict[str, str]) -> Iterator[None]:
    """Errors about a function parameter name the command-line option the user typed instead."""
    try:
        yield
    except InputError as exc:
        if exc.field in options and not exc.source:
            raise InputError(options[exc.field], exc.value, exc.reason) from None
        raise


def _parse_bins(text: str | None) -> tuple[float, ...] | None:
    if text is None:
        return None
    try:
        return tuple(float(part) for part in text.split(",") if part.strip())
    except ValueError:
        raise InputError("--bins", text, "must be comma-separated distances in metres, e.g. 0,5,10,15") from None


def _fmt(value: float | None, scale: float = 1.0, digits: int = 3) -> str:
    if value is None or value != value:
        return "–"
    return f"{value * scale:.{digits}f}"


def _move_into_place(staging: Path, targets: dict[str, Path]) -> None:
    for name, target in targets.items():
        target.parent.mkdir(parents=True, exist_ok=True)
        os.replace(staging / name, target)


def _place_folder(staging: Path, folder: Path, names: set[str]) -> None:
    """Put the staged files ``names`` into ``folder``.

    Where that loses nothing — ``folder`` absent, or holding only files of these names (an
    earlier run's) — the staged folder is swapped in whole, so ``folder`` is at every instant
    the complete old or the complete new one. A folder with other files in it (or the
    working directory) gets the files moved in one by one, each replaced atomically.
    """
    from anchorplan.frontends.results import swap_in

    where = folder.resolve()
    here = Path.cwd().resolve()
    if where.is_dir():
        own = all(entry.name in names and entry.is_file() and not entry.is_symlink() for entry in where.iterdir())
        whole = own and where != here and where not in here.parents
    else:
        whole = not os.path.lexists(where)
    if whole:
        swap_in(staging, folder)
    else:
        folder.mkdir(parents=True, exist_ok=True)
        _move_into_place(staging, {name: folder / name for name in names})


def _calibration_targets(out: Path, figures: bool, ranges: Path) -> dict[str, Path]:
    """Staged name → destination of every file ``calibrate`` writes; none may be its input."""
    from anchorplan.frontends._guard import refuse_overwriting_inputs

    stem = out.with_suffix("")
    targets = {
        "device.yaml": out,
        "sample-size.csv": stem.with_name(stem.name + "-sample-size.csv"),
    }
    if figures:
        targets["fit.png"] = stem.with_name(stem.name + ".png")
        targets["sample-size.png"] = stem.with_name(stem.name + "-sample-size.png")
    refuse_overwriting_inputs([ranges], files={f"--out ({name})": path for name, path in targets.items()})
    return targets


def _print_calibration(result, study) -> None:
    for condition, fit in result.fits.items():
        level = f"{fit.confidence:.0%}"
        console.rule(f"[bold]{escape(result.device_name(condition))}[/]: {fit.n_ranges} ranges at {fit.n_points} points, "
                     f"{fit.distance_span[0]:.1f}–{fit.distance_span[1]:.1f} m")
        table = Table("parameter", "value", f"{level} interval", box=None)
        for label, estimate, scale, unit in (
            ("bias offset", fit.bias_offset, 100, "cm"),
            ("bias scale", fit.bias_scale, 100, "cm/m"),
            ("accuracy A", fit.accuracy, 100, "cm"),
        ):
            table.add_row(f"{label} [{unit}]", _fmt(estimate.value, scale, 2),
                          f"{_fmt(estimate.low, scale, 2)} … {_fmt(estimate.high, scale, 2)}")
        for i, b in enumerate(fit.sigma_bins):
            note = f"  (no repeats: from bin {b.filled_from_bin})" if b.filled_from_bin is not None else f"  ({b.n_ranges} ranges)"
            table.add_row(f"σ {b.low:g}–{b.high:g} m [cm]", _fmt(b.sigma.value, 100, 2),
                          f"{_fmt(b.sigma.low, 100, 2)} … {_fmt(b.sigma.high, 100, 2)}{note}")
        console.print(table)
        console.print(f"outliers: {fit.outliers.n_dropped} of {fit.outliers.keep.size} ranges dropped — {escape(fit.outliers.reason)}")
        console.print(escape(fit.accuracy_fit.sentence()) + " — the device file holds accuracy_samples for 'empirical'")
    if study is None:
        return
    console.rule("[bold]how few measurements are enough[/]")
    table = Table("cond.", "N", "points", "offset", "scale", "A", "σ pool", "σ bins", "σ pool", "A", "bias", box=None)
    table.add_row("", "", "", "[cm]", "[cm/m]", "[cm]", "[cm]", "ok", "ok", "ok", "ok")
    for row in study.rows:
        table.add_row(
            escape(row.condition), str(row.n_ranges), str(row.n_points),
            *(_fmt(row.spreads[name].median, 100.0, 2) for name in ("bias_offset", "bias_scale", "accuracy", "sigma")),
            *(f"{100 * row.within[c]:.0f}%" for c in ("sigma", "sigma_pooled", "accuracy", "bias")),
        )
    console.print(table)
    console.print("[dim]medians over the subsets (5–95 % spreads in the CSV); 'ok': share of subsets within "
                  "tolerance of the full-data fit[/]")
    for line in study.conclusions():
        console.print(f"• {escape(line)}")


@app.command()
@reports_input_errors
def calibrate(
    ranges: list[Path] = typer.Argument(
        ..., help="CSV: true_distance, range [m], optional anchor, condition. With --dynamic: dynamic experiment YAML files."
    ),
    out: Path = typer.Option(..., "--out", "-o", help="Device YAML to write (PNG and CSV reports go beside it)."),
    name: Optional[str] = typer.Option(None, "--name", help="Device name (default: the output file's stem)."),
    bins: Optional[str] = typer.Option(None, "--bins", help="σ bin edges [m], e.g. 0,5,10,15,20,25 (default: 5-m bins)."),
    max_samples: Optional[int] = typer.Option(None, "--max-samples", help="Fit only a random subset of N ranges per condition; the sample-size table stops at N."),
    seed: int = typer.Option(0, "--seed", help="Seed of the random subsets."),
    subsets: int = typer.Option(50, "--subsets", help="Random subsets per size in the sample-size study."),
    repeats_per_point: int = typer.Option(10, "--repeats-per-point", help="Consecutive ranges taken at each point of a subset."),
    outlier_threshold: float = typer.Option(5.0, "--outlier-threshold", help="Drop ranges this many robust σ from their point's median."),
    tolerance: float = typer.Option(0.2, "--tolerance", help="Relative tolerance of σ and A in the sample-size study."),
    bias_tolerance: float = typer.Option(0.02, "--bias-tolerance", help="Tolerance of the bias line in the sample-size study [m]."),
    confidence: float = typer.Option(0.95, "--confidence", help="Confidence level of every interval."),
    figures: bool = typer.Option(True, "--figures/--no-figures", help="Write PNG figures."),
    drop_invalid: bool = typer.Option(
        False, "--drop-invalid",
        help="Drop invalid ranges (empty, NaN, ≤ 0, > 1000 m or > 2·true distance + 10 m) and report them per anchor, "
        "instead of stopping at the first.",
    ),
    dynamic: bool = typer.Option(
        False, "--dynamic",
        help="Fit motion terms (latency, σ in motion, outliers, correlation time) to dynamic experiments with ground truth; "
        "the static terms come from each experiment's device.",
    ),
    replicates: int = typer.Option(200, "--replicates", help="--dynamic: block-bootstrap replicates of the intervals."),
    tails: str = typer.Option("both", "--tails", help="--dynamic: outlier tails of the mixture: both, positive, negative or none."),
    min_speed: float = typer.Option(0.2, "--min-speed", help="--dynamic: ranges of a slower tag are left out [m/s]."),
    block_length: Optional[float] = typer.Option(None, "--block-length", help="--dynamic: bootstrap block [s] (default: 10 correlation times, ≥ 2 s)."),
    weibull_outliers: bool = typer.Option(
        False, "--weibull-outliers",
        help="--dynamic: fit each outlier tail's Weibull shape k (the device's outlier_shape) instead of exponential tails (k = 1).",
    ),
    incomplete_outliers: bool = typer.Option(
        False, "--incomplete-outliers",
        help="--dynamic: fit the outlier rate separately in epochs lacking a range (the device's outlier_probability_incomplete).",
    ),
) -> None:
    """Fit a device model (bias, accuracy A, σ per bin, with intervals) to measured ranges.

    With --dynamic: fit the motion terms of the experiments' device to moving-tag runs.
    """
    if dynamic:
        from anchorplan.frontends._cli_dynamic_fit import calibrate_dynamic

        return calibrate_dynamic(
            ranges, out, name=name, seed=seed, confidence=confidence, drop_invalid=drop_invalid,
            replicates=replicates, tails=tails, min_speed=min_speed, block_length=block_length, figures=figures,
            outlier_shape=weibull_outliers, outlier_incomplete=incomplete_outliers,
        )
    if len(ranges) != 1:
        raise InputError("ranges", len(ranges), "give exactly one ranges CSV (several files only with --dynamic)")
    ranges = ranges[0]
    from anchorplan.calibration import calibrate_device, read_range_measurements, sample_size_study
    from anchorplan.calibration._parameters import check_fit_parameters, check_study_parameters

    # Every option is checked before the file is read: a typo must not cost a 150 000-row fit.
    with _named_as_options(CALIBRATE_OPTIONS):
        edges = _parse_bins(bins)
        check_fit_parameters(
            bin_edges=edges, confidence=confidence, outlier_threshold=outlier_threshold,
            max_samples=max_samples, repeats_per_point=repeats_per_point, seed=seed,
        )
        check_study_parameters(
            largest=max_samples, n_subsets=subsets, repeats_per_point=repeats_per_point, tolerance=tolerance,
            bias_tolerance=bias_tolerance, seed=seed,
        )
    _calibration_targets(out, figures, ranges)
    data = read_range_measurements(ranges, drop_invalid=drop_invalid)
    if data.dropped is not None:
        console.print(data.dropped.summary_line(), markup=False, highlight=False)
    device_name = name or out.stem
    common = dict(name=device_name, bin_edges=edges, confidence=confidence, outlier_threshold=outlier_threshold)
    with console.status(f"fitting {len(data.true_distance):,} ranges"), _named_as_options(CALIBRATE_OPTIONS):
        reference = calibrate_device(data, **common)
        result = (
            calibrate_device(data, **common, max_samples=max_samples, repeats_per_point=repeats_per_point, seed=seed)
            if max_samples is not None else reference
        )
    with console.status(f"refitting {subsets} random subsets per sample size (how few ranges are enough)"):
        study = sample_size_study(
            reference, largest=max_samples, n_subsets=subsets, repeats_per_point=repeats_per_point,
            tolerance=tolerance, bias_tolerance=bias_tolerance, seed=seed,
        )
    file_data = result.device_file_data()
    conclusions = study.conclusions()
    for condition in result.fits:
        entry = file_data["conditions"][condition] if result.has_conditions else file_data
        prefix = f"{condition}: "
        entry["calibration"]["sample_size"] = [
            line.removeprefix(prefix) for line in conclusions if not result.has_conditions or line.startswith(prefix)
        ]
    targets = _calibration_targets(out, figures, ranges)
    out.parent.mkdir(parents=True, exist_ok=True)
    from anchorplan.frontends.results import repair_folder, staging_folder

    repair_folder(out)  # only deletes staging folders that killed runs left beside it
    with staging_folder(out) as staging:
        (staging / "device.yaml").write_text(
            "# Written by `anchorplan calibrate`; use it as a device file in scenarios and experiments.\n"
            + yaml.safe_dump(file_data, sort_keys=False, allow_unicode=True),
            encoding="utf-8",
        )
        import pandas as pd

        pd.DataFrame(study.as_records()).to_csv(staging / "sample-size.csv", index=False, float_format="%.6g")
        if figures:
            from anchorplan.frontends._measure_figures import calibration_figure, sample_size_figure

            calibration_figure(result, staging / "fit.png")
            sample_size_figure(study, staging / "sample-size.png")
        _print_calibration(result, study)
        _move_into_place(staging, targets)
    console.print(f"[green]wrote[/] {escape(', '.join(str(p) for p in targets.values()))}")


def _print_verdicts(result) -> None:
    experiment = result.experiment
    k = experiment.comparison.coverage_factor
    console.rule(f"[bold]{escape(experiment.name)}[/] ({experiment.kind}{', planar' if experiment.planar else ''}, "
                 f"device {escape(experiment.device.name)}, solver {escape(experiment.solver)})")
    for note in result.notes:
        console.print(f"[yellow]note:[/] {escape(note)}")
    table = Table("", "name", f"measured [m] (± k={k:g})", f"simulated [m] (± k={k:g})", "E_n", "verdict", box=None)
    for v in result.verdicts():
        measured = "–" if _fmt(v.measured) == "–" else f"{v.measured:.3f} ± {_fmt(v.measured_uncertainty)}"
        simulated = "–" if _fmt(v.simulated) == "–" else f"{v.simulated:.3f} ± {_fmt(v.simulated_uncertainty)}"
        if v.compatible is None:
            verdict = "prediction" if result.is_prediction and v.kind != "overall" else ""
        else:
            verdict = "[green]compatible[/]" if v.compatible else "[red]incompatible[/]"
        table.add_row(escape(v.kind), escape(v.name), measured, simulated, _fmt(v.normalized_error, digits=2), verdict)
    console.print(table)
    if result.dynamic is not None:
        console.print("[dim]paths: cross-track offset of the line fit at mid-path ± its band; E_n: the largest along the path[/]")
    summary = result.summary()
    for key in ("static", "dynamic"):
        if key in summary and not result.is_prediction:
            part = summary[key]
            for label in ("compatible_points", "compatible_paths", "compatible_waypoints"):
                if label in part and part[label]["compared"]:
                    console.print(f"{label.replace('_', ' ')}: {part[label]['compatible']} of {part[label]['compared']}")


@app.command()
@reports_input_errors
def validate(
    experiment: str = typer.Argument(..., help="Experiment YAML file, or a bundled experiment name (e.g. paper-static-validation)."),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="Results folder (default: anchorplan-results/<experiment name>/)."),
    figures: bool = typer.Option(True, "--figures/--no-figures", help="Write PNG figures."),
    drop_invalid: bool = typer.Option(
        False, "--drop-invalid",
        help="Drop invalid measured ranges (empty, NaN, ≤ 0, > 1000 m) and report them per anchor in the notes and "
        "validation.json, instead of stopping at the first.",
    ),
    report: bool = typer.Option(True, "--report/--no-report", help="Write report.html (interactive, self-contained)."),
) -> None:
    """Compare a measured experiment with the simulator's prediction of it (paper Sec. IV)."""
    from anchorplan.validation import load_experiment, validate as run_validation, write_validation_files

    from anchorplan.frontends._guard import referenced_files, refuse_overwriting_inputs

    loaded = load_experiment(experiment)
    source = Path(experiment)
    inputs = referenced_files(source) if source.is_file() else []
    folder = out or Path("anchorplan-results") / loaded.name
    with console.status(f"solving the measured ranges and simulating '{escape(loaded.name)}'"):
        try:
            result = run_validation(loaded, drop_invalid=drop_invalid)
        except InputError as exc:  # size limits and solver names: say which file they are about
            if exc.source or not source.is_file():
                raise
            raise InputError(exc.field, exc.value, exc.reason, str(source)) from None
    from anchorplan.frontends.results import repair_folder, staging_folder

    repair_folder(folder)
    with staging_folder(folder) as staging:
        written = write_validation_files(result, staging)
        if figures:
            from anchorplan.frontends._measure_figures import validation_figures

            written += validation_figures(result, staging)
        if report:
            from anchorplan.frontends.report_validation import write_validation_report

            written.append(write_validation_report(staging))
        targets = {p.name: folder / p.name for p in written}
        refuse_overwriting_inputs(inputs, files={f"--out ({name})": path for name, path in targets.items()})
        _place_folder(staging, folder, set(targets))
    _print_verdicts(result)
    console.print(f"[green]wrote[/] {len(written)} files to {escape(str(folder))}/")
