"""Crash safety of `anchorplan design`: kill it at seeded random moments and check what is left.

Each case runs `anchorplan design SCENARIO --out OUT --no-figures` in a child process and
stops it: a signal (SIGKILL, SIGTERM, SIGINT) at a random moment of the run, or SIGKILL
at a named fault point (ANCHORPLAN_FAULT, see anchorplan/_fault.py) inside a checkpoint
write or inside the final folder swap — both the atomic exchange and the portable way.
Half the cases start with an older results folder at OUT (another seed), half with none.
After the kill:

* OUT must be absent (no older folder) or a complete folder, old or new (file digests);
  on the portable way only, an absent OUT is allowed when the complete old folder waits
  beside it to be restored;
* the rerun (the same command) must succeed, its files byte-identical to an uninterrupted
  run's, with no hidden folder and no checkpoint folder left beside OUT.

    python benchmarks/crash_safety.py              # 24 random SIGKILLs + fault points + SIGTERM/SIGINT
    python benchmarks/crash_safety.py --kills 40 --seed 3
"""

from __future__ import annotations

import argparse
import hashlib
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import yaml

SRC = Path(__file__).resolve().parents[1] / "src"
CLI = "from anchorplan.frontends.cli import main; main()"
# the portable swap (what runs where renameat2 cannot exchange), forced in the child
PORTABLE = "import anchorplan.frontends.results as r; r._exchange = lambda a, b: False; " + CLI

#: A scenario with 12 checkpoint groups, a few seconds a run (tests/conftest.py TINY, larger).
SCENARIO = {
    "name": "crash",
    "domain": {"size": [8.0, 6.0, 3.0]},
    "tag_region": {"minimum": [1, 1, 0.5], "maximum": [7, 5, 2.0], "counts": [6, 5, 3], "layout": "inclusive"},
    "anchor_places": {"areas": [
        {"plane": plane, "extent": {"z": [0.5, 2.5]}, "spacing": 2.0} for plane in ("y-min", "x-max", "y-max", "x-min")
    ]},
    "arrangements": [{"strategy": "even-fill"}],
    "anchors": {"minimum": 4, "maximum": 6},
    "target": {"error_thresholds": [0.3], "coverage": 0.9},
    "devices": ["decawave-trek1000", "ubisense"],
    "simulation": {"repeats": [10, 200], "solvers": ["levenberg-marquardt"]},
    "seed": 11,
}


@dataclass(frozen=True)
class Case:
    """One interrupted run: a signal after ``delay`` seconds, or SIGKILL at ``fault``."""

    signal: int
    delay: float | None = None
    fault: str | None = None
    old_folder: bool = False
    portable: bool = False

    @property
    def moment(self) -> str:
        where = f"fault {self.fault}" if self.fault else f"t = {self.delay:.2f} s"
        return where + (" (portable swap)" if self.portable else "")


def command(scenario: Path, out: Path, portable: bool = False, *extra: str) -> list[str]:
    """The `design` command line, run with this checkout's code."""
    return [sys.executable, "-c", PORTABLE if portable else CLI, "design", str(scenario),
            "--out", str(out), "--no-figures", *extra]


def environment(fault: str | None = None) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, (str(SRC), env.get("PYTHONPATH"))))
    env.pop("ANCHORPLAN_FAULT", None)
    if fault:
        env["ANCHORPLAN_FAULT"] = fault
    return env


def _default_sigint() -> None:
    # a child of a shell job may inherit SIGINT ignored, and then Python never raises
    # KeyboardInterrupt: give it the default, as a terminal's foreground job has
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def run(argv: list[str], env: dict[str, str], delay: float | None = None,
        sig: int = signal.SIGKILL, timeout: float = 300.0) -> tuple[int, str]:
    """Run ``argv``; ``sig`` after ``delay`` seconds if it still runs. (returncode, stderr).

    The child is always reaped before this returns: a zombie still counts as a live owner
    of its staging folder.
    """
    child = subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                             preexec_fn=_default_sigint if os.name == "posix" else None)
    if delay is not None:
        try:
            child.wait(delay)
        except subprocess.TimeoutExpired:
            child.send_signal(sig)
    _, err = child.communicate(timeout=timeout)
    return child.returncode, err


def digests(folder: Path) -> dict[str, str] | None:
    """SHA-256 of every file under ``folder`` by relative path; None if it does not exist."""
    if not folder.is_dir():
        return None
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def leftovers(out: Path) -> list[str]:
    """Hidden entries and the checkpoint folder beside ``out``."""
    return sorted(p.name for p in out.parent.iterdir() if p.name.startswith(".") or p.name == out.name + ".partial")


def state(out: Path, old: dict | None, new: dict, portable: bool) -> tuple[str, bool]:
    """What the kill left at ``out`` and whether the guarantee holds."""
    found = digests(out)
    if found is None:
        if old is None:
            return "absent", True
        retired = [digests(p) for p in out.parent.iterdir() if p.name.startswith(f".{out.name}.old-")]
        if portable and old in retired:
            return "absent, old beside it", True
        return "ABSENT (old lost)", False
    if found == new:
        return "new", True
    if old is not None and found == old:
        return "old", True
    return "INCOMPLETE", False


def prepare(work: Path, scenario: dict = SCENARIO) -> dict:
    """Scenario file, an older results folder and the uninterrupted run's digests and time."""
    path = work / "scenario.yaml"
    path.write_text(yaml.safe_dump(scenario, sort_keys=False))
    older = work / "older"
    rc, err = run(command(path, older, False, "--seed", "1"), environment())
    assert rc == 0, err
    reference = work / "reference"
    started = time.perf_counter()
    rc, err = run(command(path, reference), environment())
    assert rc == 0, err
    return {"scenario": path, "older": older, "old": digests(older), "new": digests(reference),
            "seconds": time.perf_counter() - started}


def try_case(case: Case, work: Path, setup: dict) -> dict:
    """Interrupt one run, check what is left, rerun it and compare with the reference."""
    folder = Path(tempfile.mkdtemp(dir=work, prefix="case-"))
    out = folder / "out"
    if case.old_folder:
        shutil.copytree(setup["older"], out)
    old = setup["old"] if case.old_folder else None
    rc, err = run(command(setup["scenario"], out, case.portable), environment(case.fault),
                  delay=case.delay, sig=case.signal)
    left, safe = state(out, old, setup["new"], case.portable)
    # how far the run had come: checkpoint groups saved (0 while importing and checking input)
    saved = len(list(out.with_name(out.name + ".partial").glob("*/group-*[0-9].npz")))
    rerun_rc, rerun_err = run(command(setup["scenario"], out), environment())
    identical = rerun_rc == 0 and digests(out) == setup["new"]
    remains = leftovers(out)
    lines = [line for line in err.splitlines() if line.strip()]
    quiet = "Traceback" not in err and (case.signal != signal.SIGINT or len(lines) <= 1)
    shutil.rmtree(folder)
    return {"case": case, "rc": rc, "state": left, "saved": saved, "safe": safe, "identical": identical, "remains": remains,
            "quiet": quiet, "stderr": err, "rerun_stderr": rerun_err,
            "ok": safe and identical and not remains and quiet}


def cases(n_kills: int, seconds: float, seed: int) -> list[Case]:
    """``n_kills`` SIGKILLs at random moments, every fault point, and SIGTERM / SIGINT."""
    rng = random.Random(seed)
    # moments within the run's span (process start to files written), not after its end
    chosen = [Case(signal.SIGKILL, delay=rng.uniform(0.0, 0.85 * seconds), old_folder=i % 2 == 0)
              for i in range(n_kills)]
    chosen += [Case(signal.SIGKILL, fault=f"checkpoint:{k}", old_folder=i == 1) for i, k in enumerate((1, 7))]
    chosen += [Case(signal.SIGKILL, fault=f"swap:{k}", old_folder=True) for k in (1, 2, 3)]
    chosen += [Case(signal.SIGKILL, fault=f"swap:{k}", old_folder=True, portable=True) for k in (2, 3, 4)]
    for sig in (signal.SIGTERM, signal.SIGINT):
        chosen += [Case(sig, delay=rng.uniform(0.0, 0.85 * seconds), old_folder=i % 2 == 1) for i in range(3)]
    return chosen


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kills", type=int, default=24, help="SIGKILLs at random moments (default 24)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the moments")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="anchorplan-crash-") as name:
        work = Path(name)
        setup = prepare(work)
        print(f"uninterrupted run: {setup['seconds']:.2f} s (process start to files written); "
              f"{len(setup['new'])} files")
        print(f"{'moment':<32} {'signal':<8} {'--out before':<13} {'rc':>5} {'groups saved':>12}  "
              f"{'--out after the kill':<24} {'rerun identical':<16} leftovers")
        results = []
        for case in cases(args.kills, setup["seconds"], args.seed):
            outcome = try_case(case, work, setup)
            results.append(outcome)
            print(f"{case.moment:<32} {signal.Signals(case.signal).name:<8} "
                  f"{'old folder' if case.old_folder else 'none':<13} {outcome['rc']:>5} {outcome['saved']:>12}  "
                  f"{outcome['state']:<24} "
                  f"{'yes' if outcome['identical'] else 'NO':<16} {', '.join(outcome['remains']) or 'none'}"
                  + ("" if outcome["quiet"] else "  (traceback or several lines on stderr)")
                  + ("  (had finished before the signal)" if outcome["rc"] == 0 else ""))
        kills = [r for r in results if r["case"].signal == signal.SIGKILL and r["rc"] != 0]
        late = sum(r["rc"] == 0 for r in results)
        print(f"SIGKILL: {sum(r['ok'] for r in kills)} of {len(kills)} killed runs: --out complete (old or new), "
              f"rerun identical, nothing left beside it")
        print(f"all signals: {sum(r['ok'] for r in results)} of {len(results)} "
              f"({late} runs had finished before their signal)")
        failed = [r for r in results if not r["ok"]]
        for r in failed[:3]:
            print(f"--- {r['case'].moment}: stderr of the interrupted run / of the rerun\n{r['stderr']}\n{r['rerun_stderr']}")
        sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
