"""``anchorplan calibrate --dynamic``: motion terms fitted to dynamic experiments with ground truth.

Reads one or more dynamic experiments (the files ``validate`` reads), fits the motion terms to
their ranges together (``calibration._dynamic``), studies how much of the data was needed
(``calibration._dynamic_length``) and writes a device file: the experiments' device with
``motion:`` and the bias in motion, plus ``<stem>-run-length.csv``. Nothing is written unless
everything succeeded.
"""

from __future__ import annotations

from pathlib import Path

import yaml
from rich.markup import escape
from rich.table import Table

from anchorplan._errors import InputError
from anchorplan.frontends._app import console

TAILS = ("both", "positive", "negative", "none")
MAX_REPLICATES = 10_000


def _check_options(confidence: float, replicates: int, tails: str, min_speed: float, block_length: float | None,
                   seed: int) -> None:
    from anchorplan.calibration._parameters import check_count, check_fraction, check_positive

    check_fraction("--confidence", confidence)
    check_count("--replicates", replicates, MAX_REPLICATES, minimum=0)
    check_count("--seed", seed, 2**64 - 1, minimum=0)
    if tails not in TAILS:
        raise InputError("--tails", tails, f"must be one of {', '.join(TAILS)}")
    check_positive("--min-speed", min_speed)
    if block_length is not None:
        check_positive("--block-length", block_length)


def _fmt(value: float, scale: float, digits: int) -> str:
    return "–" if value != value else f"{value * scale:.{digits}f}"


def _print_fit(fit, device_name: str, study, shapes: bool = False) -> None:
    level = f"{fit.confidence:.0%}"
    console.rule(f"[bold]{escape(device_name)}[/]: motion terms from {fit.n_ranges} ranges in motion, {fit.duration:.0f} s")
    table = Table("term", "value", f"{level} interval", box=None)
    rows = (
        ("latency [ms]", fit.latency, 1000, 1), ("bias in motion μ [cm]", fit.mean, 100, 2),
        ("spread of anchor means [cm]", fit.anchor_spread, 100, 2), ("core σ [cm]", fit.sigma, 100, 2),
        ("  common to an epoch's anchors [cm]", fit.sigma_common, 100, 2),
        ("  independent [cm]", fit.sigma_independent, 100, 2),
        ("σ in motion (beyond static) [cm]", fit.sigma_in_motion, 100, 2),
        ("long-range tail π+ [%]", fit.positive_probability, 100, 3), ("long-range tail s+ [m]", fit.positive_scale, 1, 3),
        ("short-range tail π− [%]", fit.negative_probability, 100, 3), ("short-range tail s− [m]", fit.negative_scale, 1, 3),
        ("lag-1 ρ₁ [-]", fit.rho, 1, 3), ("correlation time τ [s]", fit.correlation_time, 1, 3),
    )
    # the terms fitted only on request: the tails' Weibull shapes (k = 1 otherwise) and their
    # probabilities split by the epochs' completeness
    extra = [(f"{side} tail shape k [-]", shape, 1, 2) for side, shape in
             (("long-range", fit.positive_shape), ("short-range", fit.negative_shape)) if shapes]
    extra += [(f"{name.replace('_', ' ')} [%]", estimate, 100, 3) for name, estimate in fit.by_epochs.items()]
    rows += tuple(extra)
    for label, estimate, scale, digits in rows:
        table.add_row(label, _fmt(estimate.value, scale, digits),
                      f"{_fmt(estimate.low, scale, digits)} … {_fmt(estimate.high, scale, digits)}")
    console.print(table)
    console.print(f"[dim]update interval {fit.update_interval * 1000:.0f} ms; static σ of these ranges "
                  f"{fit.static_sigma * 100:.2f} cm; moving-block bootstrap, {fit.n_replicates} replicates of "
                  f"{fit.block_length:.1f} s blocks[/]")
    if study is not None and study.rows:
        console.rule("[bold]how much of a run is enough[/]")
        table = Table("window [s]", "windows", "latency ±20 ms", "σ motion", "outliers p", "τ", box=None)
        for row in study.rows:
            table.add_row(f"{row.duration:g}", str(row.n_windows),
                          *(f"{100 * row.within[t]:.0f}%" for t in ("latency", "sigma_in_motion", "outlier_probability", "correlation_time")))
        console.print(table)
        for line in study.conclusions():
            console.print(f"• {escape(line)}")


def calibrate_dynamic(
    experiments: list[Path],
    out: Path,
    *,
    name: str | None,
    seed: int,
    confidence: float,
    drop_invalid: bool,
    replicates: int,
    tails: str,
    min_speed: float,
    block_length: float | None,
    figures: bool,
    outlier_shape: bool = False,
    outlier_incomplete: bool = False,
) -> None:
    """The ``--dynamic`` branch of ``anchorplan calibrate`` (see the module docstring)."""
    from anchorplan.calibration._dynamic import fit_motion
    from anchorplan.calibration._dynamic_device import motion_device
    from anchorplan.calibration._dynamic_runs import run_ranges_from_experiment
    from anchorplan.calibration._dynamic_length import run_length_study
    from anchorplan.frontends._guard import referenced_files, refuse_overwriting_inputs
    from anchorplan.frontends._cli_measure import _move_into_place
    from anchorplan.frontends.results import repair_folder, staging_folder
    from anchorplan.validation import load_experiment

    _check_options(confidence, replicates, tails, min_speed, block_length, seed)
    stem = out.with_suffix("")
    targets = {"device.yaml": out, "run-length.csv": stem.with_name(stem.name + "-run-length.csv")}
    inputs = [p for e in experiments for p in ([e, *referenced_files(e)] if e.is_file() else [e])]
    refuse_overwriting_inputs(inputs, files={f"--out ({n})": p for n, p in targets.items()})
    loaded = [load_experiment(str(e)) for e in experiments]
    bias_modes = {x.simulation.bias_mode for x in loaded}
    devices = {x.device.model_dump_json() for x in loaded}
    if len(devices) > 1:
        raise InputError("device", None, "the experiments name different devices; fit runs of one device (and condition) together")
    runs = []
    for path, experiment in zip(experiments, loaded):
        try:
            runs.append(run_ranges_from_experiment(experiment, drop_invalid=drop_invalid))
        except InputError as exc:
            raise InputError(exc.field, exc.value, exc.reason, exc.source or str(path)) from None
    device = loaded[0].device
    bias_mode = bias_modes.pop() if len(bias_modes) == 1 else "per-pair"
    common = dict(tails=tails, min_speed=min_speed, bias_mode=bias_mode, seed=seed)
    with console.status(f"fitting motion terms to {sum(r.time.size for r in runs):,} ranges ({replicates} bootstrap replicates)"):
        fit = fit_motion(runs, device, n_replicates=replicates, block_length=block_length, confidence=confidence,
                         outlier_shape=outlier_shape, outlier_incomplete=outlier_incomplete, **common)
    with console.status("refitting windows of the runs (how much of a run is enough)"):
        study = run_length_study(runs, device, fit, n_replicates=min(replicates, 50), **common)
    device_name = name or out.stem
    source = "anchorplan calibrate --dynamic " + " ".join(Path(e).name for e in experiments)
    fitted = motion_device(fit, device, device_name, source)
    data = fitted.model_dump(mode="json")
    data["calibration"]["motion"]["run_length"] = study.conclusions()
    out.parent.mkdir(parents=True, exist_ok=True)
    repair_folder(out)
    with staging_folder(out) as staging:
        (staging / "device.yaml").write_text(
            "# Written by `anchorplan calibrate --dynamic`; a device file with motion terms for scenarios and experiments.\n"
            + yaml.safe_dump(data, sort_keys=False, allow_unicode=True), encoding="utf-8",
        )
        import pandas as pd

        pd.DataFrame(study.as_records()).to_csv(staging / "run-length.csv", index=False, float_format="%.6g")
        _print_fit(fit, device_name, study, shapes=outlier_shape)
        _move_into_place(staging, targets)
    console.print(f"[green]wrote[/] {escape(', '.join(str(p) for p in targets.values()))}")
