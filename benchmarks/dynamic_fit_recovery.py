"""Coverage of the motion-term intervals of ``calibrate --dynamic`` on synthetic runs.

Each trial draws a run from the simulator's own motion kernel (``calibration._dynamic_synthetic``:
a tag circling four anchors at 1 m/s, every anchor ranged every 0.1 s) with known latency,
motion σ, outliers and correlation time, fits it (``fit_motion``, block bootstrap) and checks
whether each 95 % interval covers the true value. Prints the share of trials covered per term,
the spread of the estimates across trials against the median bootstrap standard deviation
(half the interval width / 1.96), and the time per fit.

Usage::

    python benchmarks/dynamic_fit_recovery.py                  # 40 trials of 120 s, 100 replicates
    python benchmarks/dynamic_fit_recovery.py --trials 10 --duration 60 --replicates 50
    python benchmarks/dynamic_fit_recovery.py --correlation-time 0   # independent epochs
    python benchmarks/dynamic_fit_recovery.py --outlier-shape 1.6    # Weibull outliers, shape fitted
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ProcessPoolExecutor
from functools import partial

import numpy as np

from anchorplan.calibration._dynamic import fit_motion
from anchorplan.calibration._dynamic_synthetic import synthetic_run
from anchorplan.models._device import DeviceModel, MotionTerms

TERMS = ("latency", "sigma_in_motion", "outlier_probability", "outlier_scale", "correlation_time")


def _trial(seed: int, truth: dict[str, float], duration: float, replicates: int, block_length: float | None
           ) -> tuple[dict[str, tuple[float, float, float]], float]:
    """One seeded trial: (value, low, high) per term, and the fit's CPU time [s]."""
    device = DeviceModel(name="synthetic", accuracy=0.05, sigma_bin_edges=(0.0, 50.0), sigma=(0.03,), bias_offset=0.05,
                         bias_scale=0.005, motion=MotionTerms(**truth))
    run = synthetic_run(device, duration=duration, seed=seed)
    shaped = truth.get("outlier_shape", 1.0) != 1.0
    started = time.process_time()
    fit = fit_motion(run, device, n_replicates=replicates, tails="positive", seed=seed, block_length=block_length,
                     outlier_shape=shaped)
    cpu = time.process_time() - started
    estimates = {"latency": fit.latency, "sigma_in_motion": fit.sigma_in_motion,
                 "outlier_probability": fit.outlier_probability, "outlier_scale": fit.positive_scale,
                 "correlation_time": fit.correlation_time}
    if shaped:
        estimates["outlier_shape"] = fit.positive_shape
    return {k: (e.value, e.low, e.high) for k, e in estimates.items()}, cpu


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trials", type=int, default=40)
    parser.add_argument("--duration", type=float, default=120.0, help="Run length [s].")
    parser.add_argument("--replicates", type=int, default=100)
    parser.add_argument("--latency", type=float, default=0.15, help="[s]")
    parser.add_argument("--sigma-in-motion", type=float, default=0.05, help="[m]")
    parser.add_argument("--outlier-probability", type=float, default=0.01, help="[-]")
    parser.add_argument("--outlier-scale", type=float, default=1.0, help="[m]")
    parser.add_argument("--correlation-time", type=float, default=1.0, help="[s]")
    parser.add_argument("--outlier-shape", type=float, default=1.0,
                        help="Weibull shape k of the outlier excess [-]; ≠ 1: the fit fits k too (its coverage is shown).")
    parser.add_argument("--block-length", type=float, default=None, help="Bootstrap block [s] (default: the fit's).")
    parser.add_argument("--seed", type=int, default=0, help="First trial's seed.")
    parser.add_argument("--processes", type=int, default=1, help="Trials fitted in parallel (results do not depend on it).")
    args = parser.parse_args(argv)
    truth = {"latency": args.latency, "sigma_in_motion": args.sigma_in_motion,
             "outlier_probability": args.outlier_probability, "outlier_scale": args.outlier_scale,
             "correlation_time": args.correlation_time}
    if args.outlier_shape != 1.0:
        truth["outlier_shape"] = args.outlier_shape
    seeds = range(args.seed, args.seed + args.trials)
    trial = partial(_trial, truth=truth, duration=args.duration, replicates=args.replicates, block_length=args.block_length)
    started = time.perf_counter()
    if args.processes > 1:
        with ProcessPoolExecutor(args.processes) as pool:
            results = list(pool.map(trial, seeds))
    else:
        results = [trial(seed) for seed in seeds]
    elapsed = time.perf_counter() - started
    cpu = np.mean([r[1] for r in results])
    print(f"{args.trials} trials of {args.duration:g} s, {args.replicates} block-bootstrap replicates, "
          f"{cpu:.1f} s CPU per fit ({elapsed:.0f} s wall in all, {args.processes} process(es))")
    print(f"{'term':22s} {'truth':>8s} {'mean est.':>10s} {'sd est.':>9s} {'boot sd':>9s} {'covered':>8s} {'± s.e.':>7s}")
    for name in TERMS + (("outlier_shape",) if "outlier_shape" in truth else ()):
        value, low, high = (np.array([r[0][name][i] for r in results]) for i in range(3))
        covered = np.mean((low <= truth[name]) & (truth[name] <= high))
        # Half the interval's width / 1.96: the bootstrap's own standard deviation, widened as the fit widens it.
        boot_sd = np.median((high - low) / (2 * 1.96))
        se = np.sqrt(covered * (1 - covered) / args.trials)
        print(f"{name:22s} {truth[name]:8.4g} {np.mean(value):10.4g} {np.std(value, ddof=1):9.3g} {boot_sd:9.3g} "
              f"{covered:8.0%} {se:7.0%}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
