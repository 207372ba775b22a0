"""Long fuzz run of scenario and device files through ``anchorplan design`` (run before a release).

Usage::

    PYTHONPATH=src python benchmarks/fuzz.py [--cases 10000] [--start 0] [--jobs 2]

Case ``i`` is drawn by the engine of ``tests/fuzz/fuzz_cases.py`` from ``random.Random(i)``, so a
reported case number is reproducible anywhere (``make_case(SeededChooser(i))``). Prints the
outcomes (exit codes) and the counts issue 11 asks to be zero: tracebacks, silent acceptances of
non-finite values, writes after a refusal, and other broken promises (several lines, a field not
in the input, another exit code), with the first few cases of each.
"""

from __future__ import annotations

import argparse
import collections
import multiprocessing
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "fuzz"))

from fuzz_cases import SeededChooser, make_case, problems, run_case  # noqa: E402


def _one(seed: int) -> tuple[int, int, list[str], list[str]]:
    case = make_case(SeededChooser(seed), device_only=seed % 4 == 3)
    with tempfile.TemporaryDirectory() as folder:
        outcome = run_case(case, Path(folder))
    return seed, outcome.exit_code, problems(case, outcome), case.what


def _kind(problem: str) -> str:
    for prefix, kind in (("traceback", "tracebacks"), ("silent", "silent acceptances of non-finite values"),
                         ("written", "writes after a refusal")):
        if problem.startswith(prefix):
            return kind
    return "other broken promises"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=10_000)
    parser.add_argument("--start", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=2)
    arguments = parser.parse_args()
    seeds = range(arguments.start, arguments.start + arguments.cases)
    started = time.perf_counter()
    # No warm-up here: a parent that has run the (OpenMP-threaded) kernels cannot fork workers.
    exits: collections.Counter[int] = collections.Counter()
    counts: collections.Counter[str] = collections.Counter()
    examples: dict[str, list[str]] = collections.defaultdict(list)
    with multiprocessing.get_context("fork").Pool(arguments.jobs) as pool:
        for done, (seed, exit_code, found, what) in enumerate(pool.imap_unordered(_one, seeds, chunksize=16), 1):
            exits[exit_code] += 1
            if done % 1000 == 0:
                print(f"{done} cases, {time.perf_counter() - started:.0f} s, problems so far: {sum(counts.values())}",
                      file=sys.stderr, flush=True)
            for problem in found:
                kind = _kind(problem)
                counts[kind] += 1
                if len(examples[kind]) < 5:
                    examples[kind].append(f"case {seed}: {'; '.join(what)} -> {problem[:240]}")
    elapsed = time.perf_counter() - started
    print(f"{arguments.cases} cases (seeds {seeds.start}..{seeds.stop - 1}) in {elapsed:.0f} s, {arguments.jobs} jobs")
    print("exit codes: " + ", ".join(f"{code}: {n}" for code, n in sorted(exits.items())))
    for kind in ("tracebacks", "silent acceptances of non-finite values", "writes after a refusal", "other broken promises"):
        print(f"{kind}: {counts[kind]}")
        for line in examples[kind]:
            print(f"  {line}")


if __name__ == "__main__":
    main()
