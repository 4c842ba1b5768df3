"""``acausal simulate --input NAME=FILE.csv``: a declared input driven from a CSV table.

The quarter car's ``road_height`` read from a written table must give exactly the
results of ``model.simulate(..., inputs={"road_height": (t, v)})``; every bad
table or option is one located line on stderr, status 1, never a traceback.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from acausal import load
from acausal.cli import main

REPOSITORY = Path(__file__).resolve().parent.parent
QUARTER_CAR = REPOSITORY / "assemblies" / "examples" / "quarter_car.yaml"
MONOTUBE_ON_RIG = REPOSITORY / "assemblies" / "monotube_on_rig.yaml"
STOP_TIME = 0.5
SAMPLE_RATE = 200.0


def run(capsys, *arguments) -> tuple[int, str, str]:
    code = main([str(a) for a in arguments])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def road() -> tuple[np.ndarray, np.ndarray]:
    """A 20 mm bump of 0.1 s, starting at 0.1 s, sampled at 1 kHz over [0, STOP_TIME]."""
    t = np.linspace(0.0, STOP_TIME, 501)
    v = np.where((t > 0.1) & (t < 0.2), 0.01 * (1.0 - np.cos(2 * np.pi * (t - 0.1) / 0.1)), 0.0)
    return t, v


def write_table(path: Path, header: str, rows, comment: str = "# road profile, SI\n") -> Path:
    lines = [header] + [",".join(repr(float(x)) for x in row) for row in rows]
    path.write_text(comment + "\n".join(lines) + "\n")
    return path


def simulate_with(capsys, tmp_path: Path, *inputs: str, stop_time=STOP_TIME):
    return run(
        capsys,
        "simulate",
        QUARTER_CAR,
        "--stop-time",
        stop_time,
        "--sample-rate",
        SAMPLE_RATE,
        "--out",
        tmp_path / "out",
        *(item for text in inputs for item in ("--input", text)),
    )


def assert_one_line_error(code: int, err: str, *fragments: str) -> None:
    assert code == 1
    assert err.startswith("error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    for fragment in fragments:
        assert fragment in err, err


@pytest.mark.parametrize("header", ["time,road_height", "time,height"])
def test_road_table_gives_the_results_of_the_python_api(capsys, tmp_path, header):
    """Named as the input, or the only other column: the results CSV equals the API's exactly."""
    t, v = road()
    table = write_table(tmp_path / "road.csv", header, zip(t, v, strict=True))
    code, out, err = simulate_with(capsys, tmp_path, f"road_height={table}")
    assert code == 0, err
    assert "wrote" in out

    model = load(QUARTER_CAR).compile()
    expected = model.simulate(
        STOP_TIME, parameters={}, inputs={"road_height": (t, v)}, sample_rate=SAMPLE_RATE, rtol=1e-6
    )
    expected.to_csv(tmp_path / "expected.csv")
    written = (tmp_path / "out" / "results.csv").read_text()
    assert written == (tmp_path / "expected.csv").read_text()
    assert np.max(np.abs(expected["road"])) > 0.019  # the bump reached the road


def test_unknown_input_name_suggests_the_model_inputs(capsys, tmp_path):
    t, v = road()
    table = write_table(tmp_path / "road.csv", "time,road_height", zip(t, v, strict=True))
    code, _, err = simulate_with(capsys, tmp_path, f"road_hieght={table}")
    assert_one_line_error(code, err, "road_hieght", "did you mean 'road_height'?")


def test_input_without_equals_sign(capsys, tmp_path):
    code, _, err = simulate_with(capsys, tmp_path, "road.csv")
    assert_one_line_error(code, err, "--input 'road.csv' must read NAME=FILE.csv")


def test_missing_file(capsys, tmp_path):
    missing = tmp_path / "nowhere.csv"
    code, _, err = simulate_with(capsys, tmp_path, f"road_height={missing}")
    assert_one_line_error(code, err, str(missing), "cannot read the file")


def test_missing_column(capsys, tmp_path):
    t, v = road()
    rows = zip(t, v, v, strict=True)
    table = write_table(tmp_path / "road.csv", "time,left,right", rows)
    code, _, err = simulate_with(capsys, tmp_path, f"road_height={table}")
    assert_one_line_error(code, err, f"{table}:2:", "missing column 'road_height'", "left, right")


def test_non_monotonic_time(capsys, tmp_path):
    t, v = road()
    t = t.copy()
    t[10] = t[9]
    table = write_table(tmp_path / "road.csv", "time,road_height", zip(t, v, strict=True))
    code, _, err = simulate_with(capsys, tmp_path, f"road_height={table}")
    # Data row 11 is file line 13: a comment, the header, then ten rows.
    assert_one_line_error(code, err, f"{table}:13:", "row 11, column 'time'", "does not increase")


def test_nan_value(capsys, tmp_path):
    t, v = road()
    table = tmp_path / "road.csv"
    lines = ["time,road_height"] + [f"{float(a)!r},{float(b)!r}" for a, b in zip(t, v, strict=True)]
    lines[5] = f"{float(t[4])!r},nan"
    table.write_text("\n".join(lines) + "\n")
    code, _, err = simulate_with(capsys, tmp_path, f"road_height={table}")
    assert_one_line_error(code, err, f"{table}:6:", "row 5, column 'road_height'", "'nan'")


def test_table_shorter_than_the_run_says_what_it_covers(capsys, tmp_path):
    t, v = road()
    table = write_table(tmp_path / "road.csv", "time,road_height", zip(t, v, strict=True))
    code, _, err = simulate_with(capsys, tmp_path, f"road_height={table}", stop_time=1.0)
    assert_one_line_error(
        code, err, str(table), "column 'time'", "covers 0 s to 0.5 s", "from 0 s to 1 s"
    )


def test_table_starting_after_zero(capsys, tmp_path):
    t, v = road()
    table = write_table(tmp_path / "road.csv", "time,road_height", zip(t + 0.1, v, strict=True))
    code, _, err = simulate_with(capsys, tmp_path, f"road_height={table}")
    assert_one_line_error(code, err, f"{table}:3:", "row 1, column 'time'", "covers 0.1 s to 0.6 s")


@pytest.mark.parametrize(
    ("name", "fragment"),
    [
        ("displacement_command", "the procedure drives displacement_command"),
        ("current", "a procedure takes inputs only as constants"),
    ],
)
def test_input_is_refused_with_a_procedure(capsys, tmp_path, name, fragment):
    table = write_table(tmp_path / "signal.csv", f"time,{name}", [(0.0, 0.0), (1.0, 0.0)])
    code, _, err = run(
        capsys, "simulate", MONOTUBE_ON_RIG, "--procedure", "fv", "--input", f"{name}={table}"
    )
    assert_one_line_error(code, err, f"--input {name}=", fragment, f"--set {name}=VALUE")
