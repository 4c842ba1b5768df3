"""Measurement sets and their CSV files (acausal.diagnose.measurements)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from acausal.diagnose.measurements import (
    load_measurement_set,
    read_force_points,
    read_time_series,
)
from acausal.errors import AcausalError, InputDataError, MissingFileError, SchemaError
from acausal.procedures.force_velocity import write_force_velocity_csv

REPOSITORY = Path(__file__).resolve().parent.parent
PAPER_CASE2 = REPOSITORY / "assemblies" / "measurements" / "paper_case2"


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(text)
    return path


def time_series_text(rows: int = 5, replace=None) -> str:
    """A good record (comment, header, rows); ``replace={(row, column): text}`` spoils cells."""
    lines = ["# rig 858, 2 kHz", "time,displacement,force,acceleration"]
    for row in range(1, rows + 1):
        cells = {
            "time": f"{(row - 1) * 0.0005}",
            "displacement": f"{0.001 * row}",
            "force": f"{-285.0 + row}",
            "acceleration": "0.5",
        }
        for (bad_row, column), text in (replace or {}).items():
            if bad_row == row:
                cells[column] = text
        lines.append(",".join(cells.values()))
    return "\n".join(lines) + "\n"


# -- good files ---------------------------------------------------------------------------
def test_time_series_reads_columns_and_sample_rate(tmp_path):
    record = read_time_series(write(tmp_path, "fv.csv", time_series_text()))
    assert record.sample_rate == pytest.approx(2000.0)
    assert record.table["displacement"] == pytest.approx([0.001, 0.002, 0.003, 0.004, 0.005])
    assert record.table["force"][0] == -284.0
    assert list(record.table.lines) == [3, 4, 5, 6, 7]  # file lines, after comment and header


def test_force_points_round_trip_with_the_fv_procedure_csv(tmp_path):
    table = {
        "velocity": [0.13, 0.26, 1.57],
        "rebound": [118.83, 213.3, 1245.12],
        "compression": [303.66, 496.78, 1795.94],
    }
    path = tmp_path / "fv.csv"
    write_force_velocity_csv(table, path)
    points = read_force_points(path)
    for direction in ("rebound", "compression"):
        chosen = points.direction == direction
        assert list(points.velocity[chosen]) == table["velocity"]
        assert list(points.force[chosen]) == table[direction]  # repr: exact round trip
    assert points.std is None


def test_force_points_with_std_and_comments(tmp_path):
    path = write(
        tmp_path,
        "points.csv",
        "# Table 9\n\nvelocity,direction,force,std\n0.13,rebound,118.8,2.4\n",
    )
    points = read_force_points(path)
    assert points.std == pytest.approx([2.4])


# -- bad files: each error names the file, the line, the row and the column ---------------
BAD_TIME_SERIES = [
    # (spoilt cells, expected row, column, words in the message)
    ({(3, "force"): "nan"}, 3, "force", "not a finite number"),
    ({(2, "displacement"): "abc"}, 2, "displacement", "not a finite number"),
    ({(4, "time"): "0.0005"}, 4, "time", "does not increase"),
    ({(3, "time"): "0.0011"}, 3, "time", "sampling interval"),
    ({(5, "displacement"): "25.0"}, 5, "displacement", "written in mm?"),
]


@pytest.mark.parametrize("spoilt, row, column, words", BAD_TIME_SERIES)
def test_bad_time_series_names_file_row_and_column(tmp_path, spoilt, row, column, words):
    path = write(tmp_path, "record.csv", time_series_text(replace=spoilt))
    with pytest.raises(InputDataError) as caught:
        read_time_series(path)
    error = caught.value
    assert error.location.file == str(path)
    assert error.location.line == row + 2  # comment and header come first
    assert f"row {row}, column '{column}'" in str(error)
    assert words in str(error)
    assert "\n" not in str(error)


def test_pressure_in_bar_is_refused(tmp_path):
    text = "time,displacement,force,pressure_rebound\n0,0,0,30.1\n0.001,0,0,30.2\n0.002,0,0,30.0\n"
    with pytest.raises(InputDataError, match=r"row 2, column 'pressure_rebound'.*bar or MPa"):
        read_time_series(write(tmp_path, "p.csv", text))


@pytest.mark.parametrize(
    "text, line, words",
    [
        ("time,displacement\n0,0\n", 1, "missing column 'force'"),
        ("time,displacement,force,Force\n0,0,0,0\n", 1, "column 'Force' is unknown"),
        ("time,displacement,force\n", 1, "no data rows"),
        ("# only a comment\n", None, "no header"),
        ("time,displacement,force\n0,0,0\n0.1,0\n", 3, "row 2 has 2 fields, the header 3"),
    ],
)
def test_bad_headers_and_shapes(tmp_path, text, line, words):
    path = write(tmp_path, "record.csv", text)
    with pytest.raises(InputDataError, match=words) as caught:
        read_time_series(path)
    assert caught.value.location.file == str(path)
    assert caught.value.location.line == line


@pytest.mark.parametrize(
    "row_text, column, words",
    [
        ("0.13,rebound,-118.8", "force", "positive magnitude"),
        ("0.13,extension,118.8", "direction", "not a direction"),
        ("130,rebound,118.8", "velocity", "written in mm/s?"),
        ("0,rebound,118.8", "velocity", "must be positive"),
    ],
)
def test_bad_force_points(tmp_path, row_text, column, words):
    path = write(
        tmp_path, "points.csv", f"velocity,direction,force\n0.26,rebound,213\n{row_text}\n"
    )
    with pytest.raises(InputDataError, match=words) as caught:
        read_force_points(path)
    assert f"row 2, column '{column}'" in str(caught.value)
    assert caught.value.location.line == 3
    assert str(path) in str(caught.value)


# -- measurement.yaml -------------------------------------------------------------------
def write_set(folder: Path, tests: str, extra: str = "") -> Path:
    write(folder, "points.csv", "velocity,direction,force\n0.26,rebound,213\n")
    write(folder, "record.csv", time_series_text())
    write(
        folder,
        "measurement.yaml",
        f"assembly: examples/two_masses.yaml\n{extra}tests:\n{tests}",
    )
    return folder


def test_measurement_set_reads_tests_and_defaults(tmp_path):
    folder = write_set(
        tmp_path,
        "  - {file: points.csv, procedure: fv_points}\n"
        "  - {file: record.csv, procedure: fv, peak_velocity: 0.13, static_force: -285.0}\n"
        "  - {file: record.csv, procedure: nvh, use: validation, duration: 4.0}\n",
        "parameters: {m1.m: 2.0}\n",
    )
    measurement = load_measurement_set(folder)
    assert measurement.assembly.name == "two_masses.yaml"  # found among the installed assemblies
    assert measurement.repeatability == {"force_percent": 2.0, "psd_dB": 1.5}
    assert measurement.base_parameters() == {"m1.m": 2.0}
    procedures = [(t.procedure, t.use, t.options) for t in measurement.tests]
    assert procedures == [
        ("fv_points", "calibration", {}),
        ("fv", "calibration", {"peak_velocity": 0.13, "static_force": -285.0}),
        ("nvh", "validation", {"duration": 4.0}),
    ]


@pytest.mark.parametrize(
    "tests, error, words",
    [
        ("  - {file: points.csv, procedure: fvpoints}\n", SchemaError, "did you mean 'fv_points'"),
        ("  - {file: record.csv, procedure: fv}\n", SchemaError, "missing key 'peak_velocity'"),
        ("  - {file: points.csv, procedure: fv_points, use: fit}\n", SchemaError, "use 'fit'"),
        ("  - {file: missing.csv, procedure: fv_points}\n", MissingFileError, "missing.csv"),
        ("  - {file: record.csv, procedure: nvh}\n", InputDataError, "'acceleration'"),
        ("  - {file: points.csv, procedure: fv_points, peak: 1}\n", SchemaError, "'peak'"),
    ],
)
def test_bad_measurement_entries_are_located(tmp_path, tests, error, words):
    folder = write_set(tmp_path, tests)
    if "nvh" in tests:  # a record without the acceleration an nvh test needs
        write(tmp_path, "record.csv", "time,displacement,force\n0,0,0\n0.1,0,0\n0.2,0,0\n")
    with pytest.raises(error, match=words) as caught:
        load_measurement_set(folder)
    assert caught.value.location.file is not None
    assert caught.value.location.line is not None


def test_repeatability_must_be_positive_and_known(tmp_path):
    tests = "  - {file: points.csv, procedure: fv_points}\n"
    with pytest.raises(SchemaError, match="force_percent must be positive"):
        load_measurement_set(write_set(tmp_path, tests, "repeatability: {force_percent: 0}\n"))
    with pytest.raises(SchemaError, match="unknown key 'force'"):
        load_measurement_set(write_set(tmp_path, tests, "repeatability: {force: 2}\n"))


def test_missing_set_is_a_located_error(tmp_path):
    with pytest.raises(AcausalError, match="measurement.yaml"):
        load_measurement_set(tmp_path / "nowhere")


# -- the shipped paper case 2 -----------------------------------------------------------
def test_paper_case2_set_loads_with_the_papers_numbers():
    measurement = load_measurement_set(PAPER_CASE2)
    assert measurement.assembly.name == "monotube_on_rig.yaml"
    assert measurement.repeatability["force_percent"] == 2.0
    assert measurement.conditions == {"oil_temperature_K": 309.0}
    fitted, validation = measurement.tests
    assert (fitted.use, validation.use) == ("calibration", "validation")
    points = fitted.data
    rebound = points.force[points.direction == "rebound"]
    compression = points.force[points.direction == "compression"]
    assert list(points.velocity[points.direction == "rebound"]) == [
        0.13,
        0.26,
        0.39,
        0.52,
        1.05,
        1.57,
    ]
    assert rebound[[0, -1]] == pytest.approx([118.83, 1245.12])  # Table 9, case 2
    assert compression[[0, -1]] == pytest.approx([303.66, 1795.94])  # Table 10, case 2
    assert np.all(validation.data.direction == "rebound")
    assert validation.data.force[[0, -1]] == pytest.approx([118.56, 1222.34])  # Table 9, case 42
    design = measurement.base_parameters()
    assert design["damper.rebound_valve.shim_count"] == 2.0  # x4 = code 2
    assert design["mount.force_multiplier"] == 0.7  # x5 = code 2 (Table 8 prints #1)
