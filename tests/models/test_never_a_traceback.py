"""Issue 11, one test per class of bad scenario / device input: one line naming the field, exit 2.

Each case goes through ``anchorplan design FILE --out DIR`` in-process; nothing may be written.
"""

from __future__ import annotations

import math
import time

import pytest
import yaml
from typer.testing import CliRunner

from anchorplan.frontends.cli import app
from anchorplan.pipeline._limits import MIN_TAG_POINTS

runner = CliRunner()


def _design(tmp_path, text: bytes | str, device: dict | None = None):
    scenario = tmp_path / "scenario.yaml"
    scenario.write_bytes(text.encode("utf-8") if isinstance(text, str) else text)
    if device is not None:
        (tmp_path / "device.yaml").write_text(yaml.safe_dump(device))
    out = tmp_path / "out" / "results"
    started = time.perf_counter()
    outcome = runner.invoke(app, ["design", str(scenario), "--out", str(out), "--no-figures"])
    elapsed = time.perf_counter() - started
    return outcome, out, elapsed


def _refused(outcome, out, *words: str) -> str:
    assert outcome.exception is None or isinstance(outcome.exception, SystemExit), outcome.exception
    assert outcome.exit_code == 2, outcome.output
    lines = [line for line in outcome.output.splitlines() if line.strip() and not line.startswith("simulating")]
    assert len(lines) == 1, outcome.output
    message = lines[0]
    for word in words:
        assert word in message, message
    assert not out.parent.exists() or not any(out.parent.iterdir())
    return message


def _with(tiny_data: dict, path: str, value) -> str:
    node = tiny_data
    keys = path.split(".")
    for key in keys[:-1]:
        node = node[int(key)] if isinstance(node, list) else node.setdefault(key, {})
    node[int(keys[-1]) if isinstance(node, list) else keys[-1]] = value
    return yaml.safe_dump(tiny_data)


# --- files that are not UTF-8 YAML ---------------------------------------------------------

@pytest.mark.parametrize("content, words", [
    (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", ["scenario.yaml", "binary file"]),
    ("name: Caf\u00e9\n".encode("latin-1"), ["scenario.yaml", "not UTF-8", "line 1"]),
    (b"", ["scenario.yaml", "is empty"]),
])
def test_file_that_is_not_utf8_yaml(tmp_path, content, words):
    outcome, out, _ = _design(tmp_path, content)
    _refused(outcome, out, *words)


def test_a_folder_or_a_missing_file(tmp_path):
    (tmp_path / "folder.yaml").mkdir()
    for name, words in (("folder.yaml", ["folder.yaml", "is a folder"]), ("missing.yaml", ["missing.yaml", "no such file"])):
        outcome = runner.invoke(app, ["design", str(tmp_path / name), "--out", str(tmp_path / "out")])
        _refused(outcome, tmp_path / "out" / "x", *words)


def test_duplicate_key_names_both_lines(tmp_path):
    text = "name: a\ndomain: {size: [8, 6, 3]}\nanchors: {maximum: 5}\nname: b\n"
    outcome, out, _ = _design(tmp_path, text)
    _refused(outcome, out, "duplicate key 'name'", "lines 1 and 4")


def test_alias_bomb_is_refused_fast(tmp_path, tiny_data):
    bomb = 'lol: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n'
    for level, previous in zip("bcdefghi", "abcdefgh"):
        bomb += f"{level}: &{level} [" + ",".join([f"*{previous}"] * 9) + "]\n"
    outcome, out, elapsed = _design(tmp_path, yaml.safe_dump(tiny_data) + bomb)
    _refused(outcome, out, "expands to more than")
    assert elapsed < 5.0


def test_huge_value_under_an_unknown_key_gives_a_short_line(tmp_path, tiny_data):
    tiny_data["colour"] = "x" * 1_000_000
    outcome, out, _ = _design(tmp_path, yaml.safe_dump(tiny_data))
    message = _refused(outcome, out, "colour", "unknown key", "…")
    assert len(message) < 400


# --- values: finite, not coerced, physically possible -------------------------------------

@pytest.mark.parametrize("path, value, words", [
    ("domain.size", [math.inf, 6.0, 3.0], ["domain.size.0", "finite number"]),
    ("anchor_places.areas.0.extent", {"z": [math.nan, 2.5]}, ["anchor_places.areas.0.extent.z.0", "finite number"]),
    ("energy", {"anchor_energy": math.inf}, ["energy.anchor_energy", "finite number"]),
    ("target.coverage", True, ["target.coverage", "valid number"]),
    ("simulation.repeats", ["10"], ["simulation.repeats.0", "valid integer"]),
    ("simulation.bounded", 1, ["simulation.bounded", "valid boolean"]),
    ("seed", 7.0, ["seed", "valid integer"]),
])
def test_values_must_be_finite_and_of_their_type(tmp_path, tiny_data, path, value, words):
    outcome, out, _ = _design(tmp_path, _with(tiny_data, path, value))
    _refused(outcome, out, *words)


DEVICE = {"name": "mine", "accuracy": 0.1, "sigma_bin_edges": [0.0, 5.0, 10.0], "sigma": [0.03, 0.05]}


@pytest.mark.parametrize("field, value, words", [
    ("accuracy", math.inf, ["devices[0]", "device.yaml", "accuracy", "finite number"]),
    ("bias_offset", -math.inf, ["devices[0]", "bias_offset", "finite number"]),
    ("bias_scale", -2.0, ["devices[0]", "bias_scale", "must be > -1", "negative"]),
    ("sigma", ["0.03", 0.05], ["devices[0]", "sigma.0", "valid number"]),
])
def test_device_file_values(tmp_path, tiny_data, field, value, words):
    tiny_data["devices"] = [{"file": "device.yaml"}]
    outcome, out, _ = _design(tmp_path, yaml.safe_dump(tiny_data), {**DEVICE, field: value})
    _refused(outcome, out, *words)


# --- option schemas --------------------------------------------------------------------------

FOUR = [[0, 0, 1], [8, 0, 2], [8, 6, 1], [0, 6, 2]]


@pytest.mark.parametrize("arrangement, words", [
    ({"strategy": "explicit", "options": {"layouts": {4: [[0, 0], *FOUR[1:]], 5: FOUR + [[4, 0, 1]]}}},
     ["arrangements[0].options.layouts.4.0"]),
    ({"strategy": "explicit", "options": {"layouts": {4: "corners", 5: FOUR + [[4, 0, 1]]}}},
     ["arrangements[0].options.layouts.4"]),
    ({"strategy": "explicit", "options": {"layouts": {}}}, ["arrangements[0].options.layouts", "at least 1"]),
    ({"strategy": "explicit", "options": {"layouts": {4: [FOUR], 5: FOUR + [[4, 0, 1]]}}},
     ["arrangements[0].options.layouts.4.0"]),
    ({"strategy": "explicit", "options": {"layout": {4: FOUR}}}, ["arrangements[0].options.layout", "unknown key"]),
    ({"strategy": "even-fill", "options": {"planes": []}}, ["arrangements[0].options.planes", "at least 1"]),
    ({"strategy": "even-fill", "options": {"planes": ["roof"]}}, ["arrangements[0].options.planes.0", "roof"]),
    ({"strategy": "configuration-1", "options": {"heights": [1.0]}}, ["arrangements[0].options.heights"]),
    ({"strategy": "configuration-1", "options": {"heights": "low"}}, ["arrangements[0].options.heights"]),
    ({"strategy": "configuration-2", "options": {"centre_heights": [[1, 2], 1, 2, 1]}}, ["arrangements[0].options.centre_heights.0"]),
    ({"strategy": "configuration-2", "options": {"corner_heights": [0.0, math.nan]}}, ["arrangements[0].options.corner_heights.1", "finite"]),
])
def test_strategy_options_refused_by_field_path(tmp_path, tiny_data, arrangement, words):
    tiny_data["arrangements"] = [arrangement]
    outcome, out, _ = _design(tmp_path, yaml.safe_dump(tiny_data))
    _refused(outcome, out, *words)


@pytest.mark.parametrize("options, words", [
    ({"max_iterations": 2**64}, ["simulation.solver_options.levenberg-marquardt.max_iterations", "less than or equal"]),
    ({"max_iterations": "50"}, ["max_iterations", "valid integer"]),
    ({"multistart": "yes"}, ["multistart", "valid boolean"]),
    ({"xtol": math.nan}, ["xtol", "finite number"]),
    ({"damping": 2}, ["simulation.solver_options.levenberg-marquardt.damping", "unknown key"]),
])
def test_solver_options_refused_by_field_path(tmp_path, tiny_data, options, words):
    tiny_data["simulation"]["solver_options"] = {"levenberg-marquardt": options}
    outcome, out, _ = _design(tmp_path, yaml.safe_dump(tiny_data))
    _refused(outcome, out, *words)


def test_huge_but_representable_iteration_budget_runs(tmp_path, tiny_data):
    tiny_data["simulation"]["solver_options"] = {"levenberg-marquardt": {"max_iterations": 2**62}}
    tiny_data["devices"] = ["decawave-trek1000"]
    outcome, out, _ = _design(tmp_path, yaml.safe_dump(tiny_data))
    assert outcome.exit_code == 0, outcome.output
    assert (out / "combinations.csv").is_file()


@pytest.mark.parametrize("plugin, words", [
    ("os:system", ["simulation.solvers[0]", "os:system", "breaks the solver contract", "callable as"]),
    ("builtins:sorted", ["simulation.solvers[0]", "builtins:sorted", "breaks the solver contract"]),
])
def test_plugin_solver_that_breaks_the_contract(tmp_path, tiny_data, plugin, words):
    tiny_data["simulation"]["solvers"] = [plugin]
    outcome, out, _ = _design(tmp_path, yaml.safe_dump(tiny_data))
    _refused(outcome, out, *words)


# --- resource limits ---------------------------------------------------------------------------

@pytest.mark.parametrize("path, value, words", [
    ("anchors.maximum", 4611686018427387904, ["anchors.maximum", "the limit is 1,000", "times too many"]),
    ("tag_region.counts", [10**6, 10**6, 10**6], ["tag_region.counts", "1e+18 tag points", "times too many"]),
    ("anchor_places.areas.0.spacing", 1e-9, ["anchor_places.areas[0].spacing", "candidate places"]),
    ("simulation.repeats", [10**9], ["simulation.repeats[0]", "repeats; the limit is 1,000,000"]),
])
def test_absurd_sizes_refused_before_work(tmp_path, tiny_data, path, value, words):
    outcome, out, elapsed = _design(tmp_path, _with(tiny_data, path, value))
    _refused(outcome, out, *words)
    assert elapsed < 5.0


def test_too_many_solves(tmp_path, tiny_data):
    tiny_data["tag_region"]["counts"] = [100, 100, 10]
    tiny_data["simulation"]["repeats"] = [1_000_000]
    outcome, out, elapsed = _design(tmp_path, yaml.safe_dump(tiny_data))
    _refused(outcome, out, "simulation.repeats", "4e+11 position solves", "the limit is 10,000,000,000", "40 times too many")
    assert elapsed < 5.0


def test_tiny_spacing_of_the_tag_region(tmp_path, tiny_data):
    tiny_data["tag_region"] = {"spacing": 1e-300}
    outcome, out, _ = _design(tmp_path, yaml.safe_dump(tiny_data))
    _refused(outcome, out, "tag_region.spacing", "tag points; the limit")


def test_one_tag_point_is_refused(tmp_path, tiny_data):
    tiny_data["tag_region"] = {"points": [[4.0, 3.0, 1.5]]}
    outcome, out, _ = _design(tmp_path, yaml.safe_dump(tiny_data))
    _refused(outcome, out, "tag_region.points", "1 tag point", f"at least {MIN_TAG_POINTS}")
