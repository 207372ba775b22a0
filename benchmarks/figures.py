"""CPU of every PNG of the case study, as the warm writer draws them (issue 10).

    python benchmarks/figures.py                      # this checkout, best of 3
    python benchmarks/figures.py --baseline-ref c8ae2b5 --repeats 5   # against a commit, alternating

One ``design`` of ``paper-case-study`` (Levenberg–Marquardt) in this process; then, per repeat,
each of the three writer groups (``write_comparisons``, ``write_heatmaps``,
``save_design_figures``) runs in a process forked from it with the collector off, as
:mod:`anchorplan.frontends._warm_writer` runs them. Per PNG: the process CPU from the previous
PNG written (building and drawing it, and the tables written before it) and the PNG encoding;
per group: its CPU in all. The best of ``--repeats`` is printed. With ``--baseline-src`` or
``--baseline-ref`` the same runs of another checkout (a child process with that ``src`` first on
``sys.path``) alternate with this one's, and the ratios this / baseline are printed.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from case_study import baseline_checkout  # noqa: E402  (this folder is on sys.path when run as a script)

ROOT = Path(__file__).resolve().parents[1]
GROUPS = (("anchorplan.frontends.comparisons", "write_comparisons", {"figures": True}),
          ("anchorplan.frontends._heatmap_figures", "write_heatmaps", {"figures": True}),
          ("anchorplan.frontends.figures", "save_design_figures", {}))


def measure(folder: Path) -> dict[str, float]:
    """CPU [s] per PNG (``name``, ``name (encode)``) and per group (``group: function``), one run."""
    import anchorplan.frontends._png as png
    from anchorplan.frontends.results import WriterTask
    from anchorplan.models import load_scenario
    from anchorplan.pipeline import design

    scenario = load_scenario("paper-case-study")
    data = scenario.model_dump()
    data["simulation"]["solvers"] = ("levenberg-marquardt",)
    result = design(type(scenario).model_validate(data))
    for module, _, _ in GROUPS:
        __import__(module)
    write_png = png.write_png
    times: dict[str, float] = {}
    for module, function, kwargs in GROUPS:
        read, write = os.pipe()
        pid = os.fork()
        if pid == 0:  # the writer
            os.close(read)
            gc.freeze()
            gc.disable()
            last = [time.process_time()]
            start = last[0]

            def timed_png(rgba, path, dpi):
                begin = time.process_time()
                written = write_png(rgba, path, dpi)
                end = time.process_time()
                times[Path(path).name] = begin - last[0]
                times[Path(path).name + " (encode)"] = end - begin
                last[0] = end
                return written

            png.write_png = timed_png
            target = folder / function
            target.mkdir(parents=True, exist_ok=True)
            WriterTask(module, function, (result, target), kwargs)()
            times[f"group: {function}"] = time.process_time() - start
            os.write(write, json.dumps(times).encode())
            os._exit(0)
        os.close(write)
        with os.fdopen(read, "rb") as pipe:
            times.update(json.loads(pipe.read()))
        os.waitpid(pid, 0)
    return times


def run_checkout(src: Path) -> dict[str, float]:
    """One :func:`measure` in a child process with ``src`` first on the path."""
    env = dict(os.environ, PYTHONPATH=str(src))
    out = subprocess.run([sys.executable, __file__, "--child"], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=3, help="runs of each checkout; the best is printed (default 3)")
    baseline = parser.add_mutually_exclusive_group()
    baseline.add_argument("--baseline-src", type=Path, help="a 'src' folder of another checkout")
    baseline.add_argument("--baseline-ref", help="a commit of this repository (exported with git archive)")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        with tempfile.TemporaryDirectory() as folder:
            print(json.dumps(measure(Path(folder))))
        return
    with tempfile.TemporaryDirectory() as tmp:
        checkouts = {"this": ROOT / "src"}
        if args.baseline_ref:
            checkouts = {"baseline": baseline_checkout(args.baseline_ref, Path(tmp)), **checkouts}
        elif args.baseline_src:
            checkouts = {"baseline": args.baseline_src.resolve(), **checkouts}
        runs: dict[str, list[dict[str, float]]] = {name: [] for name in checkouts}
        for name, src in checkouts.items():  # warms each checkout's numba cache
            run_checkout(src)
        loads = []
        for _ in range(args.repeats):
            for name, src in checkouts.items():
                loads.append(os.getloadavg()[0])
                runs[name].append(run_checkout(src))
    best = {name: {key: min(run.get(key, float("nan")) for run in values) for key in values[0]} for name, values in runs.items()}
    names = list(checkouts)
    print(f"CPU [s] per PNG and group, best of {args.repeats} (load {min(loads):.1f}-{max(loads):.1f}):")
    print(f"{'':<58}" + "".join(f"{name:>10}" for name in names) + ("     ratio" if len(names) == 2 else ""))
    keys = list(best["this"])
    keys.sort(key=lambda key: key.startswith("group"))  # the PNGs in the order drawn, then the groups
    for key in keys:
        values = [best[name].get(key, float("nan")) for name in names]
        ratio = f"{values[1] / values[0]:>10.2f}" if len(values) == 2 and values[0] > 0 else ""
        print(f"{key:<58}" + "".join(f"{v:>10.3f}" for v in values) + ratio)
    totals = [sum(v for k, v in best[name].items() if k.startswith("group")) for name in names]
    ratio = f"{totals[1] / totals[0]:>10.2f}" if len(totals) == 2 else ""
    print(f"{'all three groups':<58}" + "".join(f"{v:>10.3f}" for v in totals) + ratio)


if __name__ == "__main__":
    main()
