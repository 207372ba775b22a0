"""End-to-end timing of the paper's case study and its report, and peak memory of a 100-million-solve sweep.

    python benchmarks/case_study.py                 # case study (fast solver, Nelder-Mead), report, sweep
    python benchmarks/case_study.py --quick         # smaller sweep (smoke test)
    python benchmarks/case_study.py --skip-sweep --skip-nelder-mead   # the report targets only

Each run is a separate process (``anchorplan design ...`` or a child Python), timed from
process start to files written; peak memory is the child's maximum resident set size.
Targets (issue 4): case study under 5 s with the fast solver; sweep of 1e8 solves under 1 GB.
Targets (issue 10): report.html built in < 1 s for the case study (in-process, best of 5, and
``anchorplan report DIR`` as a process); the whole fast-solver run, report included, < 2.5 s.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path


#: CPU seconds (user + system) of the last child and the processes it waited for: less sensitive
#: than wall time to other load on a shared machine.
LAST_CPU = [0.0]


def run_child(command: list[str], env: dict | None = None) -> tuple[float, float, str]:
    """Wall time [s], peak RSS [MiB] of that child alone, and its output (CPU seconds in LAST_CPU)."""
    start = time.perf_counter()
    with tempfile.TemporaryFile("w+") as output:
        child = subprocess.Popen(command, stdout=output, stderr=subprocess.STDOUT, text=True, env=env)
        _, status, usage = os.wait4(child.pid, 0)
        elapsed = time.perf_counter() - start
        child.returncode = os.waitstatus_to_exitcode(status)
        LAST_CPU[0] = usage.ru_utime + usage.ru_stime
        output.seek(0)
        text = output.read()
    if child.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed:\n{text}")
    return elapsed, usage.ru_maxrss / 1024.0, text  # ru_maxrss [KiB] on Linux


SWEEP = textwrap.dedent(
    """
    import resource, sys, time
    import anchorplan as ap
    n_tags = int(sys.argv[1])
    scenario = ap.Scenario.model_validate({
        "name": "sweep",
        "domain": {"size": [15.0, 15.0, 3.0]},
        "tag_region": {"counts": [n_tags // 100, 20, 5]},
        "anchors": {"minimum": 4, "maximum": 8},
        "devices": ["decawave-trek1000"],
        "simulation": {"repeats": [100], "solvers": ["levenberg-marquardt"]},
        "seed": 1,
    })
    start = time.perf_counter()
    result = ap.design(scenario)
    solves = int(result.combinations["n_solves"].sum())
    elapsed = time.perf_counter() - start
    print(f"{solves} {elapsed:.3f}")
    """
)


REPORT_BUILD = textwrap.dedent(
    """
    import sys, time
    from anchorplan.frontends.report import write_report
    times = []
    for _ in range(5):
        start = time.perf_counter()
        path = write_report(sys.argv[1])
        times.append(time.perf_counter() - start)
    print(f"{min(times):.3f} {sorted(times)[2]:.3f} {path.stat().st_size}")
    """
)


def report_timings(folder: Path) -> None:
    """Report build time in-process (best and median of 5) and as ``anchorplan report`` (a process)."""
    script = Path(tempfile.mkstemp(suffix=".py")[1])
    script.write_text(REPORT_BUILD)
    _, _, output = run_child([sys.executable, str(script), str(folder)])
    script.unlink()
    best, median, size = output.split()
    process, _, _ = run_child(["anchorplan", "report", str(folder)])
    print(f"\nreport.html of the case study: {int(size) / 1e6:.2f} MB (target < 8 MB); built in {float(best):.3f} s best, "
          f"{float(median):.3f} s median of 5 in one process (target < 1 s -> {'met' if float(best) < 1 else 'NOT met'}); "
          f"'anchorplan report DIR' process start to file written {process:.2f} s")


def compare_with_baseline(baseline_src: Path, tmp: Path, rounds: int = 2) -> None:
    """This checkout against ``baseline_src``, alternating runs so both see the same machine load."""
    design = [sys.executable, "-c", "from anchorplan.frontends.cli import main; main()", "design", "paper-case-study",
              "--solver", "levenberg-marquardt", "--no-resume"]
    here = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1] / "src"))
    there = dict(os.environ, PYTHONPATH=str(baseline_src.resolve()))
    run_child(design + ["--out", str(tmp / "baseline-warm")], env=there)  # its numba cache
    results: dict[tuple[str, str], list[tuple[float, float]]] = {}
    for _ in range(rounds):
        for flags in ([], ["--no-figures"]):
            for who, env in (("baseline", there), ("this", here)):
                elapsed, _, _ = run_child(design + flags + ["--out", str(tmp / f"{who}-{len(flags)}")], env=env)
                results.setdefault((who, " ".join(flags) or "figures"), []).append((elapsed, LAST_CPU[0]))
    print(f"\nagainst {baseline_src} (alternating, best of {rounds}; this checkout writes report.html, the baseline none):")
    print(f"{'run':<26}{'baseline wall / CPU [s]':>26}{'this wall / CPU [s]':>24}{'CPU ratio':>11}")
    for variant in ("figures", "--no-figures"):
        before, after = (min(results[(who, variant)]) for who in ("baseline", "this"))
        cpu_before, cpu_after = (min(c for _, c in results[(who, variant)]) for who in ("baseline", "this"))
        print(f"{variant:<26}{before[0]:>14.2f} / {cpu_before:<9.2f}{after[0]:>12.2f} / {cpu_after:<9.2f}{cpu_after / cpu_before:>9.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="a 1e7-solve sweep instead of 1e8")
    parser.add_argument("--skip-nelder-mead", action="store_true")
    parser.add_argument("--skip-sweep", action="store_true")
    parser.add_argument("--baseline-src", type=Path, help="a 'src' folder of another checkout (before the change): "
                        "its fast-solver runs are timed beside this one's, alternating, and compared")
    args = parser.parse_args()
    exe = ["anchorplan"]
    print(f"machine: {os.cpu_count()} CPUs; python {sys.version.split()[0]}")
    with tempfile.TemporaryDirectory() as tmp:
        warm, _, _ = run_child(exe + ["design", "paper-case-study", "--solver", "levenberg-marquardt",
                                      "--out", str(Path(tmp) / "warm"), "--seed", "1"])
        rows = []
        for solver in ["levenberg-marquardt"] + ([] if args.skip_nelder_mead else ["nelder-mead"]):
            elapsed, peak, _ = run_child(exe + ["design", "paper-case-study", "--solver", solver, "--out", str(Path(tmp) / solver)])
            rows.append((solver, elapsed, peak, LAST_CPU[0]))
        variants = {}
        for name, flags in (("--no-figures", ["--no-figures"]), ("--no-figures --no-report", ["--no-figures", "--no-report"])):
            variants[name] = run_child(exe + ["design", "paper-case-study", "--solver", "levenberg-marquardt", *flags,
                                              "--out", str(Path(tmp) / name.replace(" ", "_"))])[:2] + (LAST_CPU[0],)
        print(f"\npaper-case-study end to end (process start to files written; first, cache-warming run {warm:.1f} s):")
        print(f"{'solver':<44}{'time [s]':>10}{'CPU [s]':>9}{'peak RSS [MiB]':>16}")
        for solver, elapsed, peak, cpu in rows:
            print(f"{solver + ' (figures, report)':<44}{elapsed:>10.2f}{cpu:>9.2f}{peak:>16.0f}")
        for name, (elapsed, peak, cpu) in variants.items():
            print(f"{'levenberg-marquardt, ' + name:<44}{elapsed:>10.2f}{cpu:>9.2f}{peak:>16.0f}")
        if len(rows) == 2:
            print(f"Nelder-Mead / fast solver time ratio: {rows[1][1] / rows[0][1]:.1f}")
        report_only = variants["--no-figures"][0]
        print(f"target: < 5 s with the fast solver -> {'met' if rows[0][1] < 5 else 'NOT met'} with figures")
        print(f"target: < 2.5 s with the fast solver, report included -> {'met' if rows[0][1] < 2.5 else 'NOT met'} "
              f"with figures ({rows[0][1]:.2f} s), {'met' if report_only < 2.5 else 'NOT met'} without ({report_only:.2f} s)")
        report_timings(Path(tmp) / "levenberg-marquardt")
        if args.baseline_src:
            compare_with_baseline(args.baseline_src, Path(tmp))
    if args.skip_sweep:
        return
    n_tags = 20_000 if args.quick else 200_000
    script = Path(tempfile.mkstemp(suffix=".py")[1])
    script.write_text(SWEEP)
    elapsed, peak, output = run_child([sys.executable, str(script), str(n_tags)])
    script.unlink()
    solves, inside = output.split()
    print(f"\nsweep: {int(solves):,} solves (5 combinations x {n_tags:,} tag points x 100 repeats), "
          f"{float(inside):.1f} s in design(), {elapsed:.1f} s process; peak RSS {peak:.0f} MiB "
          f"(target < 1024 MiB for 1e8 solves -> {'met' if peak < 1024 else 'NOT met'})")


if __name__ == "__main__":
    main()
