"""CLI commands ``design``, ``example``, ``devices`` and ``strategies``: they call the pipeline, nothing more."""

from __future__ import annotations

import contextlib
import os
import time
from pathlib import Path
from typing import Optional

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.markup import escape
from rich.table import Column, Table

from anchorplan._errors import RunError
from anchorplan.frontends._app import app, console, report_interruption, reports_input_errors
from anchorplan.frontends._imports import load_numba_registries, long_lived_imports
from anchorplan.frontends._warm_writer import DESIGN_WRITER_MODULES, prepare, warm_writer

DEFAULT_EXAMPLE = "paper-case-study"


def _si(value: float, unit: str) -> str:
    """A value in its unit or milli-unit, whichever reads better (0.204 J → 204 mJ)."""
    return f"{value:.3g} {unit}" if value >= 1 or value == 0 else f"{1e3 * value:.3g} m{unit}"


def _print_warning_counts(result) -> None:
    """One line per kind of warning, counting the combinations it concerns."""
    from anchorplan.pipeline._design import COPLANAR_TOLERANCE

    table = result.combinations
    kinds = [
        ("anchors in one plane (mirror solutions)", table["anchor_planarity"] < COPLANAR_TOLERANCE),
        ("tag points outside the anchors' convex hull", table["tags_outside_hull"] > 0),
        ("ranges beyond the device's σ table", table["ranges_beyond_sigma_table"] > 0),
        ("solves not converged", table["n_nonconverged"] > 0),
    ]
    for note in result.warnings:
        if note.startswith("checkpoint file"):
            console.print(f"[yellow]warning[/]: {escape(note)}")
    for label, flagged in kinds:
        if flagged.any():
            console.print(f"[yellow]warning[/]: {label}: {int(flagged.sum())} of {len(table)} combinations")
    if result.warnings:
        console.print("[dim]details per combination: combinations.csv, column 'warnings'[/]")


def _print_placement_search(result) -> None:
    """One line on how well the analytic screen ranked the placements it sent to Monte-Carlo."""
    if result.placement_search is None:
        return
    agreement = result.screen_agreement()
    rho = agreement.get("spearman_mean_error")
    rank = f"; Spearman ρ of screened against simulated mean error {rho:.2f}" if rho is not None else ""
    console.print(f"placement search: {agreement['n_finalists']} finalists confirmed by Monte-Carlo{rank} "
                  f"(placement_search.csv, placement_screen.png)")


def _print_recommendation(result) -> None:
    scenario = result.scenario
    for i in range(len(result.selections)):
        best = result.recommendation(i)
        status = "[green]target met[/]" if best.target_met else "[yellow]target NOT met[/]"
        console.rule(f"[bold]{escape(scenario.name)}[/]: recommendation for ε_th = {best.threshold:g} m ({status})")
        console.print(
            f"[bold]{best.n_anchors} anchors[/], arrangement [bold]{escape(best.arrangement)}[/], device "
            f"[bold]{escape(best.device)}[/], {best.n_repeats} repeats ({escape(best.fusion)}), solver {escape(best.solver)}"
        )
        console.print(
            f"F({best.threshold:g} m) = [bold]{100 * best.fraction:.1f} %[/] "
            f"({100 * best.fraction_low:.1f} %, {100 * best.fraction_up:.1f} %) at "
            f"{100 * scenario.target.confidence:g} % confidence; required {100 * scenario.target.coverage:g} %"
        )
        console.print(
            f"mean error {best.mean_error:.3f} m, 95th percentile {best.p95_error:.3f} m; "
            f"energy {_si(best.energy, 'J')}, time {_si(best.time, 's')} per localization"
        )
        console.print(f"[dim]why: {escape(best.reason)}[/]")
        table = Table("anchor", "x [m]", "y [m]", "z [m]", box=None)
        for k, p in enumerate(best.anchor_positions):
            table.add_row(f"A{k + 1}", f"{p[0]:.3f}", f"{p[1]:.3f}", f"{p[2]:.3f}")
        console.print(table)


@app.command()
@reports_input_errors
def design(
    scenario: Optional[str] = typer.Argument(None, help=f"Scenario YAML file or bundled example name (default: {DEFAULT_EXAMPLE})."),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="Results folder (default: anchorplan-results/<scenario name>/)."),
    seed: Optional[int] = typer.Option(None, "--seed", help="Random seed (overrides the scenario's)."),
    solver: Optional[list[str]] = typer.Option(None, "--solver", help="Solver(s) to use instead of the scenario's."),
    figures: bool = typer.Option(True, "--figures/--no-figures", help="Write PNG figures."),
    report: bool = typer.Option(True, "--report/--no-report", help="Write report.html (interactive, self-contained)."),
    resume: bool = typer.Option(True, "--resume/--no-resume", help="Keep finished work in <out>.partial/ and reuse it after an interruption."),
    executor: str = typer.Option("serial", "--executor", help="Where the simulation runs: serial (this process), processes (a local pool) or dask (a Dask cluster, docs/cluster.md); same numbers on each."),
    workers: Optional[int] = typer.Option(None, "--workers", help="Worker processes of --executor processes, or of dask's embedded cluster (default: one per core)."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Address of a running Dask scheduler (tcp://host:8786) for --executor dask; without it, an embedded local cluster."),
) -> None:
    """Simulate every combination of a scenario and recommend the optimal one (paper eq. 3-4)."""
    # with figures, a writer process imports matplotlib on the core this process leaves idle
    # while it imports and loads the numba kernels (frontends/_warm_writer.py); cli.main forked
    # it before the command line was parsed, or it is forked now
    with warm_writer(DESIGN_WRITER_MODULES) if figures else contextlib.nullcontext():
        _design(scenario, out, seed, solver, figures, report, resume, executor, workers, scheduler)


def _design(scenario: Optional[str], out: Optional[Path], seed: Optional[int], solver: Optional[list[str]],
            figures: bool, report: bool, resume: bool, executor: str, workers: Optional[int],
            scheduler: Optional[str]) -> None:
    """The ``design`` command (see :func:`design`)."""
    with long_lived_imports():
        from anchorplan.frontends.results import WriterTask, write_results
        from anchorplan.models import load_scenario
        from anchorplan.pipeline import design as run_design

        load_numba_registries()

    loaded = load_scenario(scenario or DEFAULT_EXAMPLE)
    if solver:
        from anchorplan.models._loading import validate_model
        from anchorplan.models._scenario import Scenario

        data = loaded.model_dump()
        data["simulation"]["solvers"] = tuple(solver)
        loaded = validate_model(Scenario, data, "--solver")
    from anchorplan.positioning import resolve_solver

    for index, name in enumerate(loaded.simulation.solvers):
        from anchorplan._errors import InputError

        try:
            resolve_solver(name)
        except InputError as exc:
            raise InputError(f"simulation.solvers[{index}]", name, exc.reason) from None
    if figures:
        # the fixed arrangements' layout figures depend on the scenario only: the warm writer
        # draws them while this process loads the kernels and simulates
        prepare([WriterTask("anchorplan.frontends._layout_figures", "prepare_layout_figures", (loaded,))])
    folder = out or Path("anchorplan-results") / loaded.name
    partial = folder.with_name(folder.name + ".partial") if resume else None
    from anchorplan.frontends._guard import referenced_files, refuse_overwriting_inputs

    source = Path(scenario or DEFAULT_EXAMPLE)
    inputs = referenced_files(source) if source.is_file() else []
    refuse_overwriting_inputs(inputs, folders={"--out": folder},
                              scratch={"--out (its checkpoint folder)": partial} if partial else None)
    from anchorplan.pipeline import make_executor

    runner = make_executor(executor, workers, scheduler)  # refused before the progress bar shows
    started = time.perf_counter()
    # the bar starts with the first finished chunk: a refusal raised while the run still
    # checks its layouts and solver options is the only line printed
    bar = Progress(
        TextColumn("[bold]{task.description}[/]"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[unit]}"),
        TimeElapsedColumn(), TimeRemainingColumn(), console=console, transient=False,
    )
    task = None
    tasks: dict[str, object] = {}

    def advance(stage: str, unit: str, done: int, total: int) -> None:
        nonlocal task
        if task is None:
            bar.start()
            task = True
        if stage not in tasks:
            tasks[stage] = bar.add_task(stage, total=total, unit=unit)
        bar.update(tasks[stage], completed=done, total=total)

    def progress(done: int, total: int) -> None:
        advance("simulating", "solves", done, total)

    def search_progress(done: int, total: int) -> None:
        advance("searching placements", "(N, device, repeats)", done, total)

    def stop_bar() -> None:
        # only a started bar: stop() of one never started (or stopped twice) prints a blank line
        nonlocal task
        if task is not None:
            bar.stop()
            task = None

    try:
        result = run_design(loaded, seed, progress=progress, checkpoint_dir=partial, search_progress=search_progress,
                            executor=runner)
    except KeyboardInterrupt:
        stop_bar()
        kept = f"; finished work is kept in {partial} — rerun the same command to resume" if partial else ""
        raise report_interruption(f"[yellow]interrupted[/]: nothing written to {escape(str(folder))}{escape(kept)}") from None
    except RunError as exc:
        stop_bar()
        kept = f"finished work is kept in {partial} — rerun the same command to resume" if partial else "nothing was kept (--no-resume)"
        raise RunError(f"{exc.message}; nothing written to {folder}; {kept}") from None
    finally:
        stop_bar()
    elapsed = time.perf_counter() - started
    try:
        write_results(result, folder, figures=figures, report=report)
    except KeyboardInterrupt:
        # the swap puts an old folder back where it is interrupted (results.swap_in): absent is never written
        state = (f"{escape(str(folder))} holds its complete old results or the new ones, never a mix" if os.path.lexists(folder)
                 else f"nothing written to {escape(str(folder))}")
        raise report_interruption(f"[yellow]interrupted[/] while writing: {state} — rerun the same command to finish") from None
    if partial is not None:
        import shutil

        shutil.rmtree(partial, ignore_errors=True)
    _print_recommendation(result)
    _print_placement_search(result)
    _print_warning_counts(result)
    console.print(f"{len(result.combinations)} combinations, {int(result.combinations['n_solves'].sum()):,} solves in {elapsed:.1f} s; seed {result.seed}")
    console.print(f"results written to [bold]{escape(str(folder))}[/]")


@app.command()
@reports_input_errors
def example(name: Optional[str] = typer.Argument(None, help="Bundled scenario to print; none: list them.")) -> None:
    """Print a bundled scenario (YAML) to start from; without NAME, list them."""
    from anchorplan.models import example_names, example_text, load_scenario

    if name is None:
        table = Table(Column("name", no_wrap=True), "description")
        for entry in example_names():
            table.add_row(escape(entry), escape(load_scenario(entry).description.strip()))
        console.print(table)
        console.print("Print one with [bold]anchorplan example NAME > my-site.yaml[/]")
        return
    typer.echo(example_text(name), nl=False)


@app.command()
@reports_input_errors
def devices() -> None:
    """List the device presets and their uncertainty models."""
    from anchorplan.models import device_presets

    table = Table("accuracy A [m]", "σ per distance bin [m]", "bias", "description")
    table.columns.insert(0, Column("name", no_wrap=True))
    for device in device_presets().values():
        edges = device.sigma_bin_edges
        bins = ", ".join(f"{edges[i]:g}-{edges[i + 1]:g}: {s:.3f}" for i, s in enumerate(device.sigma))
        bias = f"{device.bias_offset:+.3f} m {device.bias_scale:+.4f}·r" if (device.bias_offset or device.bias_scale) else "none"
        table.add_row(escape(device.name), f"{device.accuracy:.3f}", bins, bias, escape(device.description))
    console.print(table)
    console.print("σ values are approximate; see each preset's 'source'. Your own: [bold]anchorplan calibrate[/].")


@app.command()
def strategies() -> None:
    """List the registered arrangement strategies, solvers and fusion rules."""
    from anchorplan.pipeline import ARRANGEMENT_STRATEGIES, FUSIONS
    from anchorplan.positioning import SOLVERS

    for title, registry in (("arrangement strategies", ARRANGEMENT_STRATEGIES), ("solvers", SOLVERS), ("fusion rules", FUSIONS)):
        table = Table("name", "what it does", title=title)
        for key, function in registry.items():
            table.add_row(escape(key), escape(((function.__doc__ or "").strip().splitlines() or [""])[0]))
        console.print(table)


@app.command()
def reference() -> None:
    """Print the scenario file reference (every field, default and unit) as Markdown."""
    from anchorplan.frontends.reference import scenario_reference_markdown

    typer.echo(scenario_reference_markdown(), nl=False)
