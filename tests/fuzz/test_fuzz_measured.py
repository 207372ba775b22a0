"""Fuzzing ``anchorplan calibrate`` and ``anchorplan validate``: never a traceback.

Each case (see ``measured_cases``) is a mutated calibration CSV or experiment file run through
the CLI in-process. It must end in success, or in exit 2 with one ``error:`` line naming a
file, option, row/column or field of the input and nothing written to ``--out``; a success
must not have taken a non-finite number silently. The hypothesis runs are seeded and small
(< 30 s together on 2 cores); ``benchmarks/fuzz_measured.py`` runs thousands of cases.

``corpus_measured.yaml`` keeps cases that once failed (a traceback, a silent acceptance or a
wrong message), each replayed with its expected exit code and message.
"""

from __future__ import annotations

import base64
import random
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

import measured_cases as cases

CORPUS = Path(__file__).resolve().parent / "corpus_measured.yaml"
FUZZ = settings(
    max_examples=100, deadline=None, derandomize=True, database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


def _check(case: cases.Case, folder: Path) -> None:
    outcome = cases.run_case(case, folder)
    problems = cases.judge(case, outcome, folder)
    assert not problems, (problems, case.mutations, case.args, outcome.stderr[-500:])


@seed(11)
@FUZZ
@given(chooser=st.randoms(use_true_random=False))
def test_fuzzed_calibration_csvs(tmp_path_factory, chooser: random.Random):
    folder = tmp_path_factory.mktemp("calibrate")
    _check(cases.make_case("calibrate", chooser, folder / "scratch", own_only=True), folder / "case")


@seed(12)
@settings(FUZZ, max_examples=80)
@given(chooser=st.randoms(use_true_random=False))
def test_fuzzed_experiments(tmp_path_factory, chooser: random.Random):
    folder = tmp_path_factory.mktemp("validate")
    _check(cases.make_case("validate", chooser, folder / "scratch", own_only=True), folder / "case")


def _corpus() -> list[dict]:
    return yaml.safe_load(CORPUS.read_text(encoding="utf-8"))["cases"]


@pytest.mark.parametrize("entry", _corpus(), ids=lambda entry: entry["id"])
def test_corpus_of_cases_that_once_failed(tmp_path, entry):
    files = {name: (base64.b64decode(text) if name.endswith(".b64") else text.encode("utf-8"))
             for name, text in entry["files"].items()}
    files = {name.removesuffix(".b64"): raw for name, raw in files.items()}
    case = cases.Case(entry["command"], files, entry["args"], numeric_columns=entry.get("numeric_columns", {}))
    outcome = cases.run_case(case, tmp_path)
    assert cases.judge(case, outcome, tmp_path) == [], outcome.stderr
    assert outcome.exit_code == entry["exit"], outcome.stdout[-800:] + outcome.stderr
    stream = outcome.stderr if entry["exit"] == 2 else outcome.stdout
    for expected in entry.get("expect", []):
        assert expected in " ".join(stream.split()), (expected, stream)
