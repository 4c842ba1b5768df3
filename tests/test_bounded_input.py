"""Bounded parsing: no input file makes the tool hang, fill memory or echo its content.

Every YAML file goes through one loader that refuses files above a size limit,
nesting deeper than a limit and alias expansion beyond a budget of values; CSV
tables are refused above their own size limit; devices and pipes are refused by
name, unread. A file that is not of the expected kind (a password file, a .env)
is named with what was expected, never quoted; quoted values are shortened.

The bomb tests run the command line in a subprocess under a memory cap, so a
regression fails the test instead of exhausting the machine.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest

import acausal
from acausal.cli import main
from acausal.design import load_design
from acausal.diagnose.measurements import load_measurement_set, read_time_series
from acausal.errors import (
    SHOWN_PATH_CHARACTERS,
    AcausalError,
    InputDataError,
    SchemaError,
)
from acausal.files import MAX_TABLE_BYTES
from acausal.model.yaml_source import MAX_YAML_BYTES, MAX_YAML_DEPTH, load_yaml

REPOSITORY = Path(__file__).resolve().parent.parent
QUARTER_CAR = REPOSITORY / "assemblies" / "examples" / "quarter_car.yaml"
MEMORY_CAP = 1536 * 2**20  # bytes of address space for a subprocess that reads a bomb
TIMEOUT = 120  # seconds: generous for a loaded CI machine; a bomb ran for minutes
LONGEST_MESSAGE = 600  # characters, whatever the length of a key or value
SECRET = "s3cr3t_token_0123456789"
SECRET_FILES = {
    "shadow": f"root:*:19000:0:99999:7:::\ndaemon:{SECRET}:19000:0:99999:7:::\n",
    "env": f"API_TOKEN={SECRET}\nDATABASE_URL=postgres://admin:{SECRET}@db\n",
    "env as YAML": f"API_TOKEN: {SECRET}\nDATABASE_URL: {SECRET}\n",
    "tag": f"components: !{SECRET} {{}}\n",
    "alias": f"components: *{SECRET}\n",
}


def laughs(levels: int = 9) -> str:
    """A 'billion laughs' value: each level a list of nine aliases of the level below."""
    lines = ["  - &l0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    for level in range(1, levels):
        lines.append(f"  - &l{level} [" + ", ".join([f"*l{level - 1}"] * 9) + "]")
    return "\n".join(lines) + "\n"


def write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def run_capped(*arguments) -> subprocess.CompletedProcess:
    """``python -m acausal.cli ARGUMENTS`` with its address space capped at MEMORY_CAP."""

    def cap_memory() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (MEMORY_CAP, MEMORY_CAP))

    return subprocess.run(
        [sys.executable, "-m", "acausal.cli", *map(str, arguments)],
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
        preexec_fn=cap_memory,
        check=False,
    )


def assert_clean_error(completed: subprocess.CompletedProcess, located: str, *words: str) -> None:
    """One ``error: FILE:LINE: ...`` line on stderr, a failing status, no traceback."""
    assert completed.returncode == 1, completed.stderr[-2000:]
    assert "Traceback" not in completed.stderr
    lines = completed.stderr.strip().splitlines()
    assert len(lines) == 1, completed.stderr[-2000:]
    assert lines[0].startswith(f"error: {located}"), lines[0]
    for word in words:
        assert word in lines[0]


def error_of(function, *arguments) -> AcausalError:
    with pytest.raises(AcausalError) as caught:
        function(*arguments)
    return caught.value


def cli_error(capsys, *arguments) -> str:
    """The one stderr line of a failing in-process command line."""
    code = main([str(argument) for argument in arguments])
    err = capsys.readouterr().err
    assert code == 1 and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, err
    return err.strip()


# -- bombs, under a memory cap --------------------------------------------------------------
def bomb_assembly(folder: Path) -> Path:
    return write(
        folder / "bomb.yaml",
        "components:\n  wheel: {type: mass, parameters: {m: 35.0}}\nnotes:\n" + laughs(),
    )


def bomb_measurement(folder: Path) -> Path:
    return write(
        folder / "measurement.yaml",
        f"assembly: {QUARTER_CAR}\ntests: []\nconditions:\n  oil:\n" + laughs(),
    )


def bomb_parameters(folder: Path) -> Path:
    return write(folder / "parameters.yaml", "wheel.m:\n" + laughs())


@pytest.mark.parametrize(
    "make, command",
    [
        (bomb_assembly, lambda path, out: ["check", path]),
        (bomb_measurement, lambda path, out: ["calibrate", path, "--out", out]),
        (
            bomb_parameters,
            lambda path, out: (
                ["simulate", QUARTER_CAR, "--stop-time", 0.1, "--set-file", path] + ["--out", out]
            ),
        ),
    ],
    ids=["assembly", "measurement set", "set-file"],
)
def test_a_billion_laughs_stops_at_the_value_budget(tmp_path, make, command):
    path = make(tmp_path)
    completed = run_capped(*command(path, tmp_path / "out"))
    assert_clean_error(completed, f"{path}:", "more than", "values", "alias")


@pytest.mark.parametrize(
    "text, line",
    [("a: " + "[" * 20_000 + "]" * 20_000 + "\n", 1), ("a:\n" + "- " * 20_000 + "1\n", 2)],
    ids=["flow", "block"],
)
def test_deep_nesting_stops_at_the_depth_limit(tmp_path, text, line):
    path = write(tmp_path / "deep.yaml", text)
    completed = run_capped("check", path)
    assert_clean_error(completed, f"{path}:{line}:", f"more than {MAX_YAML_DEPTH} levels deep")


def test_nesting_at_the_depth_limit_still_loads(tmp_path):
    depth = MAX_YAML_DEPTH - 1  # the top-level mapping is a level too
    path = write(tmp_path / "deep.yaml", "a: " + "[" * (depth - 1) + "1" + "]" * (depth - 1))
    assert load_yaml(path).data["a"]


def test_an_alias_inside_what_it_names_is_refused(tmp_path):
    path = write(tmp_path / "cycle.yaml", "a: &loop [1, *loop]\n")
    error = error_of(load_yaml, path)
    assert isinstance(error, SchemaError) and error.location.line == 1


# -- size limits and files that are not files -------------------------------------------------
def test_an_oversize_yaml_file_is_refused_unread(tmp_path):
    path = tmp_path / "huge.yaml"
    with path.open("wb") as handle:
        handle.truncate(MAX_YAML_BYTES + 1)  # sparse: nothing written, nothing to read
    error = error_of(acausal.load, path)
    assert isinstance(error, InputDataError)
    assert str(error).startswith(f"{path}: the file is larger than the limit")


def test_a_yaml_file_at_the_size_limit_is_read(tmp_path):
    path = write(tmp_path / "big.yaml", "a: 1\n")
    with path.open("ab") as handle:
        handle.write(b"#" * (MAX_YAML_BYTES - path.stat().st_size - 1) + b"\n")
    assert load_yaml(path).data == {"a": 1}


def test_an_oversize_table_is_refused_unread(tmp_path):
    path = tmp_path / "huge.csv"
    with path.open("wb") as handle:
        handle.truncate(MAX_TABLE_BYTES + 1)
    error = error_of(read_time_series, path)
    assert isinstance(error, InputDataError) and "larger than the limit" in str(error)


@pytest.fixture
def fifo(tmp_path) -> Path:
    path = tmp_path / "pipe.csv"
    os.mkfifo(path)
    return path


@pytest.mark.parametrize("table", ["/dev/zero", "fifo"])
def test_a_device_or_pipe_as_an_input_table_fails_at_once(tmp_path, request, table):
    path = request.getfixturevalue("fifo") if table == "fifo" else Path(table)
    completed = run_capped(
        "simulate",
        QUARTER_CAR,
        "--stop-time",
        "0.1",
        "--out",
        tmp_path / "out",
        "--input",
        f"road_height={path}",
    )
    assert_clean_error(completed, f"{path}: ", "not a regular file")


@pytest.mark.parametrize("assembly", ["/dev/zero", "fifo"])
def test_a_device_or_pipe_as_an_assembly_is_refused_by_name(request, assembly):
    path = request.getfixturevalue("fifo") if assembly == "fifo" else Path(assembly)
    completed = run_capped("check", path)
    assert_clean_error(completed, "", str(path), "not a regular file")


# -- nothing echoed from a file that is not of the expected kind -------------------------------
def secret_file(tmp_path: Path, content: str, name: str = "secret.yaml") -> Path:
    return write(tmp_path / name, content)


def assert_not_echoed(message: str) -> None:
    assert SECRET not in message and "root:*" not in message and "API_TOKEN" not in message


@pytest.mark.parametrize("content", SECRET_FILES.values(), ids=SECRET_FILES.keys())
def test_a_stray_file_as_an_assembly_is_not_quoted(tmp_path, content):
    path = secret_file(tmp_path, content)
    error = error_of(acausal.load, path)
    assert str(error).startswith(f"{path}:")
    assert_not_echoed(str(error))


@pytest.mark.parametrize("content", SECRET_FILES.values(), ids=SECRET_FILES.keys())
def test_a_stray_file_as_a_sub_assembly_is_not_quoted(tmp_path, content):
    secret = secret_file(tmp_path, content)
    outer = write(
        tmp_path / "outer.yaml",
        f"components:\n  part: {{type: assembly, file: {secret}}}\n",
    )
    error = error_of(acausal.load, outer)
    assert str(secret) in str(error)
    assert_not_echoed(str(error))


@pytest.mark.parametrize("content", SECRET_FILES.values(), ids=SECRET_FILES.keys())
def test_a_stray_file_as_a_design_is_not_quoted(tmp_path, content):
    error = error_of(load_design, secret_file(tmp_path, content))
    assert_not_echoed(str(error))


@pytest.mark.parametrize("content", SECRET_FILES.values(), ids=SECRET_FILES.keys())
def test_a_stray_file_as_a_measurement_set_is_not_quoted(capsys, tmp_path, content):
    assert_not_echoed(cli_error(capsys, "calibrate", secret_file(tmp_path, content)))


@pytest.mark.parametrize("content", SECRET_FILES.values(), ids=SECRET_FILES.keys())
def test_a_stray_file_as_a_measured_table_is_not_quoted(capsys, tmp_path, content):
    secret = secret_file(tmp_path, content, "secret.csv")
    measurement = write(
        tmp_path / "measurement.yaml",
        f"assembly: {QUARTER_CAR}\ntests:\n  - {{file: {secret}, procedure: fv_points}}\n",
    )
    line = cli_error(capsys, "calibrate", measurement)
    assert line.startswith(f"error: {secret}:") and "expected columns" in line
    assert_not_echoed(line)


@pytest.mark.parametrize("content", SECRET_FILES.values(), ids=SECRET_FILES.keys())
def test_a_stray_file_as_an_input_table_is_not_quoted(capsys, tmp_path, content):
    secret = secret_file(tmp_path, content, "secret.csv")
    line = cli_error(
        capsys,
        "simulate",
        QUARTER_CAR,
        "--stop-time",
        "0.1",
        "--out",
        tmp_path / "out",
        "--input",
        f"road_height={secret}",
    )
    assert line.startswith(f"error: {secret}:")
    assert_not_echoed(line)


def test_a_file_of_the_right_kind_still_gets_its_misspelt_key_named(tmp_path):
    path = write(tmp_path / "typo.yaml", "components: {}\nconections: []\n")
    assert "did you mean 'connections'?" in str(error_of(acausal.load, path))


# -- long keys and values: messages stay short --------------------------------------------------
LONG = "x" * 100_000
LONG_KEY = "k" * 1000  # YAML limits a key written without '?' to 1024 characters


@pytest.mark.parametrize(
    "text",
    [
        f"components: {{}}\n{LONG_KEY}: 1\n",
        f"components:\n  wheel: {{type: mass, {LONG_KEY}: 1}}\n",
        f"components:\n  wheel: {{type: mass}}\ncalibration:\n  wheel.m: {{min: {LONG}, max: 1}}\n",
        f"components:\n  {LONG_KEY}: {{type: mass}}\n  {LONG_KEY}: {{type: mass}}\n",
        f"components:\n  wheel: {{type: {LONG}}}\n",
        f"components: {{}}\nbad: !{LONG} 1\n",
    ],
    ids=["key", "component key", "value", "duplicate", "type", "tag"],
)
def test_long_keys_and_values_give_a_short_message(tmp_path, text):
    path = write(tmp_path / "long.yaml", text)
    message = str(error_of(acausal.load, path))
    assert len(message) < LONGEST_MESSAGE, message[:1000]
    assert "\n" not in message


def test_a_long_missing_file_name_gives_a_bounded_message(tmp_path):
    """Each of the (at most four) places tried is shortened, as is the name."""
    path = write(
        tmp_path / "outer.yaml", f"components:\n  part: {{type: assembly, file: {LONG}}}\n"
    )
    message = str(error_of(acausal.load, path))
    assert len(message) < LONGEST_MESSAGE + 4 * SHOWN_PATH_CHARACTERS, message[:1000]


@pytest.mark.parametrize(
    "text",
    [
        f"time,displacement,force,{LONG}\n0,0,0,0\n",
        f"time,displacement,force\n0,0,{LONG}\n",
        f"time,displacement,force\n0,0,0\n0.1,0,{LONG}\n",
    ],
    ids=["column", "cell", "later cell"],
)
def test_long_cells_give_a_short_message(tmp_path, text):
    message = str(error_of(read_time_series, write(tmp_path / "long.csv", text)))
    assert len(message) < LONGEST_MESSAGE, message[:1000]


def test_long_measurement_entries_give_a_short_message(tmp_path):
    path = write(
        tmp_path / "measurement.yaml",
        f"assembly: {QUARTER_CAR}\ntests:\n  - {{file: a.csv, procedure: {LONG}}}\n",
    )
    message = str(error_of(load_measurement_set, path))
    assert len(message) < LONGEST_MESSAGE, message[:1000]


def test_a_stray_file_as_a_set_file_names_the_key_not_the_value(capsys, tmp_path):
    secret = secret_file(tmp_path, SECRET_FILES["env as YAML"])
    line = cli_error(capsys, "simulate", QUARTER_CAR, "--stop-time", "0.1", "--set-file", secret)
    assert line.startswith(f"error: {secret}:1:") and "must be a number" in line
    assert SECRET not in line
