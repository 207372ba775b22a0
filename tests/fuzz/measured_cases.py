"""Mutated inputs of ``anchorplan calibrate`` and ``anchorplan validate``, and the checks on their outcome.

Shared by ``test_fuzz_measured.py`` (a small seeded hypothesis run) and
``benchmarks/fuzz_measured.py`` (thousands of cases). A case is a folder of input files, a
command line, and what was injected; :func:`run_case` runs it in-process through typer's
``CliRunner`` and :func:`judge` says what went wrong, if anything:

* ``traceback`` — an exception escaped, or the exit code is neither 0 nor 2;
* ``not one line`` — exit 2 without exactly one ``error:`` line on stderr;
* ``names nothing`` — the error line names no file, option or field of the input;
* ``silent non-finite`` — exit 0 although a non-finite number was put where it is used
  (not counting ranges that ``--drop-invalid`` reported dropping);
* ``written after refusal`` — exit 2 and something under ``--out`` (or a staging folder beside it).
"""

from __future__ import annotations

import copy
import math
import random
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from typer.testing import CliRunner

HERE = Path(__file__).resolve().parent
TESTS = HERE.parent
sys.path.insert(0, str(TESTS / "validation"))

import validation_synthetic as synthetic  # noqa: E402

from anchorplan.frontends.cli import app  # noqa: E402
from anchorplan.validation import experiment_text  # noqa: E402

NON_FINITE = ("nan", "NaN", "inf", "-inf", "Infinity", "1e400")
BAD_CELLS = NON_FINITE + (
    "-1", "0", "-0", "0.0", "1e9", "1e308", "abc", "", " ", "[red]", "[/x]", "0x10", "True", "1,5", "µ",
    "9" * 40, "x" * 300, "1e-320", "3.0.1", "\"", "'",
)
BAD_VALUES: tuple[Any, ...] = (
    float("nan"), float("inf"), -float("inf"), 1e30, -1e30, -1, 0, 0.0, 2**63, 2**64, -(2**63), True, False,
    "10", "1e3", "abc", "[red]", "", [], {}, [1, 2], [[1, 2, 3]], None, "x" * 300, "µé", 1e-300, 0.5,
)
CALIBRATE_OPTIONS: tuple[tuple[str, ...], ...] = (
    ("--bins", "0,nan"), ("--bins", "0,5,3"), ("--bins", "0"), ("--bins", "1,2,3"), ("--bins", "0,2,4,8,1e9"),
    ("--bins", "0,inf"), ("--bins", "a,b"), ("--max-samples", "1000000000"), ("--max-samples", "0"),
    ("--max-samples", "30"), ("--seed", "-1"), ("--seed", "99999999999999999999999"), ("--seed", "3"),
    ("--outlier-threshold", "0"), ("--outlier-threshold", "nan"), ("--outlier-threshold", "1e-9"),
    ("--tolerance", "-1"), ("--tolerance", "inf"), ("--bias-tolerance", "nan"), ("--confidence", "1"),
    ("--confidence", "0.5"), ("--repeats-per-point", "0"), ("--repeats-per-point", "1000000000"),
    ("--subsets", "0"), ("--subsets", "100000"), ("--drop-invalid",), ("--drop-invalid",), ("--drop-invalid",),
)


@dataclass
class Case:
    """One fuzz case: files to write, the command line (``{dir}`` = the case folder), what was injected."""

    command: str
    files: dict[str, bytes]
    args: list[str]
    mutations: list[str] = field(default_factory=list)
    #: CSV file → its numeric columns the command uses → "range" (droppable) or "number".
    numeric_columns: dict[str, dict[str, str]] = field(default_factory=dict)
    #: Only inputs that calibration/ and validation/ handle themselves: no rich markup in values
    #: (the error printer's job), no byte-level damage to YAML files (the YAML reader's), no
    #: mutations inside the device model or the solver options (their models').
    own_only: bool = False

    def pool(self, values: tuple[Any, ...]) -> tuple[Any, ...]:
        """``values`` without markup-like strings when ``own_only``."""
        return tuple(v for v in values if not (self.own_only and isinstance(v, str) and "[" in v))

    @property
    def drop_invalid(self) -> bool:
        return "--drop-invalid" in self.args


@dataclass(frozen=True)
class Outcome:
    exit_code: int
    exception: BaseException | None
    stdout: str
    stderr: str
    written: list[str]


# ----------------------------------------------------------------------------- base inputs


def calibration_csv(rng: random.Random, conditions: bool, anchors: bool) -> list[list[str]]:
    """A small valid calibration table (header first): 4 distances × 2 anchors × 6 repeats per condition."""
    noise = np.random.default_rng(rng.randrange(2**32))
    rows = [["true_distance", "range"] + (["anchor"] if anchors else []) + (["condition"] if conditions else [])]
    for condition in (("LOS", "NLOS") if conditions else ("",)):
        for anchor in ("A1", "A2"):
            for d in (2.0, 4.0, 7.0, 11.0):
                for r in d + 0.05 + 0.01 * d + noise.normal(0.0, 0.03, 6):
                    rows.append([f"{d:g}", f"{r:.4f}"] + ([anchor] if anchors else []) + ([condition] if conditions else []))
    return rows


def _csv_bytes(rows: list[list[str]], newline: str = "\n") -> bytes:
    return (newline.join(",".join(row) for row in rows) + newline).encode("utf-8")


def _small_static(folder: Path) -> dict[str, Any]:
    synthetic.write_static(folder, epochs=4)
    data = yaml.safe_load((folder / "static.yaml").read_text())
    data["simulation"]["bias_realisations"] = 2
    return data


def _small_dynamic(folder: Path) -> dict[str, Any]:
    synthetic.write_dynamic(folder)
    data = yaml.safe_load((folder / "dynamic.yaml").read_text())
    data["simulation"]["bias_realisations"] = 2
    # A third of the run: fewer epochs to solve, every feature still there.
    lines = (folder / "ranges.csv").read_text().splitlines()
    (folder / "ranges.csv").write_text("\n".join(lines[:1] + lines[1::3]) + "\n")
    return data


def _small_bundled(name: str) -> dict[str, Any]:
    data = yaml.safe_load(experiment_text(name))
    data["simulation"].update({"bias_realisations": 2, "repeats": 3})
    if "dynamic" in data:
        data["dynamic"]["route"].update({"waypoint_repeats": 3, "sample_interval": 4.0})
        data["solver"] = "levenberg-marquardt"
    else:
        data["static"]["points"] = dict(list(data["static"]["points"].items())[:4])
        data["solver"] = "levenberg-marquardt"
    return data


def experiment_base(rng: random.Random, folder: Path) -> tuple[dict[str, Any], dict[str, bytes]]:
    """A small valid experiment (data) and the CSV files it names (name → bytes)."""
    folder.mkdir(parents=True, exist_ok=True)
    kind = rng.choice(("static", "static", "dynamic", "paper-static-validation", "paper-dynamic-validation"))
    if kind == "static":
        data = _small_static(folder)
        files = {"static.csv": (folder / "static.csv").read_bytes()}
    elif kind == "dynamic":
        data = _small_dynamic(folder)
        files = {name: (folder / name).read_bytes() for name in ("truth.csv", "ranges.csv")}
    else:
        data, files = _small_bundled(kind), {}
    for path in folder.iterdir():
        path.unlink()
    return data, files


# ----------------------------------------------------------------------------- mutations


def mutate_rows(rng: random.Random, rows: list[list[str]], case: Case) -> list[list[str]]:
    """One structural or cell mutation of a CSV table."""
    rows = [list(r) for r in rows]
    if not rows or not rows[0]:
        return rows
    header = rows[0]
    kind = rng.choice(("cell", "cell", "cell", "column-cells", "delete-row", "duplicate-row", "delete-column",
                       "duplicate-column", "rename-column", "short-row", "long-row", "blank-row", "header-only"))
    case.mutations.append(f"csv:{kind}")
    data_rows = len(rows) - 1
    if kind in ("cell", "column-cells") and data_rows:
        column = rng.randrange(len(header))
        value = rng.choice(case.pool(BAD_CELLS))
        targets = [rng.randrange(1, len(rows))] if kind == "cell" else list(range(1, len(rows)))
        for i in targets:
            if column < len(rows[i]):
                rows[i][column] = value if "," not in value else f'"{value}"'
        case.mutations.append(f"{header[column]}={value!r}")
    elif kind == "delete-row" and data_rows:
        del rows[rng.randrange(1, len(rows))]
    elif kind == "duplicate-row" and data_rows:
        i = rng.randrange(1, len(rows))
        rows.insert(i, list(rows[i]))
    elif kind == "delete-column":
        column = rng.randrange(len(header))
        rows = [r[:column] + r[column + 1:] for r in rows]
    elif kind == "duplicate-column":
        column = rng.randrange(len(header))
        rows = [r + [r[column] if i == 0 else rng.choice((r[column], "7"))] if column < len(r) else r for i, r in enumerate(rows)]
    elif kind == "rename-column":
        column = rng.randrange(len(header))
        rows[0][column] = rng.choice(case.pool(("Range", " range ", "true distance", "", "[red]", "anchor", header[column] + "\u00a0")))
    elif kind == "short-row" and data_rows:
        i = rng.randrange(1, len(rows))
        rows[i] = rows[i][:-1]
    elif kind == "long-row" and data_rows:
        rows[rng.randrange(1, len(rows))].append("extra")
    elif kind == "blank-row" and data_rows:
        rows.insert(rng.randrange(1, len(rows)), [""])
    elif kind == "header-only":
        rows = rows[:1]
    return rows


def encode(rng: random.Random, rows: list[list[str]], case: Case) -> bytes:
    """The table as bytes, sometimes re-encoded or damaged at the byte level."""
    kind = rng.choice(("utf-8",) * 8 + ("crlf", "bom", "latin-1", "binary", "empty", "truncated", "nul"))
    if kind != "utf-8":
        case.mutations.append(f"bytes:{kind}")
    if kind == "crlf":
        return _csv_bytes(rows, "\r\n")
    if kind == "bom":
        return b"\xef\xbb\xbf" + _csv_bytes(rows)
    if kind == "latin-1":
        text = _csv_bytes(rows).decode("utf-8")
        return ("# mesuré à 20 °C µ\n" if rng.random() < 0.3 else "").encode("latin-1") + text.replace("A1", "Aµ1").encode("latin-1", "replace")
    if kind == "binary":
        return bytes(rng.randrange(256) for _ in range(rng.randrange(1, 400)))
    if kind == "empty":
        return rng.choice((b"", b"\n", b"   \n\n"))
    if kind == "truncated":
        raw = _csv_bytes(rows)
        return raw[: rng.randrange(len(raw))]
    if kind == "nul":
        raw = bytearray(_csv_bytes(rows))
        raw[rng.randrange(len(raw))] = 0
        return bytes(raw)
    return _csv_bytes(rows)


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for key, value in node.items():
            out += _paths(value, prefix + (key,))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            out += _paths(value, prefix + (i,))
    return out


def _get(node: Any, path: tuple) -> Any:
    for part in path:
        node = node[part]
    return node


def _is_number_leaf(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def mutate_experiment(rng: random.Random, data: dict[str, Any], case: Case) -> dict[str, Any]:
    """One mutation of the experiment's data: a bad value, a deleted or unknown key, an id clash."""
    data = copy.deepcopy(data)
    paths = [p for p in _paths(data) if not (case.own_only and p[0] in ("device", "solver_options"))]
    kind = rng.choice(("value", "value", "value", "number", "number", "delete", "unknown-key", "id-clash"))
    case.mutations.append(f"yaml:{kind}")
    if kind in ("value", "number"):
        candidates = [p for p in paths if _is_number_leaf(_get(data, p))] if kind == "number" else paths
        path = rng.choice(candidates or paths)
        value = rng.choice(case.pool(BAD_VALUES) if kind == "value" else (float("nan"), float("inf"), -float("inf"), 1e30, -1.0, 0.0, 2**63))
        parent = _get(data, path[:-1])
        parent[path[-1]] = value
        case.mutations.append(f"{'.'.join(map(str, path))}={value!r}"[:120])
    elif kind == "delete":
        path = rng.choice(paths)
        parent = _get(data, path[:-1])
        if isinstance(parent, dict):
            del parent[path[-1]]
        else:
            parent.pop(path[-1])
        case.mutations.append(".".join(map(str, path)))
    elif kind == "unknown-key":
        dicts = [p for p in [()] + paths if isinstance(_get(data, p), dict)]
        _get(data, rng.choice(dicts))[rng.choice(case.pool(("typo_field", "seeed", "[red]")))] = 1
    else:
        anchors = data["anchors"] if isinstance(data.get("anchors"), dict) else {}
        if anchors:
            first = next(iter(anchors.values()))
            anchors["7"], anchors[7] = first, first
    return data


# ----------------------------------------------------------------------------- cases


def calibrate_case(rng: random.Random, own_only: bool = False) -> Case:
    """A mutated calibration CSV (and sometimes odd options)."""
    rows = calibration_csv(rng, conditions=rng.random() < 0.4, anchors=rng.random() < 0.8)
    case = Case("calibrate", {}, [], numeric_columns={"ranges.csv": {"true_distance": "number", "range": "range"}}, own_only=own_only)
    for _ in range(rng.choice((0, 1, 1, 1, 2, 3))):
        rows = mutate_rows(rng, rows, case)
    case.files["ranges.csv"] = encode(rng, rows, case)
    args = ["calibrate", "{dir}/ranges.csv", "--out", "{dir}/out/device.yaml", "--no-figures", "--subsets", "2"]
    for _ in range(rng.choice((0, 0, 1, 1, 2))):
        option = rng.choice(CALIBRATE_OPTIONS)
        args += list(option)
        case.mutations.append(" ".join(option))
    if rng.random() < 0.05:
        args[1] = rng.choice(("{dir}/missing.csv", "{dir}", "{dir}/out"))
        case.mutations.append(f"input {args[1]}")
    case.args = args
    return case


def validate_case(rng: random.Random, scratch: Path, own_only: bool = False) -> Case:
    """A mutated experiment file and, sometimes, a mutated measurement file it names."""
    data, files = experiment_base(rng, scratch)
    case = Case("validate", {}, [], numeric_columns={
        "static.csv": {"range": "range"}, "ranges.csv": {"range": "range", "time": "number"},
        "truth.csv": {c: "number" for c in ("time", "x", "y", "z")},
    }, own_only=own_only)
    for _ in range(rng.choice((0, 1, 1, 1, 2))):
        data = mutate_experiment(rng, data, case)
    if files and rng.random() < 0.5:
        name = rng.choice(sorted(files))
        rows = [line.split(",") for line in files[name].decode("utf-8").splitlines()]
        rows = mutate_rows(rng, rows, case)
        files[name] = encode(rng, rows, case)
    text = yaml.safe_dump(data, sort_keys=False, allow_unicode=True).encode("utf-8")
    roll = 1.0 if own_only else rng.random()
    if roll < 0.03:
        text, _ = text.decode("utf-8").replace("name:", "name: é").encode("latin-1", "replace"), case.mutations.append("yaml:latin-1")
    elif roll < 0.05:
        text, _ = bytes(rng.randrange(256) for _ in range(200)), case.mutations.append("yaml:binary")
    elif roll < 0.07:
        text, _ = text[: rng.randrange(len(text))], case.mutations.append("yaml:truncated")
    files["experiment.yaml"] = text
    case.files = files
    case.args = ["validate", "{dir}/experiment.yaml", "--out", "{dir}/out", "--no-figures"]
    if rng.random() < 0.3:
        case.args.append("--drop-invalid")
    return case


# ----------------------------------------------------------------------------- running and judging


def run_case(case: Case, folder: Path) -> Outcome:
    """Write the case's files into ``folder`` (empty) and run its command in-process."""
    folder.mkdir(parents=True, exist_ok=True)
    for name, raw in case.files.items():
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        (folder / name).write_bytes(raw)
    args = [a.replace("{dir}", str(folder)) for a in case.args]
    result = CliRunner().invoke(app, args, catch_exceptions=True)
    out = folder / "out"
    written = [str(p.relative_to(folder)) for p in out.rglob("*")] if out.is_dir() else []
    written += [p.name for p in folder.iterdir() if p.name.startswith(".")]  # staging folders left behind
    exception = result.exception if not isinstance(result.exception, SystemExit) else None
    return Outcome(result.exit_code, exception, result.stdout, result.stderr, written)


def _names_input(line: str, case: Case, folder: Path) -> bool:
    """Whether the error line names a file, option, column or field that the input has."""
    text = line.removeprefix("error:").strip()
    if any(name in text for name in case.files) or str(folder) in text:
        return True
    if any(arg.startswith("--") and arg in text for arg in case.args):
        return True
    if case.command == "validate":
        data = None
        try:
            data = yaml.safe_load(case.files["experiment.yaml"].decode("utf-8"))
        except Exception:  # the file does not parse: its errors name the file, checked above
            return False
        from anchorplan.validation import Experiment

        field_name = text.split(" = ")[0].split(":")[0].strip()
        first = field_name.split(".")[0]
        return first in (data or {}) or first in Experiment.model_fields or field_name == "(top level)"
    return False


def _non_finite(text: str) -> bool:
    try:
        return not math.isfinite(float(text))
    except ValueError:
        return False


def non_finite_inputs(case: Case) -> set[str]:
    """Kinds ("range", "number") of the non-finite numbers in the final input where the command uses them."""
    import csv
    import io

    found: set[str] = set()
    for name, columns in case.numeric_columns.items():
        if name not in case.files:
            continue
        try:
            rows = list(csv.reader(io.StringIO(case.files[name].decode("utf-8-sig"))))
        except (UnicodeDecodeError, csv.Error):
            continue
        if not rows:
            continue
        header = [h.strip() for h in rows[0]]
        for position, column in enumerate(header):
            if column in columns and any(len(r) > position and _non_finite(r[position]) for r in rows[1:]):
                found.add(columns[column])
    if "experiment.yaml" in case.files:
        try:
            data = yaml.safe_load(case.files["experiment.yaml"].decode("utf-8"))
        except Exception:  # does not parse: cannot have been accepted
            data = None
        for path in _paths(data):
            value = _get(data, path)
            if isinstance(value, float) and not math.isfinite(value) and path[0] != "description":
                found.add("number")
    return found


def judge(case: Case, outcome: Outcome, folder: Path) -> list[str]:
    """What went wrong (empty: the case passed)."""
    problems = []
    if outcome.exception is not None or outcome.exit_code not in (0, 2):
        problems.append(f"traceback: {type(outcome.exception).__name__}: {outcome.exception}"[:300])
        return problems
    if outcome.exit_code == 2:
        lines = [line for line in outcome.stderr.splitlines() if line.strip()]
        errors = [line for line in lines if line.startswith("error:")]
        if len(lines) != 1 or len(errors) != 1:
            problems.append(f"not one line: {lines[:3]!r}"[:300])
        elif not _names_input(errors[0], case, folder):
            problems.append(f"names nothing: {errors[0]}"[:300])
        if outcome.written:
            problems.append(f"written after refusal: {outcome.written[:5]}")
    else:
        kinds = non_finite_inputs(case)
        reported = case.drop_invalid and "--drop-invalid: dropped" in outcome.stdout
        if "number" in kinds or ("range" in kinds and not reported):
            problems.append(f"silent non-finite: {case.mutations}"[:300])
    return problems


def make_case(command: str, rng: random.Random, scratch: Path, *, own_only: bool = False) -> Case:
    """A fresh case of ``command`` (``"calibrate"`` or ``"validate"``); see :attr:`Case.own_only`."""
    if command == "calibrate":
        return calibrate_case(rng, own_only)
    return validate_case(rng, scratch, own_only)
