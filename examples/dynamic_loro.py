"""Leave-one-run-out validation of the motion terms on the eight DW1000 dynamic runs.

Data: the public ``cucudasluv/UWB-dataset`` (see ``examples/dw1000_outdoor.py``, whose
converters this script reuses). For every run R of a condition (LOS / NLOS):

1. the motion terms are fitted (``anchorplan.calibration._dynamic.fit_motion``, what
   ``anchorplan calibrate --dynamic`` runs) to the *other three* runs of the condition, on top
   of the static calibration of that condition, with the Weibull shape of the outlier excess
   (``--exponential-outliers``: k = 1) and, with ``--incomplete-outliers``, the outlier rate
   split by the epochs that lack a range (``motion.outlier_probability_incomplete``);
2. R is validated (``anchorplan validate``) with that device: the simulated side now has
   latency, motion σ, outliers and AR(1) errors along R's own epochs;
3. predicted and measured mean error, 95th percentile and straight stretches compatible are
   compared, with the static device alone as the baseline, and for every solver given.

Targets (issue 13): predicted mean within ±15 % of measured in ≥ 6 of 8 runs, p95 within
±25 %, ≥ 60 of 81 stretches compatible.

Usage::

    python examples/dynamic_loro.py ../shared/data/dw1000-outdoor --out loro-results \\
        [--solvers levenberg-marquardt,levenberg-marquardt-huber] [--replicates 50] [--runs 20]
        [--incomplete-outliers] [--devices loro-results/devices]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
import dw1000_outdoor as dw  # noqa: E402  (the converters of the data set)

MEAN_TOLERANCE = 0.15
"""Predicted mean error within this relative tolerance of the measured one [-]."""
P95_TOLERANCE = 0.25
"""Predicted 95th percentile within this relative tolerance [-]."""


def fit_condition_devices(folders: dict[str, Path], condition_of: dict[str, str], out: Path, replicates: int,
                          tails: str = "both", in_sample: bool = False, outlier_shape: bool = True,
                          outlier_incomplete: bool = False) -> dict[str, Path]:
    """Run name → device file with motion terms fitted on the other runs of its condition (or on itself)."""
    from anchorplan.calibration._dynamic import fit_motion
    from anchorplan.calibration._dynamic_device import motion_device
    from anchorplan.calibration._dynamic_runs import run_ranges_from_experiment
    from anchorplan.validation import load_experiment

    experiments = {name: load_experiment(str(folder / "experiment.yaml")) for name, folder in folders.items()}
    ranges = {name: run_ranges_from_experiment(e) for name, e in experiments.items()}
    devices, fits = {}, {}
    for name in folders:
        others = [name] if in_sample else [n for n in folders if n != name and condition_of[n] == condition_of[name]]
        device = experiments[name].device
        fit = fit_motion([ranges[n] for n in others], device, n_replicates=replicates, bias_mode="per-pair", tails=tails,
                         outlier_shape=outlier_shape, outlier_incomplete=outlier_incomplete)
        target = out / "devices" / (name.replace("/", "-") + ".yaml")
        target.parent.mkdir(parents=True, exist_ok=True)
        fitted = motion_device(fit, device, f"dw1000-{condition_of[name].lower()}-without-{name.replace('/', '-').lower()}",
                               "examples/dynamic_loro.py: fit_motion on " + ", ".join(others))
        target.write_text(yaml.safe_dump(fitted.model_dump(mode="json"), sort_keys=False, allow_unicode=True), encoding="utf-8")
        devices[name] = target
        fits[name] = {k: e.as_dict() for k, e in fit.estimates().items()}
        print(f"{name}: fitted on {', '.join(others)}: latency {1000 * fit.latency.value:.0f} ms, "
              f"σ_m {100 * fit.sigma_in_motion.value:.1f} cm, outliers {100 * fit.outlier_probability.value:.2f} %, "
              f"τ {fit.correlation_time.value:.2f} s, μ {100 * fit.mean.value:+.1f} cm, "
              f"short-outlier bursts {fit.negative_burst_length.value:.2f} ranges, shape {fit.negative_shape.value:.2f}, "
              f"anchor spread {100 * fit.anchor_spread.value:.1f} cm"
              + (f", short outliers in complete / incomplete epochs {100 * fit.by_epochs['negative_probability_complete'].value:.2f} / "
                 f"{100 * fit.by_epochs['negative_probability_incomplete'].value:.2f} %" if fit.by_epochs else ""), flush=True)
    (out / "fits.json").write_text(json.dumps(fits, indent=2) + "\n")
    return devices


def validate_with(folder: Path, device_file: Path | None, solver: str, target: Path, runs: int = 1) -> dict:
    """Validate the run in ``folder`` with another device / solver and ``runs`` simulated runs; the summary numbers."""
    experiment = yaml.safe_load((folder / "experiment.yaml").read_text())
    if runs > 1:
        experiment.setdefault("simulation", {})["run_realisations"] = runs
    if device_file is not None:
        experiment["device"] = {"file": str(device_file.resolve())}
    experiment["solver"] = solver
    for key in ("trajectory", "measurements"):
        experiment["dynamic"][key] = str((folder / experiment["dynamic"][key]).resolve())
    target.mkdir(parents=True, exist_ok=True)
    path = target / "experiment.yaml"
    path.write_text(yaml.safe_dump(experiment, sort_keys=False, allow_unicode=True), encoding="utf-8")
    dw.run_cli(["validate", str(path), "--out", str(target / "results"), "--no-figures", "--no-report"])
    dynamic = json.loads((target / "results" / "validation.json").read_text())["dynamic"]
    m, s = dynamic["measured_summary"], dynamic["simulated_summary"]
    runs = dynamic.get("simulated_runs") or {}
    return {
        "run_means": runs.get("mean_error"), "run_p95s": runs.get("p95_error"),
        "measured_mean": m["mean_error"], "simulated_mean": s["mean_error"],
        "measured_p95": m["p95_error"], "simulated_p95": s["p95_error"],
        "measured_median": m["median_error"], "simulated_median": s["median_error"],
        "paths_compatible": dynamic["compatible_paths"]["compatible"], "paths_compared": dynamic["compatible_paths"]["compared"],
    }


def _within(predicted: float, measured: float, tolerance: float) -> bool:
    return abs(predicted - measured) <= tolerance * abs(measured)


def table(results: dict, solvers: list[str]) -> str:
    """Markdown tables: per run and variant, predicted against measured; and the counts."""
    lines = ["| run | solver | device | mean meas. | mean pred. | Δ mean | p95 meas. | p95 pred. | Δ p95 | paths |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    counts = {}
    for run, variants in results.items():
        for (solver, device), r in variants.items():
            dm = r["simulated_mean"] / r["measured_mean"] - 1
            dp = r["simulated_p95"] / r["measured_p95"] - 1
            lines.append(f"| {run} | {solver} | {device} | {r['measured_mean']:.2f} | {r['simulated_mean']:.2f} | {100 * dm:+.0f} % "
                         f"| {r['measured_p95']:.2f} | {r['simulated_p95']:.2f} | {100 * dp:+.0f} % "
                         f"| {r['paths_compatible']}/{r['paths_compared']} |")
            c = counts.setdefault((solver, device), [0, 0, 0, 0, 0])
            c[0] += _within(r["simulated_mean"], r["measured_mean"], MEAN_TOLERANCE)
            c[1] += _within(r["simulated_p95"], r["measured_p95"], P95_TOLERANCE)
            c[2] += r["paths_compatible"]
            c[3] += r["paths_compared"]
            c[4] += 1
    lines += ["", "| solver | device | mean within ±15 % | p95 within ±25 % | paths compatible |", "|---|---|---|---|---|"]
    for (solver, device), c in counts.items():
        lines.append(f"| {solver} | {device} | {c[0]} of {c[4]} | {c[1]} of {c[4]} | {c[2]} of {c[3]} |")
    lines += ["", run_spread_table(results)]
    if len(solvers) > 1:
        base = solvers[0]
        lines += ["", f"| run | measured mean, {base} | " + " | ".join(f"measured mean, {s}" for s in solvers[1:]) + " |",
                  "|---|---|" + "---|" * (len(solvers) - 1)]
        for run, variants in results.items():
            ref = variants[(base, "motion")]["measured_mean"]
            cells = [f"{variants[(s, 'motion')]['measured_mean']:.2f} ({100 * (variants[(s, 'motion')]['measured_mean'] / ref - 1):+.0f} %)"
                     for s in solvers[1:]]
            lines.append(f"| {run} | {ref:.2f} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def between_runs_table(results: dict, condition_of: dict[str, str]) -> str:
    """The measured runs against each other: each run's mean and p95 against the average of the other runs of its condition.

    A predictor that knew the other runs' *measured* errors exactly (and so had learnt everything a fit
    on them can) would predict about their average; how far each run lies from it shows how much of
    the miss is the runs' own spread.
    """
    measured = {}
    for run, variants in results.items():
        r = next(iter(variants.values()))
        measured[run] = (r["measured_mean"], r["measured_p95"])
    lines = ["| run | measured mean / p95 [m] | other runs' means [m] | run against their average: mean, p95 |",
             "|---|---|---|---|"]
    hits = [0, 0]
    for run, (mean, p95) in measured.items():
        others = [n for n in measured if n != run and condition_of[n] == condition_of[run]]
        avg_m = float(np.mean([measured[n][0] for n in others]))
        avg_p = float(np.mean([measured[n][1] for n in others]))
        hits[0] += _within(avg_m, mean, MEAN_TOLERANCE)
        hits[1] += _within(avg_p, p95, P95_TOLERANCE)
        lines.append(f"| {run} | {mean:.2f} / {p95:.2f} | {', '.join(f'{measured[n][0]:.2f}' for n in others)} | "
                     f"{100 * (mean / avg_m - 1):+.0f} %, {100 * (p95 / avg_p - 1):+.0f} % |")
    lines.append(f"| **others' average within target** | | | mean {hits[0]} of {len(measured)}, p95 {hits[1]} of {len(measured)} |")
    return "\n".join(lines)


def run_spread_table(results: dict) -> str:
    """How far one simulated run's mean and p95 stray from the pooled prediction (needs --runs ≥ 2).

    If the model were exactly right, the measured run would be one more such run: the share of
    simulated runs within ±15 % (mean) and ±25 % (p95) of the pooled value is then the chance
    that a perfect model meets the targets on that run.
    """
    shares: dict[str, list[list[float]]] = {}
    lines = ["| run | device | run means 10–90 % [m] | runs' mean within ±15 % | run p95s 10–90 % [m] | runs' p95 within ±25 % "
             "| measured mean, p95: rank among the runs |", "|---|---|---|---|---|---|---|"]
    for run, variants in results.items():
        for (solver, device), r in variants.items():
            if not r.get("run_means"):
                continue
            means, p95s = np.asarray(r["run_means"]), np.asarray(r["run_p95s"])
            lo_m, hi_m = np.quantile(means, [0.1, 0.9])
            lo_p, hi_p = np.quantile(p95s, [0.1, 0.9])
            in_m = np.mean(np.abs(means / r["simulated_mean"] - 1) <= MEAN_TOLERANCE)
            in_p = np.mean(np.abs(p95s / r["simulated_p95"] - 1) <= P95_TOLERANCE)
            shares.setdefault(device, [[], []])
            shares[device][0].append(float(in_m))
            shares[device][1].append(float(in_p))
            rank_m = np.mean(means < r["measured_mean"])
            rank_p = np.mean(p95s < r["measured_p95"])
            lines.append(f"| {run} | {device} | {lo_m:.2f} … {hi_m:.2f} | {100 * in_m:.0f} % | {lo_p:.2f} … {hi_p:.2f} | "
                         f"{100 * in_p:.0f} % | {100 * rank_m:.0f} %, {100 * rank_p:.0f} % |")
    if len(lines) == 2:
        return ""
    lines += ["", "| device | a perfect model's expected runs within ±15 % (mean) | P(≥ 6 of 8) | within ±25 % (p95) | P(≥ 6 of 8) |",
              "|---|---|---|---|---|"]
    for device, (in_m, in_p) in shares.items():
        lines.append(f"| {device} | {sum(in_m):.2f} of {len(in_m)} | {_at_least(in_m, 6):.2f} | {sum(in_p):.2f} of {len(in_p)} "
                     f"| {_at_least(in_p, 6):.2f} |")
    return "\n".join(lines)


def _at_least(chances: list[float], k: int) -> float:
    """P(at least k successes) of independent trials with these chances (Poisson-binomial)."""
    dist = np.array([1.0])
    for q in chances:
        dist = np.convolve(dist, [1.0 - q, q])
    return float(dist[k:].sum())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("dataset", type=Path, help="Folder of the dw1000-outdoor data set.")
    parser.add_argument("--out", type=Path, default=Path("loro-results"), help="Results folder.")
    parser.add_argument("--solvers", default="levenberg-marquardt", help="Comma-separated solvers; the first is the baseline.")
    parser.add_argument("--replicates", type=int, default=50, help="Bootstrap replicates of each fit (intervals in fits.json).")
    parser.add_argument("--subsets", type=int, default=10, help="Subsets of the static calibration's sample-size study.")
    parser.add_argument("--tails", default="both", help="Outlier tails of the fit: both, positive, negative, none.")
    parser.add_argument("--no-static", action="store_true", help="Skip the static-device baseline validations.")
    parser.add_argument("--runs", type=int, default=1,
                        help="Simulated runs per validation (simulation.run_realisations): pooled statistics, "
                        "path bands from the runs' spread.")
    parser.add_argument("--in-sample", action="store_true",
                        help="Fit each run's motion terms on that run itself (a diagnostic: what the model can do "
                        "when the between-run spread is taken away).")
    parser.add_argument("--exponential-outliers", action="store_true",
                        help="Fit exponential outlier tails (Weibull shape k = 1) instead of fitting k.")
    parser.add_argument("--incomplete-outliers", action="store_true",
                        help="Fit the outlier probability separately for epochs with and without a missing range "
                        "(motion.outlier_probability_incomplete).")
    parser.add_argument("--devices", type=Path, default=None,
                        help="Reuse the motion devices of an earlier --out (its devices/ folder) instead of fitting.")
    args = parser.parse_args(argv)
    if not (args.dataset / "Dynamic_measurements").is_dir():
        print(f"error: {args.dataset} does not look like the dw1000-outdoor data set", file=sys.stderr)
        return 2
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    solvers = [s.strip() for s in args.solvers.split(",") if s.strip()]

    dw.convert_static(args.dataset, out / "static_ranges.csv")
    static = out / "dw1000-outdoor.yaml"
    dw.run_cli(["calibrate", str(out / "static_ranges.csv"), "--out", str(static), "--name", "dw1000-outdoor",
                "--subsets", str(args.subsets), "--no-figures"])
    conditions = yaml.safe_load(static.read_text())["conditions"]
    folders, condition_of = {}, {}
    for run in sorted((args.dataset / "Dynamic_measurements").glob("*/Trajectory_*/Case_*")):
        name = "/".join(run.parts[-3:])
        condition_of[name] = run.parts[-3]
        folders[name] = out / "runs" / name.replace("/", "-")
        dw.write_experiment(run, folders[name], static, run.parts[-3], conditions[run.parts[-3]])
    if args.devices is not None:
        devices = {name: args.devices / (name.replace("/", "-") + ".yaml") for name in folders}
    else:
        devices = fit_condition_devices(folders, condition_of, out, args.replicates, args.tails, args.in_sample,
                                        not args.exponential_outliers, args.incomplete_outliers)

    results: dict = {}
    for name, folder in folders.items():
        variants = results.setdefault(name, {})
        if not args.no_static:
            variants[(solvers[0], "static")] = validate_with(folder, None, solvers[0], out / "validate" / name.replace("/", "-") / "static",
                                                             args.runs)
        for solver in solvers:
            variants[(solver, "motion")] = validate_with(folder, devices[name], solver,
                                                         out / "validate" / name.replace("/", "-") / f"motion-{solver}", args.runs)
    text = table(results, solvers) + "\n\n" + between_runs_table(results, condition_of)
    (out / "loro.md").write_text(text + "\n")
    (out / "loro.json").write_text(json.dumps(
        {run: {f"{s}|{d}": r for (s, d), r in v.items()} for run, v in results.items()}, indent=2) + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
