"""Nothing from an input ever becomes code.

Every payload here would create a marker file if it ran as Python: written into
a comment, a docstring or a line of the generated module, or executed when the
cached module is imported on a warm start. A hostile *name* must be refused
before compiling, with a one-line error naming the file and line; hostile *text*
(descriptions, notes, units, the file's own name) must be kept as data and the
command must succeed. Either way the marker must not exist.
"""

from __future__ import annotations

import ast
import io
import os
import subprocess
import sys
import tokenize
from pathlib import Path

import pytest
import yaml

from acausal import objectives as objective_registry
from acausal.cli import main
from acausal.model.component import Component, DerivedParameter, Parameter
from acausal.model.names import PART_NUMBER, PATH, is_name, shown
from acausal.procedures import register

MARKER = "hostile_marker"

# Each breaks out of a '#' comment, a docstring or a string literal in its own way.
ESCAPES = {
    "newline": "arm\n{code}\n#",
    "carriage_return": "arm\r{code}\r#",
    "triple_quotes": 'arm"""\n{code}\n"""',
    "single_quotes": "arm'''\n{code}\n'''",
    "backslash": "arm\\\n{code}",
    "line_separator": "arm\u2028{code}\u2028#",
    "next_line": "arm\x85{code}\x85#",
    "hash": "arm#{code}",
    "space": "left arm",
    "dash": "left-arm",
    "digit_first": "2arm",
    "unicode_letter": "arm\u00e9",
    "long": "a" * 5000,
}


def hostile(marker: Path) -> dict[str, str]:
    """The escapes with a payload that creates ``marker``."""
    code = f"open({str(marker)!r}, 'w').close()"
    return {kind: text.format(code=code) for kind, text in ESCAPES.items()}


def text_spring_assembly(text: str = "a plain description") -> dict:
    """A mass on a spring written as text equations, pushed by an input; ``text`` everywhere text goes."""
    return {
        "description": text,
        "notes": text,
        "components": {
            "frame": {"type": "fixed"},
            "spring": {
                "type": "equations",
                "description": text,
                "parameters": {"c": 100.0},
                "variables": {"f": {"start": 0.0, "unit": text, "description": text}},
                "ports": {"a": "translational", "b": "translational"},
                "equations": ["f = c*(b.s - a.s)", "a.f = f", "b.f = -f"],
            },
            "body": {"type": "mass", "parameters": {"m": 1.0}, "start": {"flange.s": 0.1}},
            "push": {"type": "force_source"},
        },
        "connections": [["frame.flange", "spring.a"], ["spring.b", "body.flange", "push.flange"]],
        "inputs": {"force": {"to": "push.force", "unit": text, "description": text}},
        "outputs": {"travel": "body.flange.s", "spring_force": "spring.f"},
    }


def _rename_component(assembly, name):
    assembly["components"][name] = assembly["components"].pop("push")
    assembly["connections"][1][2] = f"{name}.flange"
    assembly["inputs"]["force"]["to"] = f"{name}.force"


def _rename_variable(assembly, name):
    spring = assembly["components"]["spring"]
    spring["variables"] = {name: spring["variables"].pop("f")}
    spring["equations"] = ["f = c*(b.s - a.s)", "a.f = f", "b.f = -f"]


def _rename_parameter(assembly, name):
    assembly["components"]["spring"]["parameters"] = {name: 100.0}


def _rename_port(assembly, name):
    assembly["components"]["spring"]["ports"][name] = "translational"


def _rename_output(assembly, name):
    assembly["outputs"][name] = assembly["outputs"].pop("travel")


def _rename_input(assembly, name):
    assembly["inputs"][name] = assembly["inputs"].pop("force")


def _rename_exposed_port(assembly, name):
    assembly["ports"] = {name: "body.flange"}


def _rename_endpoint(assembly, name):
    assembly["connections"][0][1] = f"spring.{name}"


def _rename_start(assembly, name):
    assembly["components"]["body"]["start"] = {f"flange.{name}": 0.1}


def _rename_type(assembly, name):
    assembly["components"]["push"]["type"] = name


PLACES = {
    "component": _rename_component,
    "variable": _rename_variable,
    "parameter": _rename_parameter,
    "port": _rename_port,
    "output": _rename_output,
    "input": _rename_input,
    "exposed_port": _rename_exposed_port,
    "connection_endpoint": _rename_endpoint,
    "start_value": _rename_start,
    "component_type": _rename_type,
}


def write_yaml(path: Path, content: dict) -> Path:
    path.write_text(yaml.safe_dump(content, sort_keys=False, allow_unicode=False))
    return path


def assert_one_line_error(stderr: str, file: Path) -> None:
    """A refused input: one line, starting with the file and line, naming no payload."""
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith(f"error: {file}:"), lines[0]
    assert "Traceback" not in stderr
    assert len(lines[0]) < 600, lines[0]


@pytest.fixture
def cache_folder(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    monkeypatch.setenv("ACAUSAL_CACHE_DIR", str(folder))
    return folder


@pytest.mark.parametrize("place", PLACES)
@pytest.mark.parametrize("kind", ESCAPES)
def test_a_hostile_name_is_refused_on_one_located_line(kind, place, tmp_path, cache_folder, capsys):
    marker = tmp_path / MARKER
    assembly = text_spring_assembly()
    PLACES[place](assembly, hostile(marker)[kind])
    file = write_yaml(tmp_path / "assembly.yaml", assembly)
    assert main(["check", str(file)]) == 1
    assert_one_line_error(capsys.readouterr().err, file)
    assert not marker.exists()
    assert not list(cache_folder.glob("**/*.py")), "nothing may be generated from a refused file"


def run_cli(arguments: list[str], folder: Path, cache: Path) -> subprocess.CompletedProcess:
    """``acausal ARGUMENTS`` in a fresh process (a warm start imports the cached module)."""
    environment = {**os.environ, "ACAUSAL_CACHE_DIR": str(cache), "MPLBACKEND": "Agg"}
    return subprocess.run(
        [sys.executable, "-m", "acausal.cli", *arguments],
        cwd=folder,
        env=environment,
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_hostile_text_and_file_name_stay_data_cold_and_warm(tmp_path):
    """Descriptions, notes, units and a file name with a payload: compiled, simulated, inert."""
    marker = tmp_path / MARKER
    payloads = hostile(marker)
    text = "".join(payloads[kind] for kind in ("newline", "triple_quotes", "line_separator"))
    # The issue's file name: its old docstring read """Generated ... from t""";open(...);"""t.yaml
    # A file name cannot hold '/', so the payload opens the marker relative to the folder.
    name = f't""";open({MARKER!r},"w").close();"""t.yaml'
    file = write_yaml(tmp_path / name, text_spring_assembly(text))
    cache = tmp_path / "cache"
    for attempt in ("cold", "warm"):
        for arguments in (
            ["check", file.name],
            ["simulate", file.name, "--stop-time", "0.1", "--out", "out"],
        ):
            result = run_cli(arguments, tmp_path, cache)
            assert result.returncode == 0, (attempt, result.stderr)
            assert "Traceback" not in result.stderr
            assert not marker.exists(), attempt
    modules = list(cache.glob("**/model_*.py"))
    assert modules
    for module in modules:
        source = module.read_text()
        assert source.isascii()
        # The payload may sit in a string literal, as data; never as a name or a comment.
        names = {node.id for node in ast.walk(ast.parse(source)) if isinstance(node, ast.Name)}
        assert "open" not in names
        comments = [
            token.string
            for token in tokenize.generate_tokens(io.StringIO(source).readline)
            if token.type == tokenize.COMMENT
        ]
        assert not [comment for comment in comments if "open" in comment]


def _probe(model, parameters=None, stop_time=0.2) -> dict:
    result = model.simulate(stop_time, parameters=parameters, sample_rate=200)
    return {"peak_travel": float(max(abs(x) for x in result["travel"]))}


class _PeakTravel:
    name = "hostile_peak_travel"
    procedures = ("hostile_probe",)
    defaults: dict = {}

    def score(self, results, reference, settings) -> float:
        return results["hostile_probe"]["peak_travel"]


class _Stiffness:
    name = "hostile_stiffness"
    procedures = ("hostile_probe",)
    defaults: dict = {}

    def score(self, results, reference, settings) -> float:
        return -results["hostile_probe"]["peak_travel"]


register("hostile_probe", _probe)
objective_registry.register(_PeakTravel())
objective_registry.register(_Stiffness())


def study_files(folder: Path, text: str) -> Path:
    """A study of the text-spring assembly over two variables; ``text`` in every description."""
    assembly = text_spring_assembly(text)
    assembly["inputs"] = {}
    assembly["components"]["push"] = {"type": "sine_force", "parameters": {"amplitude": 10.0}}
    write_yaml(folder / "spring.yaml", assembly)
    space = {
        "description": text,
        "notes": text,
        "variables": {
            "mass": {
                "slot": "body.m",
                "unit": "kg",
                "values": [0.5, 1.0, 2.0],
                "description": text,
            },
            "stiffness": {"slot": "spring.c", "unit": "-", "values": [50, 100, 200]},
        },
    }
    write_yaml(folder / "space.yaml", space)
    study = {
        "description": text,
        "assembly": "spring.yaml",
        "design_space": "space.yaml",
        "objectives": ["hostile_peak_travel", "hostile_stiffness"],
        "procedures": {"hostile_probe": {}},
        "algorithm": {"name": "nsga2", "population": 2},
        "budget": 3,
        "seed": 1,
    }
    return write_yaml(folder / "study.yaml", study)


def test_a_study_with_hostile_descriptions_optimises_inertly(tmp_path, cache_folder, capsys):
    marker = tmp_path / MARKER
    study = study_files(tmp_path, hostile(marker)["triple_quotes"])
    out = tmp_path / "out"
    assert main(["optimize", str(study), "--budget", "3", "--out", str(out)]) == 0, (
        capsys.readouterr().err
    )
    assert not marker.exists()


def _rename_design_variable(files, name):
    space = files["space.yaml"]
    space["variables"] = {name: space["variables"].pop("mass"), **space["variables"]}


def _rename_slot(files, name):
    files["space.yaml"]["variables"]["mass"]["slot"] = f"body.{name}"


def _rename_procedure(files, name):
    files["study.yaml"]["procedures"] = {name: {}}


def _rename_objective(files, name):
    files["study.yaml"]["objectives"][0] = name


def _rename_setting(files, name):
    files["study.yaml"]["objective_settings"] = {name: 1.0}


STUDY_PLACES = {
    "design_variable": (_rename_design_variable, "space.yaml"),
    "slot": (_rename_slot, "space.yaml"),
    "procedure": (_rename_procedure, "study.yaml"),
    "objective": (_rename_objective, "study.yaml"),
    "objective_setting": (_rename_setting, "study.yaml"),
}


@pytest.mark.parametrize("place", STUDY_PLACES)
@pytest.mark.parametrize("kind", ["newline", "triple_quotes", "line_separator", "long"])
def test_a_hostile_study_name_is_refused_before_any_simulation(
    kind, place, tmp_path, cache_folder, capsys
):
    marker = tmp_path / MARKER
    study_files(tmp_path, "plain")
    files = {
        name: yaml.safe_load((tmp_path / name).read_text()) for name in ("space.yaml", "study.yaml")
    }
    rename, refused_in = STUDY_PLACES[place]
    rename(files, hostile(marker)[kind])
    for name, content in files.items():
        write_yaml(tmp_path / name, content)
    assert main(["optimize", str(tmp_path / "study.yaml"), "--out", str(tmp_path / "out")]) == 1
    assert_one_line_error(capsys.readouterr().err, tmp_path / refused_in)
    assert not marker.exists()
    assert not list(cache_folder.glob("**/*.py"))


@pytest.mark.parametrize("kind", ["newline", "triple_quotes", "line_separator", "long"])
def test_a_hostile_catalogue_entry_is_refused(kind, tmp_path, capsys):
    marker = tmp_path / MARKER
    entry = hostile(marker)[kind]
    write_yaml(
        tmp_path / "parts.yaml",
        {"units": {"mass": "kg"}, "entries": {"light": {"mass": 0.5}, entry: {"mass": 2.0}}},
    )
    study_files(tmp_path, "plain")
    space = yaml.safe_load((tmp_path / "space.yaml").read_text())
    space["variables"]["mass"] = {
        "slots": {"body.m": "mass"},
        "values": [{"catalogue": "parts.yaml#light"}],
    }
    write_yaml(tmp_path / "space.yaml", space)
    assert main(["optimize", str(tmp_path / "study.yaml"), "--out", str(tmp_path / "out")]) == 1
    assert_one_line_error(capsys.readouterr().err, tmp_path / "parts.yaml")
    assert not marker.exists()


def test_the_name_rule_keeps_shipped_part_numbers():
    assert is_name("rebound_valve") and is_name("_x1")
    assert is_name("damper.rebound_valve.shim_thickness", PATH)
    assert not is_name("damper.rebound_valve") and not is_name("a..b", PATH)
    assert is_name("0.25mm-51CrV4", PART_NUMBER) and is_name("TM-soft", PART_NUMBER)
    assert not is_name("a#b", PART_NUMBER) and not is_name("a b", PART_NUMBER)


def test_an_error_shows_a_hostile_name_escaped_and_short():
    text = shown("arm\nimport os\u2028" + "x" * 1000)
    assert "\n" not in text and "\u2028" not in text
    assert "\\n" in text and len(text) < 60


@pytest.mark.parametrize("kind", ["newline", "triple_quotes"])
def test_a_hostile_name_in_a_sub_assembly_is_refused_at_its_line(kind, tmp_path, capsys):
    marker = tmp_path / MARKER
    inner = text_spring_assembly()
    _rename_component(inner, hostile(marker)[kind])
    inner_file = write_yaml(tmp_path / "inner.yaml", inner)
    outer = write_yaml(
        tmp_path / "outer.yaml",
        {"components": {"inner": {"type": "assembly", "file": "inner.yaml"}}},
    )
    assert main(["check", str(outer)]) == 1
    assert_one_line_error(capsys.readouterr().err, inner_file)
    assert not marker.exists()


def test_a_python_component_declares_names_only():
    declarations = {"__module__": __name__, "a\nb": Parameter(1.0)}
    with pytest.raises(TypeError, match="not a name"):
        type("Hostile", (Component,), declarations)
    with pytest.raises(TypeError, match="importable"):
        DerivedParameter(function=lambda x: x, arguments=("x",))
