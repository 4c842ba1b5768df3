"""The ``acausal`` command line: ``check``, ``simulate`` and ``components``, and its errors.

The commands run in process through :func:`acausal.cli.main` (fast, output
captured with ``capsys``); one test runs ``python -m acausal.cli`` in a
subprocess to prove the exit codes a shell sees. Two example assemblies are
compiled once each (the pendulum for ``check``, the two masses for
``simulate``) and then served from the session's compile cache.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import tomllib

from acausal.cli import main
from acausal.compile.pipeline import PASSES
from acausal.model.registry import registered_components

REPOSITORY = Path(__file__).resolve().parent.parent
EXAMPLES = REPOSITORY / "assemblies" / "examples"
PENDULUM = EXAMPLES / "pendulum.yaml"
TWO_MASSES = EXAMPLES / "two_masses.yaml"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
# Position error allowed between runs [m]: the runs use rtol 1e-6 with an absolute
# tolerance of rtol * nominal (1 m), so 1e-5 is a global bound, ~1e-4 of the motion.
POSITION_TOLERANCE = 1e-5
# What pyproject.toml registers is what `acausal components` must list.
REGISTERED = set(
    tomllib.loads((REPOSITORY / "pyproject.toml").read_text())["project"]["entry-points"][
        "acausal.components"
    ]
)


def run(capsys, *arguments: str) -> tuple[int, str, str]:
    """``acausal ARGUMENTS`` in process: (exit code, stdout, stderr)."""
    code = main([str(a) for a in arguments])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def one_json_object(text: str) -> dict:
    """``text`` is exactly one JSON object on one line; return it."""
    assert text.endswith("\n") and text.count("\n") == 1, f"not one line: {text!r}"
    value = json.loads(text)
    assert isinstance(value, dict)
    return value


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(textwrap.dedent(text))
    return path


# -- check --------------------------------------------------------------------------------


def test_check_json_reports_the_pendulum_structure(capsys):
    """``check --json`` on the pendulum prints one JSON object with its structure and timings.

    5 equations and 5 unknowns, 2 states, structural index 3, algebraic loops
    as ``{size, tearing_variables}`` objects, and ``compile_seconds`` holding
    every named compiler pass and their ``total``.
    """
    code, out, err = run(capsys, "check", PENDULUM, "--json")
    assert code == 0, err
    report = one_json_object(out)
    assert report["equations"] == 5
    assert report["unknowns"] == 5
    assert report["states"] == 2
    assert report["index"] == 3

    loops = report["algebraic_loops"]
    assert isinstance(loops, list) and loops
    for loop in loops:
        assert set(loop) == {"size", "tearing_variables"}
        assert isinstance(loop["size"], int) and loop["size"] >= 1
        assert isinstance(loop["tearing_variables"], int)
        assert 0 <= loop["tearing_variables"] <= loop["size"]

    seconds = report["compile_seconds"]
    assert set(PASSES) <= set(seconds)
    assert "total" in seconds
    assert all(isinstance(v, float | int) and v >= 0 for v in seconds.values())
    parts = sum(v for k, v in seconds.items() if k != "total")
    assert seconds["total"] == pytest.approx(parts, abs=1e-5 * len(seconds))
    assert seconds["numba"] > 0


def test_check_text_summarises_the_pendulum(capsys):
    """Plain ``check`` prints a human summary: counts, index, states and the compile timings."""
    code, out, err = run(capsys, "check", PENDULUM)
    assert code == 0, err
    assert out.startswith(str(PENDULUM))
    assert "5 equations, 5 unknowns" in out
    assert "structural index 3, 2 states" in out
    assert "algebraic loop of" in out
    assert "compile seconds:" in out


# -- simulate -----------------------------------------------------------------------------


def simulate(capsys, folder: Path, *extra: str) -> tuple[dict, np.ndarray]:
    """Simulate the two masses for 1 s at 100 Hz into ``folder``; return the summary and the table."""
    code, out, err = run(
        capsys,
        "simulate",
        TWO_MASSES,
        "--stop-time",
        "1.0",
        "--sample-rate",
        "100",
        "--out",
        folder,
        "--json",
        *extra,
    )
    assert code == 0, err
    summary = one_json_object(out)
    table = np.loadtxt(folder / "results.csv", delimiter=",", skiprows=1)
    return summary, table


def test_simulate_json_writes_results_csv_and_png(capsys, tmp_path):
    """``simulate --json`` writes results.csv (``time`` + one column per output) and a PNG plot.

    The summary JSON names both files, the outputs and the sample count; the
    CSV has 101 rows for 1 s at 100 Hz, and the position matches the exact
    motion of the joined masses, x = A/(M w^2) (w t - sin w t).
    """
    folder = tmp_path / "out"
    summary, table = simulate(capsys, folder)
    csv_path = folder / "results.csv"
    png_path = folder / "results.png"
    assert summary["results"] == str(csv_path)
    assert summary["plot"] == str(png_path)
    assert summary["outputs"] == ["position", "velocity", "force_on_m2"]
    assert summary["samples"] == 101

    assert csv_path.read_text().splitlines()[0] == "time,position,velocity,force_on_m2"
    assert table.shape == (101, 4)
    np.testing.assert_allclose(table[:, 0], np.arange(101) / 100.0, atol=1e-12)
    assert png_path.read_bytes()[:8] == PNG_SIGNATURE
    assert png_path.stat().st_size > 1000

    omega, amplitude, total_mass = 2 * math.pi, 4.0, 4.0
    t = table[:, 0]
    exact = amplitude / (total_mass * omega**2) * (omega * t - np.sin(omega * t))
    np.testing.assert_allclose(table[:, 1], exact, rtol=0, atol=POSITION_TOLERANCE)


def test_set_and_set_file_change_the_result(capsys, tmp_path):
    """``--set`` and ``--set-file`` change parameters, and ``--set`` wins over the file.

    Position is proportional to amplitude / total mass: doubling the amplitude
    doubles it (by ``--set`` and by ``--set-file`` alike); adding 4 kg to m2 as
    well restores the base motion; and a file value overridden by ``--set``
    gives the ``--set`` result.
    """
    _, base = simulate(capsys, tmp_path / "base")
    _, by_set = simulate(capsys, tmp_path / "set", "--set", "push.amplitude=8.0")
    np.testing.assert_allclose(by_set[:, 1], 2.0 * base[:, 1], rtol=0, atol=POSITION_TOLERANCE)

    doubled = write(tmp_path, "doubled.yaml", "push.amplitude: 8.0\n")
    _, by_file = simulate(capsys, tmp_path / "file", "--set-file", doubled)
    np.testing.assert_allclose(by_file, by_set, rtol=1e-9, atol=1e-12)

    heavier = write(tmp_path, "heavier.yaml", "m2.m: 7.0\n")
    _, both = simulate(
        capsys, tmp_path / "both", "--set-file", heavier, "--set", "push.amplitude=8"
    )
    np.testing.assert_allclose(both[:, 1], base[:, 1], rtol=0, atol=POSITION_TOLERANCE)

    halved = write(tmp_path, "halved.yaml", "push.amplitude: 2.0\n")
    _, overridden = simulate(
        capsys, tmp_path / "override", "--set-file", halved, "--set", "push.amplitude=8.0"
    )
    np.testing.assert_allclose(overridden, by_set, rtol=1e-9, atol=1e-12)


# -- components ---------------------------------------------------------------------------


def test_components_json_lists_every_registered_type(capsys):
    """``components --json`` lists every registered type with its ports and parameters."""
    code, out, err = run(capsys, "components", "--json")
    assert code == 0, err
    listed = one_json_object(out)
    assert set(listed) == REGISTERED == set(registered_components())
    for name, info in listed.items():
        assert info["description"], name
        assert isinstance(info["ports"], dict) and info["ports"], name
        for port in info["ports"].values():
            assert port["domain"] in {"translational", "hydraulic", "signal"}
        for parameter in info["parameters"].values():
            assert isinstance(parameter["default"], float)
            assert len(parameter["bounds"]) == 2

    assert listed["mass"]["ports"] == {
        "flange": {"domain": "translational", "optional": False, "direction": None}
    }
    assert set(listed["mass"]["parameters"]) == {"m"}
    assert listed["mass"]["parameters"]["m"]["unit"] == "kg"
    assert "v" in listed["mass"]["variables"]
    for two_flanges in ("spring", "damper"):
        assert set(listed[two_flanges]["ports"]) == {"flange_a", "flange_b"}
    assert set(listed["spring"]["parameters"]) == {"c", "s_rel0"}
    assert listed["force_source"]["ports"]["force"] == {
        "domain": "signal",
        "optional": False,
        "direction": "input",
    }
    assert listed["force_source"]["ports"]["flange"]["domain"] == "translational"
    for one_port in ("chamber", "pressure_source", "sine_pressure"):
        assert listed[one_port]["ports"]["port"]["domain"] == "hydraulic"
    for restriction in ("laminar_restriction", "orifice"):
        assert set(listed[restriction]["ports"]) == {"a", "b"}
    assert listed["gain"]["ports"]["input"]["direction"] == "input"
    assert listed["gain"]["ports"]["output"]["direction"] == "output"
    assert set(listed["constant"]["ports"]) == {"output"}


def test_components_text_names_every_type(capsys):
    """Plain ``components`` prints each type with its ports and parameters."""
    code, out, err = run(capsys, "components")
    assert code == 0, err
    for name in REGISTERED:
        assert f"\n{name}: " in "\n" + out
    assert "flange (translational)" in out


# -- errors -------------------------------------------------------------------------------

BROKEN = {
    "yaml": ("components:\n  m1: {type: mass}\n   m2: {type: mass}\n", 3),
    "unknown_component": (
        "components:\n  wall: {type: fixed}\n  m1: {type: mas}\n"
        "connections:\n  - [wall.flange, m1.flange]\n",
        3,
    ),
    "unconnected_port": (
        "components:\n  wall: {type: fixed}\n  k: {type: spring}\n"
        "connections:\n  - [wall.flange, k.flange_a]\n",
        3,
    ),
    "domain_mismatch": (
        "components:\n  m1: {type: mass}\n  ch: {type: chamber}\n"
        "connections:\n  - [m1.flange, ch.port]\n",
        5,
    ),
    "unbalanced": (
        "components:\n  osc:\n    type: equations\n    variables: {x: 1.0, y: 0.0}\n"
        "    equations:\n      - der(x) = -x\n      - y = x**2\n      - y = sin(x)\n",
        2,
    ),
}


@pytest.mark.parametrize("kind", sorted(BROKEN))
def test_model_errors_exit_1_with_one_located_line(capsys, tmp_path, kind):
    """A model error exits 1 with one line ``error: file:line: ...`` on stderr and no traceback."""
    text, line = BROKEN[kind]
    path = write(tmp_path, f"{kind}.yaml", text)
    code, out, err = run(capsys, "check", path)
    assert code == 1
    assert out == ""
    assert err.count("\n") == 1, err
    assert err.startswith(f"error: {path}:{line}: "), err
    assert "Traceback" not in err


@pytest.mark.parametrize("kind", sorted(BROKEN))
def test_model_errors_with_json_print_the_error_object(capsys, tmp_path, kind):
    """With ``--json`` a model error exits 1 and stdout holds exactly the error object.

    It has ``error`` (the one-line message), ``kind``, ``file`` and ``line``;
    an unbalanced system adds ``surplus``, the culprit equations with their
    component.
    """
    text, line = BROKEN[kind]
    path = write(tmp_path, f"{kind}.yaml", text)
    code, out, err = run(capsys, "check", path, "--json")
    assert code == 1
    assert "Traceback" not in err
    error = one_json_object(out)
    assert error["kind"] == kind
    assert error["file"] == str(path)
    assert error["line"] == line
    assert error["error"].startswith(f"{path}:{line}: ")
    if kind == "unbalanced":
        assert error["surplus"]
        assert all("osc" in culprit for culprit in error["surplus"])


def test_missing_assembly_exits_1(capsys, tmp_path):
    """A missing assembly file exits 1 naming the file, in text and as JSON."""
    missing = tmp_path / "absent.yaml"
    code, out, err = run(capsys, "check", missing)
    assert code == 1
    assert err.startswith(f"error: {missing}: cannot find")
    assert "Traceback" not in err
    code, out, err = run(capsys, "check", missing, "--json")
    assert code == 1
    error = one_json_object(out)
    assert error["kind"] == "missing_file"
    assert error["tried"] == [str(missing)]


@pytest.mark.parametrize(
    "arguments, kind, words",
    [
        (["--set", "m1.mass=2.0"], "unknown_name", "did you mean 'm1.m'"),
        (["--set", "m1.m=-1"], "input", "outside its bounds"),
        (["--set", "m1.m=heavy"], "input", "must be a number"),
        (["--set", "m1.m"], "input", "PATH=VALUE"),
        (["--set-file", "no_such_parameters.yaml"], "missing_file", "no_such_parameters.yaml"),
    ],
)
def test_bad_run_time_input_exits_1(capsys, tmp_path, arguments, kind, words):
    """Bad ``--set`` / ``--set-file`` input exits 1 with one line, and as JSON with its kind."""
    command = ["simulate", TWO_MASSES, "--stop-time", "0.1", "--out", tmp_path, *arguments]
    code, out, err = run(capsys, *command)
    assert code == 1
    assert err.startswith("error: ") and err.count("\n") == 1, err
    assert words in err
    assert "Traceback" not in err
    code, out, err = run(capsys, *command, "--json")
    assert code == 1
    error = one_json_object(out)
    assert error["kind"] == kind
    assert words in error["error"]
    assert not (tmp_path / "results.csv").exists()


def test_debug_raises_the_error(tmp_path):
    """``--debug`` lets the error propagate (so the traceback is shown) instead of exiting 1."""
    text, _ = BROKEN["unknown_component"]
    path = write(tmp_path, "typo.yaml", text)
    from acausal.errors import UnknownComponentError

    with pytest.raises(UnknownComponentError):
        main(["--debug", "check", str(path)])


def test_exit_codes_in_a_real_process(tmp_path):
    """``python -m acausal.cli``: 0 on success with one JSON object, 1 on a model error, no traceback.

    The error run prints one ``error:`` line on stderr (text) or one JSON object
    on stdout (``--json``); with ``--debug`` the traceback appears.
    """
    text, line = BROKEN["unknown_component"]
    path = write(tmp_path, "typo.yaml", text)
    command = [sys.executable, "-m", "acausal.cli"]

    def shell(*arguments):
        return subprocess.run(
            [*command, *map(str, arguments)],
            capture_output=True,
            text=True,
            env=dict(os.environ),
            cwd=tmp_path,
            timeout=600,
        )

    good = shell("check", PENDULUM, "--json")
    assert good.returncode == 0, good.stderr
    assert one_json_object(good.stdout)["index"] == 3

    bad = shell("check", path)
    assert bad.returncode == 1
    assert bad.stdout == ""
    assert bad.stderr.startswith(f"error: {path}:{line}: ")
    assert bad.stderr.count("\n") == 1
    assert "Traceback" not in bad.stderr

    bad_json = shell("check", path, "--json")
    assert bad_json.returncode == 1
    assert one_json_object(bad_json.stdout)["kind"] == "unknown_component"
    assert "Traceback" not in bad_json.stderr

    debug = shell("--debug", "check", path)
    assert debug.returncode == 1
    assert "Traceback" in debug.stderr
    assert "UnknownComponentError" in debug.stderr
