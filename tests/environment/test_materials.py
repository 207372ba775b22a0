"""The default materials follow their sources' formulas."""

from __future__ import annotations

import math

import pytest

from anchorplan.environment import DEFAULT_MATERIALS, Material, dielectric
from anchorplan.environment._materials import UWB_FREQUENCY_GHZ


def test_dielectric_follows_itu_p2040():
    # ε_r = a f^b, σ = c f^d; extra range (√ε_r − 1) L; attenuation 1636 σ / √ε_r dB/m
    f = 6.0
    material = dielectric("x", a=4.0, b=0.1, c=0.02, d=0.5, frequency=f)
    permittivity = 4.0 * f**0.1
    assert material.bias_per_metre == pytest.approx(math.sqrt(permittivity) - 1.0, rel=1e-15)
    assert material.attenuation_per_metre == pytest.approx(1636.0 * 0.02 * math.sqrt(f) / math.sqrt(permittivity), rel=1e-15)


def test_concrete_adds_about_13_cm_per_10_cm():
    # issue 9: "ITU-R P.2040 permittivities give … ≈ 13 cm per 10 cm of concrete"
    assert 0.1 * DEFAULT_MATERIALS["concrete"].bias_per_metre == pytest.approx(0.13, abs=0.005)


def test_measured_obstacles_are_the_util_figures():
    assert (DEFAULT_MATERIALS["wooden-shelf"].bias, DEFAULT_MATERIALS["wooden-shelf"].sigma) == (0.19, 0.14)
    assert (DEFAULT_MATERIALS["metal"].bias, DEFAULT_MATERIALS["metal"].sigma) == (0.38, 0.35)


def test_partition_is_two_boards():
    board = DEFAULT_MATERIALS["plasterboard"]
    partition = DEFAULT_MATERIALS["partition"]
    assert partition.bias == pytest.approx(0.025 * board.bias_per_metre) and partition.bias_per_metre == 0.0
    assert partition.attenuation == pytest.approx(0.025 * board.attenuation_per_metre)


def test_every_default_names_its_source_and_is_frozen():
    assert UWB_FREQUENCY_GHZ == pytest.approx(6.4896)
    for name, material in DEFAULT_MATERIALS.items():
        assert material.name == name and material.source
    with pytest.raises(TypeError):
        DEFAULT_MATERIALS["glass"] = Material(name="glass")  # type: ignore[index]


@pytest.mark.parametrize("first", ["anchorplan.environment", "anchorplan.environment._crossing", "anchorplan.models"])
def test_imports_in_any_order(first):
    # the scenario imports the environment, and the environment's materials the device model
    import subprocess
    import sys

    code = f"import {first}; import anchorplan.environment, anchorplan.models; print('ok')"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.stdout.strip() == "ok", done.stderr[-2000:]
