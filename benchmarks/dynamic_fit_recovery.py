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
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from anchorplan.calibration._dynamic import fit_motion
from anchorplan.calibration._dynamic_synthetic import synthetic_run
from anchorplan.models._device import DeviceModel, MotionTerms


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
    parser.add_argument("--block-length", type=float, default=None, help="Bootstrap block [s] (default: the fit's).")
    parser.add_argument("--seed", type=int, default=0, help="First trial's seed.")
    args = parser.parse_args(argv)
    truth = {"latency": args.latency, "sigma_in_motion": args.sigma_in_motion,
             "outlier_probability": args.outlier_probability, "outlier_scale": args.outlier_scale,
             "correlation_time": args.correlation_time}
    device = DeviceModel(name="synthetic", accuracy=0.05, sigma_bin_edges=(0.0, 50.0), sigma=(0.03,), bias_offset=0.05,
                         bias_scale=0.005, motion=MotionTerms(**truth))
    values = {k: [] for k in truth}
    sds = {k: [] for k in truth}
    covered = {k: 0 for k in truth}
    started = time.perf_counter()
    for trial in range(args.trials):
        seed = args.seed + trial
        fit = fit_motion(synthetic_run(device, duration=args.duration, seed=seed), device, n_replicates=args.replicates,
                         tails="positive", seed=seed, block_length=args.block_length)
        estimates = {"latency": fit.latency, "sigma_in_motion": fit.sigma_in_motion,
                     "outlier_probability": fit.outlier_probability, "outlier_scale": fit.positive_scale,
                     "correlation_time": fit.correlation_time}
        for name, estimate in estimates.items():
            values[name].append(estimate.value)
            sds[name].append((estimate.high - estimate.low) / (2 * 1.96))
            covered[name] += bool(estimate.low <= truth[name] <= estimate.high)
    elapsed = time.perf_counter() - started
    print(f"{args.trials} trials of {args.duration:g} s, {args.replicates} block-bootstrap replicates, "
          f"{elapsed / args.trials:.1f} s per fit")
    print(f"{'term':22s} {'truth':>8s} {'mean est.':>10s} {'sd est.':>9s} {'boot sd':>9s} {'covered':>8s}")
    for name in truth:
        v = np.asarray(values[name])
        print(f"{name:22s} {truth[name]:8.4g} {np.mean(v):10.4g} {np.std(v, ddof=1):9.3g} {np.median(sds[name]):9.3g} "
              f"{covered[name] / args.trials:8.0%}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
