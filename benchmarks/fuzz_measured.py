"""Fuzz ``anchorplan calibrate`` and ``anchorplan validate`` with thousands of mutated inputs.

    python benchmarks/fuzz_measured.py                 # 2 000 calibrate + 1 500 validate cases
    python benchmarks/fuzz_measured.py --cases 200     # quick: 200 of each
    python benchmarks/fuzz_measured.py --seed 3 --own-only

Cases come from ``tests/fuzz/measured_cases.py`` (mutated CSV rows, values, headers and bytes;
mutated experiment files from the bundled experiments and the synthetic test experiments; odd
options), each run in-process through the CLI. Printed per command: cases, exits 0 / 2, and the
counts of each failure class — tracebacks, refusals that are not one line, refusals naming
nothing in the input, silent acceptances of non-finite values, writes after a refusal —
each split into "ours" (calibration/, validation/, frontends/_cli_measure.py) and "elsewhere"
(the innermost anchorplan frame, or the mutated field, belongs to another part: the YAML
reader, the error printer, the device model). ``--own-only`` leaves out the mutations handled
elsewhere, as the CI test does.
"""

from __future__ import annotations

import argparse
import collections
import random
import shutil
import sys
import tempfile
import time
import traceback
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "tests" / "fuzz"))

import measured_cases as cases  # noqa: E402

OURS = ("anchorplan/calibration/", "anchorplan/validation/", "anchorplan/frontends/_cli_measure.py")
ELSEWHERE_FIELDS = ("device", "solver_options")


def _owner(case: cases.Case, outcome: cases.Outcome, problem: str) -> str:
    if outcome.exception is not None:
        frames = [f.filename for f in traceback.extract_tb(outcome.exception.__traceback__) if "anchorplan" in f.filename]
        innermost = frames[-1] if frames else ""
        return "ours" if any(part in innermost.replace("\\", "/") for part in OURS) else "elsewhere"
    if problem.startswith("silent non-finite") and any(
        m.split("=")[0].split(".")[0] in ELSEWHERE_FIELDS for m in case.mutations if "=" in m
    ):
        return "elsewhere"
    return "ours"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=None, help="cases per command (default 2 000 calibrate, 1 500 validate)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--own-only", action="store_true", help="only mutations that calibration/validation handle")
    parser.add_argument("--show", type=int, default=3, help="examples printed per failure class")
    args = parser.parse_args()
    counts = {"calibrate": args.cases or 2000, "validate": args.cases or 1500}
    root = Path(tempfile.mkdtemp(prefix="fuzz-measured-"))
    total_start = time.perf_counter()
    try:
        for command, n in counts.items():
            exits: collections.Counter = collections.Counter()
            problems: collections.Counter = collections.Counter()
            examples: dict[str, list[str]] = collections.defaultdict(list)
            start = time.perf_counter()
            for i in range(n):
                rng = random.Random(f"{args.seed}-{command}-{i}")
                folder = root / f"{command}-{i}"
                case = cases.make_case(command, rng, folder / "scratch", own_only=args.own_only)
                outcome = cases.run_case(case, folder / "case")
                exits[outcome.exit_code] += 1
                for problem in cases.judge(case, outcome, folder / "case"):
                    kind = problem.split(":")[0]
                    key = (kind, _owner(case, outcome, problem))
                    problems[key] += 1
                    if len(examples[key]) < args.show:
                        examples[key].append(f"case {i}: {problem[:200]} | {case.mutations} {case.args[5:]}")
                shutil.rmtree(folder, ignore_errors=True)
            seconds = time.perf_counter() - start
            print(f"{command}: {n} cases in {seconds:.0f} s ({1000 * seconds / n:.0f} ms/case); "
                  f"exit 0: {exits[0]}, exit 2: {exits[2]}, other: {n - exits[0] - exits[2]}")
            for kind in ("traceback", "not one line", "names nothing", "silent non-finite", "written after refusal"):
                ours, elsewhere = problems[(kind, "ours")], problems[(kind, "elsewhere")]
                print(f"  {kind:<22} ours {ours:>5}   elsewhere {elsewhere:>5}")
            for (kind, owner), lines in sorted(examples.items()):
                for line in lines:
                    print(f"    [{kind}, {owner}] {line}")
    finally:
        shutil.rmtree(root, ignore_errors=True)
    print(f"total {time.perf_counter() - total_start:.0f} s")


if __name__ == "__main__":
    main()
