"""Serial vs a local process pool vs Dask on the paper's case study and a 1e8-solve sweep.

    python benchmarks/scale_out.py                 # case study (Nelder-Mead, Levenberg-Marquardt) + 1e8-solve sweep
    python benchmarks/scale_out.py --quick         # 1e7-solve sweep
    python benchmarks/scale_out.py --workers 4     # other worker count

One process, every executor on the same runs, in this order: serial (this process, numba on
all cores), ``processes`` (``--workers`` spawned processes, pool started per run as the CLI
does), ``dask`` with an embedded ``LocalCluster`` started per run (as ``--executor dask``
without ``--scheduler`` does), and ``dask`` on an already running ``LocalCluster`` (as on an
existing cluster: no start-up in the timing). Each run is ``ap.design(...)`` timed from call to
result; files are compared byte for byte (``combinations.csv``, ``errors.parquet``).

Columns:
    time        wall seconds of ``design()`` (planning, executor start-up, simulation, scoring)
    vs serial   time / serial time − 1 (the overhead of the executor against serial; negative: faster)
    compute     seconds the workers spent inside the pieces, summed
    overhead    time − compute / slots: start-up, shipping, scheduling, idle slots at the end
    per task    overhead / submissions
    efficiency  (compute / slots) / time: share of the slots' wall time spent computing
    speed-up    serial time / time
Target (issue 14): dask overhead ≤ 10 % of the serial time on the sweep.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import tempfile
import time
from pathlib import Path

import anchorplan as ap
from anchorplan.pipeline import DaskExecutor, ProcessExecutor, SerialExecutor

FILES = ("combinations.csv", "errors.parquet")


def sweep_scenario(n_tags: int) -> ap.Scenario:
    """The sweep of benchmarks/case_study.py: 5 layouts × n_tags points × 100 repeats, LM."""
    return ap.Scenario.model_validate({
        "name": "sweep",
        "domain": {"size": [15.0, 15.0, 3.0]},
        "tag_region": {"counts": [n_tags // 100, 20, 5]},
        "anchors": {"minimum": 4, "maximum": 8},
        "devices": ["decawave-trek1000"],
        "simulation": {"repeats": [100], "solvers": ["levenberg-marquardt"]},
        "seed": 1,
    })


def case_study(solver: str) -> ap.Scenario:
    scenario = ap.load_scenario("paper-case-study")
    data = scenario.model_dump()
    data["simulation"]["solvers"] = (solver,)
    return ap.Scenario.model_validate(data)


def timed(scenario: ap.Scenario, executor, folder: Path) -> tuple[float, dict[str, bytes], int]:
    started = time.perf_counter()
    result = ap.design(scenario, executor=executor)
    elapsed = time.perf_counter() - started
    ap.write_results(result, folder, figures=False)
    return elapsed, {name: (folder / name).read_bytes() for name in FILES}, int(result.combinations["n_solves"].sum())


def report(title: str, scenario: ap.Scenario, executors: list[tuple[str, object]], tmp: Path) -> dict[str, float]:
    n_tasks = len(ap.DesignChain().plan(scenario).tasks)
    rows, times, reference = [], {}, None
    for label, executor in executors:
        elapsed, files, solves = timed(scenario, executor, tmp / f"{title}-{label}".replace(" ", "_"))
        reference = reference or files
        stats = getattr(executor, "stats", None)
        times[label] = elapsed
        rows.append((label, elapsed, files == reference, stats))
    serial = times[executors[0][0]]
    print(f"\n{title}: {solves:,} solves in {n_tasks} tasks")
    print(f"{'executor':<28}{'time s':>8}{'vs serial':>11}{'compute s':>11}{'overhead s':>12}{'per task ms':>12}"
          f"{'submits':>9}{'efficiency':>11}{'speed-up':>10}  same files")
    for label, elapsed, same, stats in rows:
        if stats is None:
            line = f"{'':>11}{'':>12}{'':>12}{'':>9}{'':>11}"
        else:
            line = (f"{stats.compute_seconds:>11.2f}{stats.overhead_seconds:>12.2f}"
                    f"{1e3 * stats.overhead_seconds / max(1, stats.submissions):>12.1f}{stats.submissions:>9d}"
                    f"{stats.compute_seconds / max(1, stats.slots) / elapsed:>11.0%}")
        print(f"{label:<28}{elapsed:>8.2f}{elapsed / serial - 1:>+11.1%}{line}{serial / elapsed:>10.2f}  {'yes' if same else 'NO'}")
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="a 1e7-solve sweep instead of 1e8")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--skip-case-study", action="store_true")
    args = parser.parse_args()
    import distributed
    import numba

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"machine: {os.cpu_count()} CPUs, load average {load:.1f}; python {sys.version.split()[0]}, "
          f"numba {numba.__version__} ({numba.get_num_threads()} threads serial), distributed {distributed.__version__}; "
          f"{args.workers} workers")
    n = args.workers
    with tempfile.TemporaryDirectory() as folder, \
            distributed.LocalCluster(n_workers=n, threads_per_worker=1, host="127.0.0.1", dashboard_address="127.0.0.1:0",
                                     silence_logs=logging.ERROR) as cluster, \
            distributed.Client(cluster, set_as_default=False) as client:
        tmp = Path(folder)
        ap.design(case_study("levenberg-marquardt"))  # numba cache loaded here before the first timing

        def executors():
            return [("serial", SerialExecutor()), (f"processes x{n}", ProcessExecutor(n)),
                    (f"dask LocalCluster x{n} (new)", DaskExecutor(workers=n)),
                    (f"dask running cluster x{n}", DaskExecutor(client=client))]

        # the running cluster's workers load their kernels once, as on a long-lived cluster
        ap.design(case_study("levenberg-marquardt"), executor=DaskExecutor(client=client))
        if not args.skip_case_study:
            for solver in ("nelder-mead", "levenberg-marquardt"):
                report(f"paper-case-study --solver {solver}", case_study(solver), executors(), tmp)
        n_tags = 20_000 if args.quick else 200_000
        times = report(f"sweep (5 layouts x {n_tags:,} tag points x 100 repeats, LM)", sweep_scenario(n_tags), executors(), tmp)
    serial = times["serial"]
    for label in (f"dask LocalCluster x{n} (new)", f"dask running cluster x{n}"):
        overhead = times[label] / serial - 1
        print(f"target: {label} overhead ≤ 10 % of the serial time on the sweep: {overhead:+.1%} -> "
              f"{'met' if overhead <= 0.10 else 'NOT met'}")


if __name__ == "__main__":
    main()
