"""Benchmark the positioning solvers against a scipy Nelder–Mead loop, on the same problems.

Anchors on the four walls of a 15 × 15 × 3 m room at varied heights, tag points uniform in the
room, ranges = true + uniform ±0.10 m + Gaussian 0.05 m (the paper's perturbation model). For
each K in (4, 8, 12): scipy's ``minimize(method="Nelder-Mead")`` in a Python loop on the first
``n_scipy`` problems, and every anchorplan solver (``locate`` end to end, linear start included)
on ``n_problems`` problems, after a warm-up call whose time (compile or cache load) is reported
separately. Timings are the best of ``--repeats`` runs (wall clock), because the machine may be
shared.

Run ``python benchmarks/solvers.py`` (full) or ``python benchmarks/solvers.py --quick``.

``--against REV`` also loads the positioning package as it was at git revision ``REV`` (copied
to a temporary package, compiled there) and times it on the same problems, alternating runs
with the current code, then prints the current / baseline throughput ratios (e.g. the cost of
the anchor-mask checks on problems without NaN, or a refactor's). ``--robust`` adds the robust
Levenberg–Marquardt variants and prints their throughput as a fraction of plain LM's, timed in
alternation in the same run.
"""

from __future__ import annotations

import argparse
import importlib
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from dataclasses import dataclass

import numba
import numpy as np
from scipy.optimize import minimize

from anchorplan.positioning import anchor_flatness, initial_positions, locate

ROOM = np.array([[0.0, 0.0, 0.0], [15.0, 15.0, 3.0]])
ANCHOR_COUNTS = (4, 8, 12)
METHODS = (
    ("levenberg-marquardt", {}),
    ("levenberg-marquardt", {"multistart": True}),
    ("gauss-newton", {}),
    ("nelder-mead", {}),
)
ROBUST: tuple[tuple[str, dict], ...] = (
    ("levenberg-marquardt-huber", {}),
    ("levenberg-marquardt-soft-l1", {}),
    ("levenberg-marquardt-cauchy", {}),
    ("levenberg-marquardt-reject", {}),
)
WORSE_RELATIVE = 1e-6
WORSE_ABSOLUTE = 1e-9
BASIN_DISTANCE = 0.01


def wall_anchors(n_anchors: int, rng: np.random.Generator) -> np.ndarray:
    """Anchors evenly around the perimeter (random phase), heights uniform in [0.3, 2.9] m."""
    perimeter = (rng.uniform(0.0, 60.0) + np.arange(n_anchors) * 60.0 / n_anchors) % 60.0
    side = (perimeter // 15.0).astype(int)
    along = perimeter % 15.0
    x = np.select([side == 0, side == 1, side == 2], [along, 15.0, 15.0 - along], 0.0)
    y = np.select([side == 0, side == 1, side == 2], [0.0, along, 15.0], 15.0 - along)
    return np.column_stack([x, y, rng.uniform(0.3, 2.9, n_anchors)])


def make_problems(n_anchors: int, n_problems: int, rng: np.random.Generator):
    anchors = wall_anchors(n_anchors, rng)
    points = rng.uniform(ROOM[0], ROOM[1], (n_problems, 3))
    ideal = np.linalg.norm(points[:, None, :] - anchors, axis=2)
    ranges = ideal + rng.uniform(-0.1, 0.1, ideal.shape) + rng.normal(0.0, 0.05, ideal.shape)
    return anchors, points, ranges


def scipy_objective(position: np.ndarray, anchors: np.ndarray, ranges: np.ndarray) -> float:
    """What a user would write: Σ (‖p − a_k‖ − r_k)² with numpy."""
    return float(np.sum((np.linalg.norm(position - anchors, axis=1) - ranges) ** 2))


@dataclass
class Row:
    label: str
    rate: float
    cpu_rate: float
    first_call: float
    positions_common: np.ndarray
    cost_common: np.ndarray
    converged: float
    rmse_all: float


def best_time(function, repeats: int) -> tuple[float, float]:
    """Best wall-clock and best process-CPU seconds over ``repeats`` runs."""
    best_wall = best_cpu = np.inf
    for _ in range(repeats):
        cpu = time.process_time()
        wall = time.perf_counter()
        function()
        best_wall = min(best_wall, time.perf_counter() - wall)
        best_cpu = min(best_cpu, time.process_time() - cpu)
    return best_wall, best_cpu


def run_scipy(anchors, ranges, starts) -> tuple[Row, np.ndarray]:
    holder = {}

    def solve():
        holder["results"] = [
            minimize(scipy_objective, starts[i], args=(anchors, ranges[i]), method="Nelder-Mead")
            for i in range(len(ranges))
        ]

    elapsed, cpu = best_time(solve, 1)
    results = holder["results"]
    positions = np.array([r.x for r in results])
    cost = np.array([r.fun for r in results])
    converged = np.mean([r.success for r in results])
    row = Row(
        "scipy nelder-mead loop", len(ranges) / elapsed, len(ranges) / cpu, 0.0, positions, cost, converged, np.nan
    )
    return row, positions


def run_method(name, options, anchors, ranges, points, n_common, repeats) -> Row:
    warm = time.perf_counter()
    locate(anchors, ranges[:64], name, full_output=True, **options)
    first_call = time.perf_counter() - warm
    holder = {}

    def solve():
        holder["result"] = locate(anchors, ranges, name, full_output=True, **options)

    elapsed, cpu = best_time(solve, repeats)
    result = holder["result"]
    label = name + ("  +multistart" if options.get("multistart") else "")
    rmse = float(np.sqrt(np.mean(np.sum((result.positions - points) ** 2, axis=1))))
    # CPU seconds over all threads, per thread: the rate an unshared machine would give.
    return Row(
        label,
        len(ranges) / elapsed,
        len(ranges) * numba.get_num_threads() / cpu,
        first_call,
        result.positions[:n_common],
        result.cost[:n_common],
        float(np.mean(result.converged)),
        rmse,
    )


def report(n_anchors, anchors, rows, scipy_row, scipy_positions, points_common, n_problems, n_common):
    all_rows = [scipy_row, *rows]
    best_cost = np.min(np.stack([r.cost_common for r in all_rows]), axis=0)
    best_index = np.argmin(np.stack([r.cost_common for r in all_rows]), axis=0)
    best_positions = np.stack([r.positions_common for r in all_rows])[best_index, np.arange(n_common)]
    print(
        f"\nK = {n_anchors} anchors (flatness {anchor_flatness(anchors):.3f}); anchorplan on {n_problems:,} "
        f"problems, scipy and the comparison columns on the first {n_common:,}"
    )
    header = (
        f"{'method':<32} {'solves/s':>11} {'x scipy':>7} {'cpu solves/s':>12} {'x scipy':>7} "
        f"{'1st call s':>10} {'median |Δ| m':>12} "
        f"{'n>1e-3 m':>8} {'worse cost':>10} {'wrong basin':>11} {'converged':>9} {'RMSE m':>7} {'RMSE all':>8}"
    )
    print(header)
    print("-" * len(header))
    for row in all_rows:
        distance = np.linalg.norm(row.positions_common - scipy_positions, axis=1)
        worse = row.cost_common > best_cost * (1 + WORSE_RELATIVE) + WORSE_ABSOLUTE
        basin = worse & (np.linalg.norm(row.positions_common - best_positions, axis=1) > BASIN_DISTANCE)
        rmse = np.sqrt(np.mean(np.sum((row.positions_common - points_common) ** 2, axis=1)))
        rmse_all = "" if np.isnan(row.rmse_all) else f"{row.rmse_all:.3f}"
        print(
            f"{row.label:<32} {row.rate:>11,.0f} {row.rate / scipy_row.rate:>7,.0f} {row.cpu_rate:>12,.0f} "
            f"{row.cpu_rate / scipy_row.cpu_rate:>7,.0f} {row.first_call:>10.2f} {np.median(distance):>12.1e} "
            f"{int(np.sum(distance > 1e-3)):>8d} {np.mean(worse):>10.2%} "
            f"{np.mean(basin):>11.2%} {row.converged:>9.2%} {rmse:>7.3f} {rmse_all:>8}"
        )


def load_baseline(revision: str):
    """``locate`` of the positioning package at git ``revision``, as a separate package."""
    root = Path(__file__).resolve().parent.parent
    folder = Path(tempfile.mkdtemp(prefix="anchorplan_baseline_"))
    package = folder / "anchorplan_baseline_positioning"
    package.mkdir()
    listing = subprocess.run(["git", "ls-tree", "--name-only", revision, "src/anchorplan/positioning/"],
                             cwd=root, check=True, capture_output=True, text=True).stdout.split()
    for path in listing:
        if path.endswith(".py"):
            text = subprocess.run(["git", "show", f"{revision}:{path}"], cwd=root, check=True,
                                  capture_output=True, text=True).stdout
            (package / Path(path).name).write_text(text.replace("anchorplan.positioning", package.name))
    sys.path.insert(0, str(folder))
    return importlib.import_module(package.name).locate


def alternate_times(first, second, repeats: int) -> tuple[float, float]:
    """Best wall-clock seconds of two functions, run in alternation (drift hits both alike)."""
    best_first = best_second = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        first()
        best_first = min(best_first, time.perf_counter() - start)
        start = time.perf_counter()
        second()
        best_second = min(best_second, time.perf_counter() - start)
    return best_first, best_second


def compare_with_baseline(baseline_locate, anchors, ranges, repeats: int) -> None:
    """Current / baseline throughput per method on the same problems (no NaN)."""
    for name, options in METHODS:
        label = name + ("  +multistart" if options.get("multistart") else "")
        baseline_locate(anchors, ranges[:64], name, **options)  # compile
        current, baseline = alternate_times(
            lambda: locate(anchors, ranges, name, **options),
            lambda: baseline_locate(anchors, ranges, name, **options),
            repeats,
        )
        print(f"  {label:<32} current / baseline throughput {baseline / current:6.3f}"
              f"  ({len(ranges) / current:,.0f} vs {len(ranges) / baseline:,.0f} solves/s)")


def compare_robust(anchors, ranges, repeats: int) -> None:
    """Robust variants' throughput as a fraction of plain LM's (same problems, alternating runs).

    Wall clock (what the ratio is), and process CPU seconds beside it (steadier on a shared machine)."""
    plain = lambda: locate(anchors, ranges, "levenberg-marquardt")  # noqa: E731
    for name, options in ROBUST:
        locate(anchors, ranges[:64], name, **options)  # compile
        best = {"robust": [np.inf, np.inf], "plain": [np.inf, np.inf]}
        for _ in range(repeats):
            for key, function in (("robust", lambda: locate(anchors, ranges, name, **options)), ("plain", plain)):
                cpu, wall = time.process_time(), time.perf_counter()
                function()
                best[key][0] = min(best[key][0], time.perf_counter() - wall)
                best[key][1] = min(best[key][1], time.process_time() - cpu)
        (robust_time, robust_cpu), (plain_time, plain_cpu) = best["robust"], best["plain"]
        label = name + "".join(f" {k}={v}" for k, v in options.items())
        print(f"  {label:<44} {len(ranges) / robust_time:>11,.0f} solves/s = {plain_time / robust_time:6.1%}"
              f" of plain LM ({len(ranges) / plain_time:,.0f}); process CPU {plain_cpu / robust_cpu:6.1%}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="small sizes, for a smoke test")
    parser.add_argument("--seed", type=int, default=2024, help="seed for anchors, tags and noise")
    parser.add_argument("--problems", type=int, help="problems per anchorplan solver (default 1e6, quick 2e4)")
    parser.add_argument("--scipy-problems", type=int, help="problems in the scipy loop (default 2000, quick 200)")
    parser.add_argument("--repeats", type=int, help="timing repeats, best kept (default 3, quick 1)")
    parser.add_argument("--against", metavar="REV", help="also time the positioning package at git revision REV")
    parser.add_argument("--robust", action="store_true", help="time the robust LM variants against plain LM")
    parser.add_argument("--only-ratios", action="store_true", help="skip the scipy comparison table")
    args = parser.parse_args()
    n_problems = args.problems or (20_000 if args.quick else 1_000_000)
    n_common = args.scipy_problems or (200 if args.quick else 2_000)
    repeats = args.repeats or (1 if args.quick else 3)
    print(
        f"anchorplan solver benchmark: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
        f"numba threads {numba.get_num_threads()}, seed {args.seed}"
    )
    print(
        "columns: |Δ| = distance to scipy's answer; worse cost = cost > best of all methods ·(1+1e-6) + 1e-9 m²;"
        " wrong basin = worse cost and > 1 cm from the best answer; RMSE to the true positions on the"
        " common problems, RMSE all on every problem; cpu solves/s = solves · threads / process CPU"
        " seconds (what an unshared machine would give); solves/s = wall clock, best of the repeats"
    )
    rng = np.random.default_rng(args.seed)
    baseline_locate = load_baseline(args.against) if args.against else None
    for n_anchors in ANCHOR_COUNTS:
        anchors, points, ranges = make_problems(n_anchors, n_problems, rng)
        if baseline_locate is not None:
            print(f"\nK = {n_anchors}: current code against {args.against} ({n_problems:,} problems, best of {repeats})")
            compare_with_baseline(baseline_locate, anchors, ranges, repeats)
        if args.robust:
            print(f"\nK = {n_anchors}: robust variants against plain LM ({n_problems:,} problems, best of {repeats})")
            compare_robust(anchors, ranges, repeats)
        if args.only_ratios:
            continue
        starts = initial_positions(anchors, ranges[:n_common])
        scipy_row, scipy_positions = run_scipy(anchors, ranges[:n_common], starts)
        rows = [run_method(name, options, anchors, ranges, points, n_common, repeats) for name, options in METHODS]
        report(n_anchors, anchors, rows, scipy_row, scipy_positions, points[:n_common], n_problems, n_common)


if __name__ == "__main__":
    main()
