"""Bad calibration input refused in one line by name; ``--drop-invalid`` counts what it drops."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from anchorplan._errors import InputError
from anchorplan.calibration import calibrate_device, draw_subset, read_range_measurements, sample_size_study
from anchorplan.calibration._invalid import MAX_PLAUSIBLE_RANGE, PLAUSIBLE_EXCESS, screen_ranges
from anchorplan.calibration._table import read_table
from anchorplan.frontends.cli import app

DISTANCES = (2.0, 4.0, 7.0)


def table_rows(exact: bool = False, seed: int = 3) -> list[str]:
    """Two anchors × 3 distances × 4 repeats, header first."""
    rng = np.random.default_rng(seed)
    rows = ["true_distance,range,anchor"]
    for anchor in ("A1", "A2"):
        for d in DISTANCES:
            for _ in range(4):
                rows.append(f"{d:g},{d if exact else d + 0.05 + rng.normal(0, 0.03):.4f},{anchor}")
    return rows


def write(path: Path, rows: list[str] | str | bytes) -> Path:
    if isinstance(rows, bytes):
        path.write_bytes(rows)
    else:
        path.write_text(rows if isinstance(rows, str) else "\n".join(rows) + "\n", encoding="utf-8")
    return path


def run_calibrate(tmp_path: Path, csv: Path, *options: str):
    out = tmp_path / "out" / "device.yaml"
    result = CliRunner().invoke(app, ["calibrate", str(csv), "--out", str(out), "--no-figures", "--subsets", "2", *options])
    return result, out


def assert_refused(result, out: Path, *fragments: str) -> None:
    assert result.exit_code == 2, result.output
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:"), lines
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    assert not out.parent.exists() or not any(out.parent.iterdir())
    assert not [p for p in out.parent.parent.iterdir() if p.name.startswith(".")]


@pytest.mark.parametrize(
    ("option", "value", "reason"),
    [
        ("--bins", "0,nan", "not a finite number"),
        ("--bins", "0,5,3", "increase strictly"),
        ("--outlier-threshold", "0", "> 0"),
        ("--outlier-threshold", "nan", "finite"),
        ("--seed", "-1", "0 … 18446744073709551615"),
        ("--tolerance", "-1", "> 0"),
        ("--bias-tolerance", "nan", "finite"),
        ("--confidence", "1", "between 0 and 1"),
        ("--subsets", "0", "1 … 10000"),
        ("--repeats-per-point", "0", "≥ 1"),
        ("--max-samples", "1000000000", "exceeds the 24 ranges"),
    ],
)
def test_every_bad_option_is_refused_by_name(tmp_path, option, value, reason):
    csv = write(tmp_path / "ranges.csv", table_rows())
    result, out = run_calibrate(tmp_path, csv, option, value)
    assert_refused(result, out, f"{option} = ", reason)


def test_an_existing_directory_as_out_is_refused(tmp_path):
    csv = write(tmp_path / "ranges.csv", table_rows())
    (tmp_path / "results").mkdir()
    result = CliRunner().invoke(app, ["calibrate", str(csv), "--out", str(tmp_path / "results"), "--no-figures"])
    assert result.exit_code == 2 and "is a directory" in result.stderr
    assert list((tmp_path / "results").iterdir()) == []


def test_distances_and_ranges_beyond_the_plausible_span(tmp_path):
    rows = table_rows() + ["1000000000,1000000000.1,A1"]
    with pytest.raises(InputError) as info:
        read_range_measurements(write(tmp_path / "far.csv", rows))
    assert info.value.field == "row 26, column 'true_distance'" and "±1000" in info.value.reason
    rows = table_rows()
    rows[5] = "4,1e9,A1"
    with pytest.raises(InputError) as info:
        read_range_measurements(write(tmp_path / "huge.csv", rows))
    assert info.value.field == "row 6, column 'range'"
    assert "plausible span (at most 2 × true distance + 10 m = 18 m)" in info.value.reason


def test_exact_ranges_are_refused_not_divided_by_zero(tmp_path):
    csv = write(tmp_path / "exact.csv", table_rows(exact=True))
    result, out = run_calibrate(tmp_path, csv)
    assert_refused(result, out, "exact.csv", "column 'range'", "σ = 0 in every bin")


def test_a_column_named_twice_is_refused(tmp_path):
    rows = ["true_distance,range,range"] + [row.rsplit(",", 1)[0] + ",7" for row in table_rows()[1:]]
    with pytest.raises(InputError) as info:
        read_range_measurements(write(tmp_path / "twice.csv", rows))
    assert info.value.field == "column 'range'" and "columns 2 and 3" in info.value.reason


def test_a_zero_range_stops_with_its_row_and_column_without_the_flag(tmp_path):
    rows = table_rows()
    rows[3] = "2,0,A1"
    csv = write(tmp_path / "dropout.csv", rows)
    result, out = run_calibrate(tmp_path, csv)
    assert_refused(result, out, "dropout.csv", "row 4, column 'range' = 0.0", "must be > 0", "--drop-invalid")


def test_drop_invalid_counts_per_anchor_and_fits_the_rest(tmp_path):
    rows = table_rows()
    # Dropouts as real logs write them, and one of each other reason, at known anchors.
    bad = {3: "2,0,A1", 8: "4,0,A1", 14: "2,0,A2", 15: "2,nan,A2", 20: "7,,A2", 22: "7,1e9,A2"}
    for i, row in bad.items():
        rows[i] = row
    csv = write(tmp_path / "log.csv", rows)
    clean = write(tmp_path / "clean.csv", [row for i, row in enumerate(rows) if i not in bad])
    result, out = run_calibrate(tmp_path, csv, "--drop-invalid")
    assert result.exit_code == 0, result.output
    text = " ".join(result.stdout.split())
    assert "dropped 6 of 24 ranges" in text
    assert "A1: 2 (2 not positive); A2: 4 (1 not positive, 2 not a number, 1 implausible)" in text
    report = yaml.safe_load(out.read_text())["calibration"]["invalid_ranges"]
    assert report["dropped"] == 6 and report["of"] == 24
    assert report["by_anchor"] == {"A1": {"not positive": 2}, "A2": {"not positive": 1, "not a number": 2, "implausible": 1}}
    assert report["by_reason"] == {"not a number": 2, "not positive": 3, "implausible": 1}
    # The rest is fitted exactly as the file without those rows.
    dropped, reference = calibrate_device(read_range_measurements(csv, drop_invalid=True)), calibrate_device(clean)
    for name in ("bias_offset", "bias_scale", "accuracy"):
        assert getattr(dropped.fits["all"], name) == getattr(reference.fits["all"], name)
    assert np.array_equal(dropped.fits["all"].sigma, reference.fits["all"].sigma)


def test_the_plausible_span_rule_by_hand(tmp_path):
    d = 3.0
    limit = 2 * d + PLAUSIBLE_EXCESS  # 16 m
    cells = ["nan", "", "abc", "0", "-1", "inf", f"{limit}", f"{limit + 1e-9}", f"{MAX_PLAUSIBLE_RANGE + 1}", "3.1"]
    path = write(tmp_path / "r.csv", ["true_distance,range"] + [f"{d},{c}" for c in cells])
    table = read_table(path, ("true_distance", "range"))
    values, keep, dropped = screen_ranges(table, "range", str(path), drop_invalid=True, true_distance=np.full(len(cells), d))
    assert keep.tolist() == [False] * 6 + [True, False, False, True]
    assert dropped.reason.tolist() == ["not a number"] * 3 + ["not positive"] * 2 + ["implausible"] * 3
    assert dropped.row.tolist() == [2, 3, 4, 5, 6, 7, 9, 10]
    assert values[6] == limit and np.isnan(values[0])


@pytest.mark.parametrize(
    ("content", "reason"),
    [
        (bytes(range(256)), "NUL byte at byte 0"),
        ("true_distance,range\n2,2.1\n# 20 °C\n".encode("latin-1"), "not UTF-8 text (byte 0xb0 at byte 31)"),
        (b"", "is empty"),
        (b"  \n\n", "is empty"),
    ],
)
def test_unreadable_files_in_one_line(tmp_path, content, reason):
    csv = write(tmp_path / "ranges.csv", content)
    result, out = run_calibrate(tmp_path, csv)
    assert_refused(result, out, "ranges.csv", reason)


def test_a_directory_or_a_missing_file(tmp_path):
    (tmp_path / "folder.csv").mkdir()
    for path, reason in ((tmp_path / "folder.csv", "is a directory"), (tmp_path / "none.csv", "no such file")):
        with pytest.raises(InputError) as info:
            read_range_measurements(path)
        assert info.value.field == "file" and info.value.reason.startswith(reason)


def test_byte_order_mark_crlf_and_short_rows(tmp_path):
    rows = table_rows()
    bom = write(tmp_path / "bom.csv", b"\xef\xbb\xbf" + "\r\n".join(rows).encode() + b"\r\n")
    assert read_range_measurements(bom).size == 24
    rows[4] = "2,2.05"
    with pytest.raises(InputError) as info:
        read_range_measurements(write(tmp_path / "short.csv", rows))
    assert (info.value.field, info.value.reason) == ("row 5, column 'anchor'", "is empty")


def test_a_huge_subset_draws_the_same_rows_without_the_huge_table():
    # 3 points of 5, 7, 4 ranges: N = 21 takes bursts of 21 // 3 = 7, the largest point's size,
    # so every row; N = 10⁹ must give the same rows (not a 3 × 3·10⁸ index table).
    groups = np.repeat([0, 1, 2], [5, 7, 4])
    for n in (21, 10**9):
        rows = draw_subset(groups, n, 2, np.random.default_rng(0))
        assert rows.tolist() == list(range(16))


def test_study_parameters_are_checked_before_any_refit(tmp_path):
    reference = calibrate_device(write(tmp_path / "ok.csv", table_rows()))
    for name, kwargs in (("n_subsets", {"n_subsets": 0}), ("tolerance", {"tolerance": float("inf")}),
                         ("coverage", {"coverage": 0.0}), ("seed", {"seed": -3})):
        with pytest.raises(InputError) as info:
            sample_size_study(reference, **kwargs)
        assert info.value.field == name
