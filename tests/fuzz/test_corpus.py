"""Regression corpus: fuzz cases (and issue 11's examples) that once ended in a traceback or were
accepted silently. Each folder holds ``scenario.yaml`` (and ``device.yaml``) and a NOTE saying
what used to happen; every one must now keep the promise."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from fuzz_cases import Case, problems, run_case

CORPUS = Path(__file__).resolve().parent / "corpus"
CASES = sorted(p for p in CORPUS.iterdir() if p.is_dir())


def _load(folder: Path) -> Case:
    scenario = (folder / "scenario.yaml").read_bytes()
    device = (folder / "device.yaml").read_bytes() if (folder / "device.yaml").exists() else None
    try:
        data = yaml.safe_load(scenario.decode("utf-8"))
    except (UnicodeDecodeError, yaml.YAMLError):
        data = None
    text = scenario + (device or b"")
    non_finite = any(token in text for token in (b".nan", b".inf", b".NaN", b".Inf"))
    return Case(scenario, device, [folder.name], non_finite=non_finite, data=data)


def test_corpus_is_not_empty():
    assert len(CASES) >= 15


@pytest.mark.parametrize("folder", CASES, ids=[p.name for p in CASES])
def test_corpus_case_keeps_the_promise(folder, tmp_path):
    case = _load(folder)
    outcome = run_case(case, tmp_path)
    assert problems(case, outcome) == [], outcome.output[-500:]
    # Every corpus case is a bad input: none may succeed.
    assert outcome.exit_code == 2, outcome.output[-500:]
