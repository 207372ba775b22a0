"""Fuzz cases for scenario and device files, and the check every case must pass.

A case is a scenario file (and possibly a device file beside it) made from a small base
scenario by one or two mutations: a key deleted, a value replaced by one of the wrong type,
negative, zero, NaN, inf, huge, an empty list, a long or non-ASCII string, wrong nesting; or
the file itself made binary, Latin-1, truncated, given a duplicated key. Structure-aware cases
set a field taken from the models' own schema (present in the base or not) to such a value.

The engine draws through a ``Chooser`` (``choice(options)``, ``integer(low, high)``), so the same
code serves hypothesis in the tests (``data.draw``) and a seeded ``random.Random`` in
``benchmarks/fuzz.py``.

:func:`run_case` runs one case through ``anchorplan design FILE --out DIR --no-figures``
in-process and says what happened; :func:`problems` lists what breaks the promise: "success,
or exit 2 with one line naming a field (or file / line) of the input and the reason; nothing
written to --out, no partial folder left".
"""

from __future__ import annotations

import copy
import math
import re
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import yaml
from pydantic import BaseModel
from typer.testing import CliRunner

from anchorplan.frontends.cli import app
from anchorplan.models import DeviceModel, Scenario
from anchorplan.pipeline import _limits

#: Small bases: every accepted case runs in a fraction of a second.
SMALL_OFFICE = {
    "name": "small-office",
    "description": "Open-plan office (the bundled example, made small).",
    "domain": {"size": [10.0, 8.0, 3.0]},
    "tag_region": {"minimum": [0.5, 0.5, 0.5], "maximum": [9.5, 7.5, 2.0], "counts": [3, 2, 2], "layout": "inclusive"},
    "anchor_places": {"areas": [
        {"plane": "y-min", "extent": {"z": [1.0, 2.8]}, "spacing": 2.0},
        {"plane": "x-max", "extent": {"z": [1.0, 2.8]}, "spacing": 2.0},
        {"plane": "y-max", "extent": {"z": [1.0, 2.8]}, "spacing": 2.0},
        {"plane": "x-min", "extent": {"z": [1.0, 2.8]}, "spacing": 2.0},
    ]},
    "arrangements": [
        {"strategy": "even-fill"},
        {"strategy": "explicit", "label": "corners-first", "options": {"layouts": {
            4: [[0, 0, 2.8], [10, 0, 1.0], [10, 8, 2.8], [0, 8, 1.0]],
            5: [[0, 0, 2.8], [10, 0, 1.0], [10, 8, 2.8], [0, 8, 1.0], [5, 0, 2.0]],
        }}},
    ],
    "anchors": {"minimum": 4, "maximum": 5},
    "target": {"error_thresholds": [0.3], "coverage": 0.9},
    "devices": ["decawave-trek1000", "ubisense"],
    "simulation": {"repeats": [3], "fusion": ["mean-position"], "solvers": ["levenberg-marquardt"]},
    "seed": 20240614,
}

PAPER_CASE_STUDY = {
    "name": "paper-case-study",
    "description": "The paper's Section V, made small.",
    "domain": {"size": [15.0, 15.0, 3.0]},
    "tag_region": {"counts": [3, 2, 2], "layout": "cell-centres"},
    "arrangements": [
        {"strategy": "configuration-1", "options": {"heights": [0.75, 2.25]}},
        {"strategy": "configuration-2", "options": {"centre_heights": [2.25, 0.75, 2.25, 0.75], "corner_heights": [0.0, 3.0]}},
    ],
    "anchors": {"minimum": 4, "maximum": 5},
    "target": {"error_thresholds": [0.6], "coverage": 0.9, "cdf_thresholds": [0.1, 0.3, 0.6, 1.0], "confidence_limits": "greenwood"},
    "devices": ["bespoon"],
    "simulation": {"repeats": [2], "fusion": ["mean-position"], "solvers": ["nelder-mead"], "bias_mode": "per-pair",
                   "start": "linear", "bounded": False},
    "seed": 20230915,
}

#: Every other field filled in, so mutations reach them too; the device comes from a file.
EVERYTHING = {
    "name": "everything",
    "domain": {"size": [8.0, 6.0, 3.0], "origin": [0.0, 0.0, 0.0]},
    "tag_region": {"minimum": [1.0, 1.0, 0.5], "maximum": [7.0, 5.0, 2.0], "spacing": 1.5, "layout": "cell-centres"},
    "anchor_places": {"areas": [{"plane": "ceiling", "counts": [3, 3]}, {"plane": "x-min", "extent": {"y": [0.0, 6.0], "z": [0.5, 2.5]}}],
                      "points": [[4.0, 0.0, 1.0]]},
    "arrangements": [{"strategy": "even-fill", "label": "fill", "options": {"planes": ["ceiling", "x-min", "point"]}}],
    "anchors": {"minimum": 4, "maximum": 4},
    "target": {"error_thresholds": [0.3, 0.5], "coverage": 0.8, "cdf_thresholds": [0.2, 0.4],
               "confidence_limits": "wilson", "confidence": 0.9},
    "devices": [{"file": "device.yaml"}],
    "simulation": {"repeats": [2, 3], "fusion": ["mean-range", "mean-position"], "solvers": ["levenberg-marquardt"],
                   "solver_options": {"levenberg-marquardt": {"multistart": True, "max_iterations": 40, "xtol": 1e-10}},
                   "bias_mode": "per-measurement", "start": "centroid", "bounded": True, "chunk_size": 500},
    "energy": {"objective": "energy", "anchor_energy": 0.001, "range_energy": 0.0005, "range_time": 0.003, "overhead_time": 0.0},
    "seed": 7,
}

DEVICE = {
    "name": "my-device",
    "description": "A calibrated device.",
    "accuracy": 0.1,
    "sigma_bin_edges": [0.0, 5.0, 10.0],
    "sigma": [0.03, 0.05],
    "bias_offset": 0.02,
    "bias_scale": 0.001,
    "source": "fuzz",
}

BASES: dict[str, dict] = {"small-office": SMALL_OFFICE, "paper-case-study": PAPER_CASE_STUDY, "everything": EVERYTHING}

NON_FINITE = (math.nan, math.inf, -math.inf)

#: Values of the wrong type or out of range; non-finite ones are marked for the silent-acceptance count.
NASTY: tuple[Any, ...] = (
    None, True, False, "10", "0.5", "", "x" * 5000, "Zürich ☃ 東京", "[red]", -1, 0, 1, -0.5, 0.0,
    1e-300, 1e300, 2**62, 2**64, -(2**63), 4611686018427387904, 10**400, math.nan, math.inf, -math.inf,
    [], [[]], [1], [1, 2], [1, 2, 3], [[1, 2, 3]], {}, {"a": 1}, [math.nan, 1.0, 1.0], ["10"], [True, False, True],
)

#: Values the limits and the run see as "absurd counts".
HUGE_COUNTS: tuple[Any, ...] = (10**9, 4611686018427387904, 2**64, [10**6, 10**6, 10**6], 1e-9)


class Chooser(Protocol):
    def choice(self, options: typing.Sequence[Any]) -> Any: ...
    def integer(self, low: int, high: int) -> int: ...


@dataclass
class Case:
    """One fuzz case: files to write, and what was done (for messages and the corpus)."""

    scenario: bytes
    device: bytes | None
    what: list[str] = field(default_factory=list)
    non_finite: bool = False
    data: Any = None


def dump(data: Any) -> bytes:
    """YAML text of ``data`` (non-finite floats as ``.nan`` / ``.inf``, as a user writes them)."""
    return yaml.safe_dump(data, allow_unicode=True, sort_keys=False).encode("utf-8")


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    found = [prefix] if prefix else []
    if isinstance(node, dict):
        for key, value in node.items():
            found += _paths(value, prefix + (key,))
    elif isinstance(node, list):
        for index, value in enumerate(node):
            found += _paths(value, prefix + (index,))
    return found


def schema_paths(model: type[BaseModel], prefix: tuple = ()) -> list[tuple]:
    """Every field path of a model, nested models included (lists as index 0)."""
    found = []
    for name, info in model.model_fields.items():
        path = prefix + (name,)
        found.append(path)
        nested = _nested(info.annotation)
        if nested is not None and nested is not DeviceModel:
            is_list = "tuple" in repr(info.annotation)
            found += schema_paths(nested, path + ((0,) if is_list else ()))
    return found


def _nested(annotation: Any) -> type[BaseModel] | None:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for argument in typing.get_args(annotation):
        found = _nested(argument)
        if found is not None:
            return found
    return None


SCENARIO_PATHS = schema_paths(Scenario)
DEVICE_PATHS = schema_paths(DeviceModel)


def _set(data: Any, path: tuple, value: Any) -> bool:
    """Set ``path`` in ``data`` to ``value``, creating missing mappings / lists on the way.

    False (and ``data`` unchanged) where the path cannot exist (an index past a list's end, a
    key under a scalar).
    """
    node = data
    for depth, key in enumerate(path[:-1]):
        if isinstance(node, dict):
            if key not in node:
                if any(isinstance(k, int) for k in path[depth + 1:]):
                    return False  # would need an element of a list that is not there
                node[key] = {}
            node = node[key]
        elif isinstance(node, list) and isinstance(key, int) and key < len(node):
            node = node[key]
        else:
            return False
    last = path[-1]
    if isinstance(node, dict):
        node[last] = value
        return True
    if isinstance(node, list) and isinstance(last, int) and last < len(node):
        node[last] = value
        return True
    return False


def _get(data: Any, path: tuple) -> Any:
    for key in path:
        data = data[key]
    return data


def _delete(data: Any, path: tuple) -> None:
    parent = _get(data, path[:-1]) if len(path) > 1 else data
    del parent[path[-1]]


def _contains_non_finite(value: Any) -> bool:
    if isinstance(value, float):
        return not math.isfinite(value)
    if isinstance(value, dict):
        return any(_contains_non_finite(v) for v in value.values())
    if isinstance(value, (list, tuple)):
        return any(_contains_non_finite(v) for v in value)
    return False


def _mutate_data(data: Any, pick: Chooser, paths_of_schema: list[tuple], case: Case, label: str) -> None:
    operation = pick.choice(["delete", "replace", "replace", "schema", "nest", "unnest", "huge", "unknown-key"])
    existing = _paths(data)
    if operation == "schema":
        path = pick.choice(paths_of_schema)
        value = pick.choice(NASTY + HUGE_COUNTS)
        if _set(data, path, copy.deepcopy(value)):
            case.what.append(f"{label}: schema {'.'.join(map(str, path))} = {value!r:.60}")
            case.non_finite |= _contains_non_finite(value)
        else:
            case.what.append(f"{label}: schema {'.'.join(map(str, path))} (not reachable, unchanged)")
        return
    if not existing:
        return
    path = pick.choice(existing)
    name = ".".join(map(str, path))
    if operation == "delete":
        _delete(data, path)
        case.what.append(f"{label}: delete {name}")
    elif operation == "replace":
        value = pick.choice(NASTY)
        _set(data, path, copy.deepcopy(value))
        case.what.append(f"{label}: {name} = {value!r:.60}")
        case.non_finite |= _contains_non_finite(value)
    elif operation == "huge":
        value = pick.choice(HUGE_COUNTS)
        _set(data, path, copy.deepcopy(value))
        case.what.append(f"{label}: {name} = {value!r:.60} (huge)")
    elif operation == "nest":
        _set(data, path, [copy.deepcopy(_get(data, path))])
        case.what.append(f"{label}: {name} wrapped in a list")
    elif operation == "unnest":
        value = _get(data, path)
        if isinstance(value, list) and value:
            _set(data, path, copy.deepcopy(value[0]))
        elif isinstance(value, dict) and value:
            _set(data, path, list(value.values()))
        case.what.append(f"{label}: {name} unnested")
    else:
        parent = path[:-1]
        target = _get(data, parent) if parent else data
        if isinstance(target, dict):
            target[pick.choice(["colour", "Name", "ü", "x" * 300])] = 1
            case.what.append(f"{label}: unknown key under {'.'.join(map(str, parent)) or 'top level'}")
        else:
            case.what.append(f"{label}: (no unknown key: {'.'.join(map(str, parent))} is not a mapping)")


def _mutate_bytes(text: bytes, pick: Chooser, case: Case, label: str) -> bytes:
    operation = pick.choice(["binary", "latin-1", "truncate", "nul", "duplicate-key", "empty", "bom", "bomb"])
    case.what.append(f"{label}: file {operation}")
    if operation == "binary":
        return bytes(pick.integer(0, 255) for _ in range(pick.integer(1, 64))) + b"\x00\xff"
    if operation == "latin-1":
        return text.replace(b"name: ", "name: Caf\u00e9 ".encode("latin-1"), 1) + "# \u00fc\n".encode("latin-1")
    if operation == "truncate":
        return text[: pick.integer(0, max(0, len(text) - 1))]
    if operation == "nul":
        position = pick.integer(0, len(text))
        return text[:position] + b"\x00" + text[position:]
    if operation == "duplicate-key":
        first = text.split(b"\n", 1)[0]
        return text + first + b"\n"
    if operation == "empty":
        return b"" if pick.integer(0, 1) else b"   \n\n"
    if operation == "bom":
        return "\ufeff".encode("utf-8") + text
    bomb = b'a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n'
    for level, previous in zip("bcdefghi", "abcdefgh"):
        bomb += f"{level}: &{level} [" .encode() + b",".join([f"*{previous}".encode()] * 9) + b"]\n"
    return text + bomb


def make_case(pick: Chooser, device_only: bool = False) -> Case:
    """Draw one case: a base, one or two data mutations (scenario or device), maybe a byte-level one.

    With ``device_only`` the scenario is the "everything" base unchanged and only its device file
    is mutated.
    """
    base_name = "everything" if device_only else pick.choice(list(BASES))
    scenario = copy.deepcopy(BASES[base_name])
    device = copy.deepcopy(DEVICE) if base_name == "everything" else None
    case = Case(b"", None, [f"base {base_name}"])
    for _ in range(pick.integer(1, 2)):
        if device is not None and (device_only or pick.integer(0, 2) == 0):
            _mutate_data(device, pick, DEVICE_PATHS, case, "device")
        else:
            _mutate_data(scenario, pick, SCENARIO_PATHS, case, "scenario")
    # what the files finally hold: a non-finite value that a later mutation deleted is not there
    case.non_finite = _contains_non_finite(scenario) or (device is not None and _contains_non_finite(device))
    case.data = scenario
    case.scenario = dump(scenario)
    case.device = dump(device) if device is not None else None
    if pick.integer(0, 9) == 0:
        if case.device is not None and (device_only or pick.integer(0, 1)):
            case.device = _mutate_bytes(case.device, pick, case, "device")
        else:
            case.scenario = _mutate_bytes(case.scenario, pick, case, "scenario")
    return case


class SeededChooser:
    """A :class:`Chooser` on ``random.Random(seed)``: case ``seed`` is the same on every machine."""

    def __init__(self, seed: int) -> None:
        import random

        self._random = random.Random(seed)

    def choice(self, options: typing.Sequence[Any]) -> Any:
        return self._random.choice(list(options))

    def integer(self, low: int, high: int) -> int:
        return self._random.randint(low, high)


@dataclass
class Outcome:
    exit_code: int
    output: str
    exception: BaseException | None
    written: list[str]


#: Budget of a fuzz run: larger (valid) scenarios are refused by the limits, as designed ones
#: beyond a documented limit are, so that accepted cases stay fast.
FUZZ_MAX_SOLVES = 20_000
FUZZ_MAX_COMBINATIONS = 64

_runner = CliRunner()


def run_case(case: Case, folder: Path) -> Outcome:
    """Write the case's files into ``folder/in`` and run ``design`` with ``--out folder/out/results``."""
    inputs, outputs = folder / "in", folder / "out"
    inputs.mkdir(parents=True)
    outputs.mkdir()
    scenario_file = inputs / "scenario.yaml"
    scenario_file.write_bytes(case.scenario)
    if case.device is not None:
        (inputs / "device.yaml").write_bytes(case.device)
    saved = _limits.MAX_SOLVES, _limits.MAX_COMBINATIONS
    _limits.MAX_SOLVES, _limits.MAX_COMBINATIONS = FUZZ_MAX_SOLVES, FUZZ_MAX_COMBINATIONS
    try:
        result = _runner.invoke(app, ["design", str(scenario_file), "--out", str(outputs / "results"), "--no-figures"])
    finally:
        _limits.MAX_SOLVES, _limits.MAX_COMBINATIONS = saved
    written = sorted(str(p.relative_to(outputs)) for p in outputs.rglob("*"))
    exception = result.exception if not isinstance(result.exception, SystemExit) else None
    return Outcome(result.exit_code, result.output, exception, written)


#: Names an error may give that are not keys of the scenario: the file itself, its YAML.
FILE_FIELDS = {"file", "yaml", "(top level)", "example scenario"}
_ERROR = re.compile(r"^error: (?:(?P<source>.+?\.yaml(?: \[[^\]]*\])?): )?(?P<field>\(top level\)|[^\s=:]+)")


def problems(case: Case, outcome: Outcome) -> list[str]:
    """What this outcome breaks of the promise; empty when it keeps it."""
    found = []
    if outcome.exception is not None:
        found.append(f"traceback: {type(outcome.exception).__name__}: {str(outcome.exception)[:200]}")
        return found
    if outcome.exit_code == 0:
        if case.non_finite:
            found.append("silent acceptance of a non-finite value")
        return found
    if outcome.exit_code != 2:
        found.append(f"exit code {outcome.exit_code}")
    if outcome.written:
        found.append(f"written after a refusal: {outcome.written[:3]}")
    lines = [line for line in outcome.output.splitlines() if line.strip() and not line.startswith("simulating")]
    if len(lines) != 1:
        found.append(f"{len(lines)} lines instead of one: {outcome.output[:300]!r}")
        return found
    if len(lines[0]) > 1000:
        found.append(f"an error line of {len(lines[0])} characters")
    match = _ERROR.match(lines[0])
    if match is None:
        found.append(f"not an error line: {lines[0][:200]!r}")
        return found
    root = re.split(r"[.\[]", match.group("field"))[0]
    keys = {str(k) for k in case.data} if isinstance(case.data, dict) else set()
    known = keys | FILE_FIELDS | set(Scenario.model_fields)
    # A long key is shown cut, with an ellipsis: its beginning must be a key of the input.
    if root not in known and not (root.endswith("…") and any(k.startswith(root[:-1]) for k in keys)):
        found.append(f"field {match.group('field')!r} is not in the input: {lines[0][:200]!r}")
    return found
