"""End-to-end timing of the paper's case study and its report, and peak memory of a 100-million-solve sweep.

    python benchmarks/case_study.py                 # case study (fast solver, Nelder-Mead), report, sweep
    python benchmarks/case_study.py --quick         # smaller sweep (smoke test)
    python benchmarks/case_study.py --skip-sweep --skip-nelder-mead --baseline-ref 1ec929a   # issue 10's targets
    python benchmarks/case_study.py --skip-sweep --skip-nelder-mead --breakdown               # where the time goes

Each run is a separate process (``anchorplan design ...`` of this checkout), timed from
process start to files written, after one cache-warming run; every variant runs
``--repeats`` times and the best is reported (other load on a shared machine only ever adds
time), beside the load average while it ran. CPU is the child's user + system time with every
process it waited for (forked writers included); peak memory is its maximum resident set size.
With ``--baseline-src`` or ``--baseline-ref`` the fast-solver runs of another checkout
alternate with this one's in the same process, and the ratios this / baseline are printed.
Targets (issue 4): case study under 5 s with the fast solver; sweep of 1e8 solves under 1 GB.
Targets (issue 10): report.html built in < 1 s for the case study (in-process, best of 5, and
``anchorplan report DIR`` as a process); the whole fast-solver run, report included, < 2.5 s.
"""

from __future__ import annotations

import argparse
import os
import shutil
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


SRC = Path(__file__).resolve().parents[1] / "src"
CLI = "from anchorplan.frontends.cli import main; main()"


def checkout_env(src: Path) -> dict:
    """Environment whose ``python`` imports anchorplan from ``src`` (not the installed copy)."""
    return dict(os.environ, PYTHONPATH=str(src))


def design_command(*flags: str) -> list[str]:
    return [sys.executable, "-c", CLI, "design", "paper-case-study", *flags]


def load() -> str:
    """The 1-minute load average, for the figures it stands beside."""
    return f"{os.getloadavg()[0]:.1f}"


def best_of(command: list[str], env: dict, repeats: int, out: Path) -> tuple[float, float, float, str]:
    """Best wall [s], best CPU [s], peak RSS [MiB] over ``repeats`` runs, and the loads seen."""
    walls, cpus, peaks, loads = [], [], [], []
    for i in range(repeats):
        loads.append(load())
        elapsed, peak, _ = run_child(command + ["--out", str(out / f"run-{i}")], env=env)
        walls.append(elapsed)
        cpus.append(LAST_CPU[0])
        peaks.append(peak)
        shutil.rmtree(out / f"run-{i}", ignore_errors=True)
    return min(walls), min(cpus), max(peaks), f"{min(loads, key=float)}-{max(loads, key=float)}"


def report_timings(folder: Path) -> None:
    """Report build time in-process (best and median of 5) and as ``anchorplan report`` (a process)."""
    script = Path(tempfile.mkstemp(suffix=".py")[1])
    script.write_text(REPORT_BUILD)
    at = load()
    _, _, output = run_child([sys.executable, str(script), str(folder)], env=checkout_env(SRC))
    script.unlink()
    best, median, size = output.split()
    process, _, _ = run_child([sys.executable, "-c", CLI, "report", str(folder)], env=checkout_env(SRC))
    print(f"\nreport.html of the case study: {int(size) / 1e6:.2f} MB (target < 8 MB); built in {float(best):.3f} s best, "
          f"{float(median):.3f} s median of 5 in one process (target < 1 s -> {'met' if float(best) < 1 else 'NOT met'}); "
          f"'anchorplan report DIR' process start to file written {process:.2f} s (load {at})")


VARIANTS = (("figures, report", ()), ("--no-figures", ("--no-figures",)), ("--no-figures --no-report", ("--no-figures", "--no-report")))


def compare_with_baseline(baseline_src: Path, tmp: Path, repeats: int) -> None:
    """This checkout against ``baseline_src``, alternating runs so both see the same machine load."""
    fast = ("--solver", "levenberg-marquardt", "--no-resume")
    envs = {"baseline": checkout_env(baseline_src), "this": checkout_env(SRC)}
    run_child(design_command(*fast, "--out", str(tmp / "baseline-warm")), env=envs["baseline"])  # its numba cache
    results: dict[tuple[str, str], list[tuple[float, float]]] = {}
    loads = []
    for _ in range(repeats):
        for name, flags in VARIANTS[:2]:
            for who, env in envs.items():
                loads.append(float(load()))
                elapsed, _, _ = run_child(design_command(*fast, *flags, "--out", str(tmp / f"{who}-{len(flags)}")), env=env)
                results.setdefault((who, name), []).append((elapsed, LAST_CPU[0]))
    print(f"\nagainst {baseline_src} (alternating, best of {repeats}, load {min(loads):.1f}-{max(loads):.1f}):")
    print(f"{'run':<26}{'baseline wall / CPU [s]':>26}{'this wall / CPU [s]':>24}{'wall ratio':>12}{'CPU ratio':>11}")
    for name, _ in VARIANTS[:2]:
        wall = {who: min(w for w, _ in results[(who, name)]) for who in envs}
        cpu = {who: min(c for _, c in results[(who, name)]) for who in envs}
        print(f"{name:<26}{wall['baseline']:>14.2f} / {cpu['baseline']:<9.2f}{wall['this']:>12.2f} / {cpu['this']:<9.2f}"
              f"{wall['this'] / wall['baseline']:>10.2f}{cpu['this'] / cpu['baseline']:>11.2f}")


BREAKDOWN = textwrap.dedent(
    """
    import contextlib, importlib, os, resource, sys, time
    START = float(os.environ["BENCHMARK_START"])  # time.time() just before the parent started this process
    marks = [("", 0.0, 0.0, 0.0, 0.0)]
    def mark(name):
        children = resource.getrusage(resource.RUSAGE_CHILDREN)
        marks.append((name, time.time() - START, time.process_time(), time.thread_time(), children.ru_utime + children.ru_stime))
    def wrap(module, attr, before, after):
        mod = importlib.import_module(module)
        function = getattr(mod, attr)
        def timed(*args, **kwargs):
            mark(before)
            try:
                return function(*args, **kwargs)
            finally:
                mark(after)
        setattr(mod, attr, timed)
    mark("python started, site imported")
    import anchorplan.frontends.cli as cli
    import anchorplan.frontends._cli_design as command
    mark("command line modules imported (typer, rich)")
    heavy_imports = command.long_lived_imports
    @contextlib.contextmanager
    def marked_imports():
        # with figures, the warm writer was forked before typer (cli.main, _warm_writer.start_for)
        mark("typer imported, arguments parsed")
        with heavy_imports():
            yield
        mark("imports (pandas, numba, pydantic, anchorplan)")
        wrap("anchorplan.pipeline._design", "_check_solver_options", "scenario read and checked", "numba cache loaded (first kernel call)")
        wrap("anchorplan.pipeline._design", "assemble_result", "planned and simulated", "results assembled")
        results = importlib.import_module("anchorplan.frontends.results")
        side_by_side = results.side_by_side
        @contextlib.contextmanager
        def marked_side_by_side(tasks):
            with side_by_side(tasks):
                mark("writers started (comparisons, heat maps, figures)")
                yield
                mark("tables and report written (this process)")
            mark("writers waited for")
        results.side_by_side = marked_side_by_side
    command.long_lived_imports = marked_imports
    def report():
        mark("folder swapped in, summary printed")
        print("BREAKDOWN")
        for (_, w0, c0, t0, k0), (name, w, c, t, k) in zip(marks, marks[1:]):
            print(f"{name}|{w - w0:.3f}|{c - c0:.3f}|{t - t0:.3f}|{k - k0:.3f}")
    leave = getattr(cli, "leave", None)  # main() ends the process through cli.leave (since b56ffb5)
    if leave is not None:
        def marked_leave(code):
            report()
            leave(code)
        cli.leave = marked_leave
    try:
        cli.main()
    except SystemExit:
        pass
    report()
    """
)


def breakdown(flags: tuple[str, ...], tmp: Path, repeats: int) -> None:
    """Where a run's time goes: wall, process CPU and main-thread CPU per stage, best of ``repeats``.

    The stages are marked by wrapping a few functions of the design command in the child;
    "writers CPU" is that of the processes it forked, counted in the stage that waited for
    them (the warm writer's imports, done during the earlier stages, included). The best of each stage is taken separately, so the sum of
    the best is a little below the best total.
    """
    script = Path(tempfile.mkstemp(suffix=".py")[1])
    script.write_text(BREAKDOWN)
    rows: dict[str, list[tuple[float, float, float]]] = {}
    loads = []
    for i in range(repeats):
        loads.append(float(load()))
        env = dict(checkout_env(SRC), BENCHMARK_START=repr(time.time()))
        _, _, output = run_child([sys.executable, str(script), "design", "paper-case-study", "--solver", "levenberg-marquardt",
                                  "--no-resume", *flags, "--out", str(tmp / f"breakdown-{i}")], env=env)
        for line in output.split("BREAKDOWN", 1)[1].strip().splitlines():
            name, *values = line.split("|")
            rows.setdefault(name, []).append(tuple(float(v) for v in values))
    script.unlink()
    print(f"\nwhere the time goes, {' '.join(flags) or 'figures, report'} (best of {repeats} per stage, load {min(loads):.1f}-{max(loads):.1f}):")
    print(f"{'stage (ends when)':<48}{'wall [s]':>9}{'CPU [s]':>9}{'main thread CPU [s]':>21}{'writers CPU [s]':>17}")
    total = [0.0] * 4
    for name, values in rows.items():
        best = [min(v[k] for v in values) for k in range(4)]
        total = [a + b for a, b in zip(total, best)]
        print(f"{name:<48}{best[0]:>9.3f}{best[1]:>9.3f}{best[2]:>21.3f}{best[3]:>17.3f}")
    print(f"{'sum of the best':<48}{total[0]:>9.3f}{total[1]:>9.3f}{total[2]:>21.3f}{total[3]:>17.3f}")


def baseline_checkout(ref: str, tmp: Path) -> Path:
    """The ``src`` folder of commit ``ref`` of this repository, exported into ``tmp``."""
    root = Path(__file__).resolve().parents[1]
    target = tmp / "baseline-checkout"
    target.mkdir()
    archive = subprocess.run(["git", "-C", str(root), "archive", ref, "src"], check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(target)], input=archive, check=True)
    return target / "src"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="a 1e7-solve sweep instead of 1e8")
    parser.add_argument("--skip-nelder-mead", action="store_true")
    parser.add_argument("--skip-sweep", action="store_true")
    parser.add_argument("--repeats", type=int, default=5, help="runs of each variant; the best is reported (default 5)")
    parser.add_argument("--breakdown", action="store_true", help="also time the stages of a fast-solver run, with and without figures")
    baseline = parser.add_mutually_exclusive_group()
    baseline.add_argument("--baseline-src", type=Path, help="a 'src' folder of another checkout (before the change): "
                          "its fast-solver runs are timed beside this one's, alternating, and compared")
    baseline.add_argument("--baseline-ref", help="the same for a commit of this repository (exported with git archive)")
    args = parser.parse_args()
    env = checkout_env(SRC)
    print(f"machine: {os.cpu_count()} CPUs; python {sys.version.split()[0]}; anchorplan from {SRC}")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        warm, _, _ = run_child(design_command("--solver", "levenberg-marquardt", "--out", str(tmp / "warm"), "--seed", "1"), env=env)
        rows = []
        solvers = ["levenberg-marquardt"] + ([] if args.skip_nelder_mead else ["nelder-mead"])
        for solver in solvers:
            for name, flags in VARIANTS if solver == "levenberg-marquardt" else VARIANTS[:1]:
                rows.append((f"{solver}, {name}",) + best_of(design_command("--solver", solver, "--no-resume", *flags), env,
                                                               args.repeats, tmp))
        print(f"\npaper-case-study end to end (process start to files written, best of {args.repeats}; "
              f"first, cache-warming run {warm:.1f} s):")
        print(f"{'run':<50}{'time [s]':>9}{'CPU [s]':>9}{'peak RSS [MiB]':>16}{'load':>11}")
        for name, elapsed, cpu, peak, loads in rows:
            print(f"{name:<50}{elapsed:>9.2f}{cpu:>9.2f}{peak:>16.0f}{loads:>11}")
        if not args.skip_nelder_mead:
            print(f"Nelder-Mead / fast solver time ratio: {rows[3][1] / rows[0][1]:.1f}")
        figures, no_figures = rows[0][1], rows[1][1]
        print(f"target: < 5 s with the fast solver -> {'met' if figures < 5 else 'NOT met'} with figures")
        print(f"target: < 2.5 s with the fast solver, report included -> {'met' if figures < 2.5 else 'NOT met'} "
              f"with figures ({figures:.2f} s), {'met' if no_figures < 2.5 else 'NOT met'} without ({no_figures:.2f} s)")
        folder = tmp / "report-source"
        run_child(design_command("--solver", "levenberg-marquardt", "--no-resume", "--out", str(folder)), env=env)
        report_timings(folder)
        if args.breakdown:
            for flags in ((), ("--no-figures",)):
                breakdown(flags, tmp, args.repeats)
        source = args.baseline_src or (baseline_checkout(args.baseline_ref, tmp) if args.baseline_ref else None)
        if source is not None:
            compare_with_baseline(source, tmp, args.repeats)
    if args.skip_sweep:
        return
    n_tags = 20_000 if args.quick else 200_000
    script = Path(tempfile.mkstemp(suffix=".py")[1])
    script.write_text(SWEEP)
    elapsed, peak, output = run_child([sys.executable, str(script), str(n_tags)], env=env)
    script.unlink()
    solves, inside = output.split()
    print(f"\nsweep: {int(solves):,} solves (5 combinations x {n_tags:,} tag points x 100 repeats), "
          f"{float(inside):.1f} s in design(), {elapsed:.1f} s process; peak RSS {peak:.0f} MiB "
          f"(target < 1024 MiB for 1e8 solves -> {'met' if peak < 1024 else 'NOT met'})")


if __name__ == "__main__":
    main()
