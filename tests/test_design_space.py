"""Design spaces (acausal.design): the paper's Table 6 and case 2, the target band, the errors.

Known answers are written here, not read from the paper's reference files: the
catalogues must equal the printed tables. The command-line and ``run_procedure``
tests use small assemblies compiled once per module.
"""

from __future__ import annotations

import json
import math
import textwrap
from pathlib import Path

import numpy as np
import pytest
from assembly_files import write_assembly

import acausal
from acausal import run_procedure
from acausal.cli import main
from acausal.design import DesignSpace, load_design
from acausal.errors import AcausalError
from acausal.objectives.band import load_force_velocity_band

REPOSITORY = Path(__file__).resolve().parent.parent
CATALOGS = REPOSITORY / "catalogs"
TWO_MASSES = REPOSITORY / "assemblies" / "examples" / "two_masses.yaml"

THICKNESS = [0.10, 0.15, 0.20, 0.25, 0.30, 0.38, 0.50]
COUNT = [1, 2, 3, 4, 5, 6, 7, 8, 9]
MULTIPLIER = [0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4]
DIAMETER = [19, 20, 21, 22, 23, 24, 25, 26, 27, 28]
BLEED = [0.5, 0.6, 0.7, 0.9, 1.0, 1.2, 1.5, 1.8, 2.1, 2.6, 3.1, 3.7, 4.5]
# Table 6 as printed (x12's "compression" label is a misprint for rebound).
TABLE_6 = {
    "x1": ("damper.compression_valve.shim_thickness", "mm", THICKNESS),
    "x2": ("damper.compression_valve.shim_count", "-", COUNT),
    "x3": ("damper.rebound_valve.shim_thickness", "mm", THICKNESS),
    "x4": ("damper.rebound_valve.shim_count", "-", COUNT),
    "x5": ("mount.force_multiplier", "-", MULTIPLIER),
    "x6": ("mount.displacement_multiplier", "-", MULTIPLIER),
    "x7": ("damper.compression_valve.minimal_shim_diameter", "mm", DIAMETER),
    "x8": ("damper.compression_valve.bleed_area", "mm2", BLEED),
    "x9": ("damper.rebound_valve.minimal_shim_diameter", "mm", DIAMETER),
    "x10": ("damper.rebound_valve.bleed_area", "mm2", BLEED),
    "x11": ("damper.compression_valve.hst_diameter", "mm", DIAMETER),
    "x12": ("damper.rebound_valve.hst_diameter", "mm", DIAMETER),
}
# Table 8, the paper's case 2, decoded to SI (x5 = 0.7 is code 2).
CASE_2_SI = {
    "damper.compression_valve.shim_thickness": 0.25e-3,
    "damper.compression_valve.shim_count": 4.0,
    "damper.rebound_valve.shim_thickness": 0.25e-3,
    "damper.rebound_valve.shim_count": 2.0,
    "mount.force_multiplier": 0.7,
    "mount.displacement_multiplier": 1.3,
    "damper.compression_valve.minimal_shim_diameter": 23e-3,
    "damper.compression_valve.bleed_area": 1.0e-6,
    "damper.rebound_valve.minimal_shim_diameter": 23e-3,
    "damper.rebound_valve.bleed_area": 1.2e-6,
    "damper.compression_valve.hst_diameter": 20e-3,
    "damper.rebound_valve.hst_diameter": 20e-3,
}
# Tables 4 and 5: velocity [m/s] -> (min, nominal, max) [N].
REBOUND_BAND = {
    0.13: (180.0, 200.0, 220.0),
    0.26: (263.7, 293.0, 322.3),
    0.39: (336.6, 374.0, 411.4),
    0.52: (408.6, 454.0, 499.4),
    1.05: (706.5, 785.0, 863.5),
    1.57: (1036.8, 1152.0, 1267.2),
}
COMPRESSION_BAND = {
    0.13: (320.4, 356.0, 391.6),
    0.26: (513.9, 571.0, 628.1),
    0.39: (642.6, 714.0, 785.4),
    0.52: (751.5, 835.0, 918.5),
    1.05: (1193.4, 1326.0, 1458.6),
    1.57: (1667.7, 1853.0, 2038.3),
}

MASSES_SPACE = """\
description: the two masses' push and second mass
assembly: {assembly}
variables:
  amplitude: {{slot: push.amplitude, unit: N, values: [2.0, 4.0, 8.0]}}
  second_mass: {{slot: m2.m, unit: kg, values: [1.0, 3.0, 7.0]}}
"""


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(textwrap.dedent(text))
    return path


def masses_design(folder: Path, amplitude: int, second_mass: int) -> Path:
    """A design space for the two masses in ``folder`` and a design file using it."""
    write(folder, "masses_space.yaml", MASSES_SPACE.format(assembly=TWO_MASSES))
    return write(
        folder,
        "design.yaml",
        "design_space: masses_space.yaml\n"
        f"codes: {{amplitude: {amplitude}, second_mass: {second_mass}}}\n",
    )


def error_of(call, *arguments, **keywords) -> AcausalError:
    with pytest.raises(AcausalError) as caught:
        call(*arguments, **keywords)
    return caught.value


# -- the paper's catalogues ---------------------------------------------------------------


def test_table_6_is_the_printed_table():
    space = DesignSpace.load(CATALOGS / "paper_table6.yaml")
    assert list(space.variables) == list(TABLE_6)
    for name, (slot, unit, values) in TABLE_6.items():
        variable = space.variables[name]
        assert (variable.slots, variable.unit, list(variable.values)) == ((slot,), unit, values), (
            name
        )
    assert space.size == 7 * 9 * 7 * 9 * 9 * 9 * 10 * 13 * 10 * 13 * 10 * 10
    assert space.assembly == REPOSITORY / "assemblies" / "monotube_on_rig.yaml"


def test_case_2_decodes_to_si():
    decoded = load_design(CATALOGS / "paper_case2.yaml")
    assert decoded.keys() == CASE_2_SI.keys()
    for slot, value in CASE_2_SI.items():
        assert decoded[slot] == pytest.approx(value, rel=1e-12), slot


def test_a_design_mapping_decodes_like_the_file_and_found_by_the_installed_folders():
    """``design_space`` of a mapping resolves through the installed ``catalogs/``."""
    codes = {"x1": 1, "x2": 9, "x3": 7, "x4": 1, "x5": 9, "x6": 1}
    codes |= {"x7": 10, "x8": 13, "x9": 1, "x10": 1, "x11": 10, "x12": 1}
    decoded = load_design({"design_space": "paper_table6.yaml", "codes": codes})
    assert decoded["damper.compression_valve.shim_thickness"] == pytest.approx(0.10e-3)
    assert decoded["damper.compression_valve.shim_count"] == 9.0
    assert decoded["damper.rebound_valve.shim_thickness"] == pytest.approx(0.50e-3)
    assert decoded["mount.force_multiplier"] == pytest.approx(1.4)
    assert decoded["damper.compression_valve.minimal_shim_diameter"] == pytest.approx(28e-3)
    assert decoded["damper.compression_valve.bleed_area"] == pytest.approx(4.5e-6)
    assert decoded["damper.rebound_valve.bleed_area"] == pytest.approx(0.5e-6)


def test_band_is_tables_4_and_5():
    band = load_force_velocity_band("paper_fv_band.yaml")  # found in the installed catalogs/
    assert band.velocities == (0.13, 0.26, 0.39, 0.52, 1.05, 1.57)
    for direction, expected in (("rebound", REBOUND_BAND), ("compression", COMPRESSION_BAND)):
        points = band.direction(direction)
        assert {p.velocity: (p.minimum, p.nominal, p.maximum) for p in points} == expected
        for point in points:  # the printed columns are ±10 %, not the 15 % the text says
            assert point.minimum == pytest.approx(0.9 * point.nominal, abs=0.051)
            assert point.maximum == pytest.approx(1.1 * point.nominal, abs=0.051)


# -- errors -------------------------------------------------------------------------------


@pytest.fixture
def masses_space(tmp_path) -> Path:
    return write(tmp_path, "masses_space.yaml", MASSES_SPACE.format(assembly=TWO_MASSES))


@pytest.mark.parametrize(
    ("codes", "line", "words"),
    [
        ("{amplitude: 2, second_mass: 4}", 3, ["second_mass", "code 4 is out of range", "1 to 3"]),
        ("{amplitude: 0, second_mass: 1}", 3, ["amplitude", "code 0 is out of range"]),
        ("{amplitude: 1.5, second_mass: 1}", 3, ["amplitude", "whole number", "1.5"]),
        ("{amplitude: '2', second_mass: 1}", 3, ["amplitude", "whole number", "text '2'"]),
        ("{amplitude: true, second_mass: 1}", 3, ["amplitude", "whole number"]),
        ("{amplitude: 1}", 3, ["no code for second_mass", "masses_space.yaml"]),
        ("{amplitude: 1, second_mass: 1, mass3: 1}", 3, ["no design variable 'mass3'"]),
    ],
)
def test_bad_codes_name_the_design_file_line_and_variable(
    tmp_path, masses_space, codes, line, words
):
    design = write(
        tmp_path, "design.yaml", f"# a design\ndesign_space: {masses_space.name}\ncodes: {codes}\n"
    )
    error = error_of(load_design, design)
    assert error.location.file == str(design) and error.location.line == line
    assert str(error).startswith(f"{design}:{line}: ")
    for word in words:
        assert word in str(error)


def test_bad_codes_of_a_mapping_point_at_the_design_space(masses_space):
    """A design given in Python has no lines: the error points at the variable's declaration."""
    error = error_of(
        load_design,
        {"design_space": str(masses_space), "codes": {"amplitude": 9, "second_mass": 1}},
    )
    assert error.location.file == str(masses_space) and error.location.line == 4
    assert "design variable 'amplitude': code 9 is out of range" in str(error)


def test_unknown_variable_suggests_the_close_one(masses_space):
    codes = {"amplitud": 1, "second_mass": 1}
    error = error_of(load_design, {"design_space": str(masses_space), "codes": codes})
    assert "no design variable 'amplitud'" in str(error) and "did you mean 'amplitude'" in str(
        error
    )
    assert str(masses_space) in str(error)


@pytest.mark.parametrize(
    ("variable", "line", "words"),
    [
        (
            "{slot: m2.m, unit: kilogram, values: [1.0]}",
            4,
            ["'x'", "unknown unit 'kilogram'", "known units"],
        ),
        ("{slot: m2.m, unit: mm2, values: [1.0, heavy]}", 4, ["variables.x.values[2]", "number"]),
        ("{slot: m2.m, unit: mm, values: []}", 4, ["variables.x.values", "empty"]),
        ("{slot: m2.m, values: [1.0]}", 4, ["missing key 'unit'", "variables.x"]),
        ("{slot: m2.m, unit: mm, values: [1.0], colour: red}", 4, ["unknown key 'colour'"]),
        (
            "{slot: m2.m, unit: mm, values: [1.0]}\n  y: {slot: m2.m, unit: mm, values: [2.0]}",
            5,
            ["both set 'm2.m'"],
        ),
    ],
)
def test_bad_design_spaces_name_the_file_line_and_variable(tmp_path, variable, line, words):
    space = write(tmp_path, "space.yaml", f"description: d\n\nvariables:\n  x: {variable}\n")
    error = error_of(DesignSpace.load, space)
    assert error.location.file == str(space) and error.location.line == line, str(error)
    for word in words:
        assert word in str(error)


def test_missing_and_malformed_files_are_named(tmp_path, masses_space):
    missing = error_of(load_design, tmp_path / "no_design.yaml")
    assert missing.kind == "missing_file" and "no_design.yaml" in str(missing)

    design = write(tmp_path, "design.yaml", "design_space: no_space.yaml\ncodes: {x: 1}\n")
    missing_space = error_of(load_design, design)
    assert missing_space.kind == "missing_file"
    assert str(missing_space).startswith(f"{design}:1: ") and "no_space.yaml" in str(missing_space)

    broken = write(tmp_path, "broken.yaml", "design_space: [a\ncodes: {x: 1}\n")
    assert error_of(load_design, broken).kind == "yaml"
    assert str(error_of(load_design, broken)).startswith(f"{broken}:")

    space = write(tmp_path, "space.yaml", "variables:\n  x: {slot: m2.m, unit: mm, values: [1.0\n")
    malformed_space = error_of(DesignSpace.load, space)
    assert malformed_space.kind == "yaml" and str(malformed_space).startswith(f"{space}:")

    unknown_key = write(tmp_path, "keys.yaml", f"design_space: {masses_space}\ncode: {{x: 1}}\n")
    assert "unknown key 'code'" in str(error_of(load_design, unknown_key))
    assert "a design must be a mapping" in str(error_of(load_design, 42))


@pytest.mark.parametrize(
    ("point", "words"),
    [
        ("{velocity: 0.13, direction: up, min: 1, nominal: 2, max: 3}", ["direction 'up'"]),
        ("{velocity: 0.13, direction: rebound, min: 3, nominal: 2, max: 1}", ["out of order"]),
        ("{velocity: 0.13, direction: rebound, min: 1, nominal: 2}", ["missing key 'max'"]),
        ("{velocity: -1, direction: rebound, min: 1, nominal: 2, max: 3}", ["positive"]),
    ],
)
def test_bad_band_points_name_the_file_and_line(tmp_path, point, words):
    band = write(tmp_path, "band.yaml", f"points:\n  - {point}\n")
    error = error_of(load_force_velocity_band, band)
    assert error.location.file == str(band) and error.location.line == 2
    for word in words:
        assert word in str(error)


# -- the compiled model: slots, run_procedure and the command line ------------------------


@pytest.fixture(scope="module")
def masses():
    return acausal.load(TWO_MASSES).compile()


def test_a_slot_that_is_no_parameter_names_the_variable_and_the_design_space(tmp_path, masses):
    space = write(
        tmp_path,
        "space.yaml",
        "variables:\n"
        "  amplitude: {slot: push.amplitude, unit: N, values: [2.0]}\n"
        "  third_mass: {slot: m3.m, unit: kg, values: [1.0]}\n",
    )
    design = {"design_space": str(space), "codes": {"amplitude": 1, "third_mass": 1}}
    assert load_design(design)["m3.m"] == 1.0  # without a model the slot is not checked
    error = error_of(load_design, design, model=masses)
    assert error.kind == "unknown_name"
    assert str(error).startswith(f"{space}:3: design variable 'third_mass': slot 'm3.m'")
    assert "two_masses.yaml" in str(error)
    with pytest.raises(AcausalError, match="third_mass"):
        run_procedure(masses, "fv", design=design)


def run(capsys, *arguments) -> tuple[int, str, str]:
    code = main([str(a) for a in arguments])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def final_position(capsys, folder: Path, *extra) -> float:
    """Simulate the two masses for 1 s with ``extra`` options; the position at 1 s [m]."""
    code, out, err = run(
        capsys, "simulate", TWO_MASSES, "--stop-time", 1.0, "--sample-rate", 10,
        "--out", folder / "out", "--json", *extra,
    )  # fmt: skip
    assert code == 0, err
    table = np.loadtxt(json.loads(out)["results"], delimiter=",", skiprows=1)
    return float(table[-1, 1])


def test_simulate_with_a_design_then_set_file_then_set(capsys, tmp_path):
    """The position of the joined masses is ∝ amplitude / (m1 + m2): x(1 s) = A/(M w) (1 - sin(w)/w)."""
    w = 2 * math.pi

    def exact(amplitude, total_mass):
        return amplitude / (total_mass * w) * (1.0 - math.sin(w) / w)

    design = masses_design(tmp_path, amplitude=3, second_mass=3)  # 8 N on 1 + 7 kg
    assert final_position(capsys, tmp_path, "--design", design) == pytest.approx(
        exact(8.0, 8.0), rel=1e-4
    )
    set_file = write(tmp_path, "set.yaml", "m2.m: 3.0\npush.amplitude: 6.0\n")
    assert final_position(
        capsys, tmp_path, "--design", design, "--set-file", set_file
    ) == pytest.approx(exact(6.0, 4.0), rel=1e-4)
    assert final_position(
        capsys, tmp_path, "--design", design, "--set-file", set_file, "--set", "m2.m=1"
    ) == pytest.approx(exact(6.0, 2.0), rel=1e-4)


def test_simulate_with_a_bad_design_exits_with_one_line(capsys, tmp_path):
    design = masses_design(tmp_path, amplitude=3, second_mass=5)
    code, out, err = run(capsys, "simulate", TWO_MASSES, "--stop-time", 1.0, "--design", design)
    assert code == 1 and out == ""
    assert err.count("\n") == 1 and err.startswith(f"error: {design}:2: ")
    assert "second_mass" in err and "out of range" in err

    code, out, _ = run(
        capsys, "simulate", TWO_MASSES, "--stop-time", 1.0, "--band", "paper_fv_band.yaml", "--json"
    )
    assert code == 1 and "--procedure fv" in json.loads(out)["error"]


STAND_IN = {
    "description": "a position source driving a linear damper",
    "components": {
        "frame": {"type": "fixed"},
        "actuator": {"type": "position_source"},
        "damper": {"type": "damper", "parameters": {"d": 1000.0}},
        "accelerometer": {"type": "acceleration_sensor"},
    },
    "connections": [
        ["frame.flange", "damper.flange_a"],
        ["actuator.flange", "damper.flange_b", "accelerometer.flange"],
    ],
    "inputs": {"displacement_command": {"to": "actuator.position", "default": 0.0}},
    "outputs": {
        "force": "actuator.flange.f",
        "stroke": "actuator.flange.s",
        "rod_acceleration": "accelerometer.acceleration.u",
    },
}


@pytest.fixture(scope="module")
def linear_damper_file(tmp_path_factory) -> Path:
    return write_assembly(tmp_path_factory.mktemp("linear"), "linear_damper", STAND_IN)


@pytest.fixture(scope="module")
def linear_damper(linear_damper_file):
    return acausal.load(linear_damper_file).compile()


def damping_design(folder: Path) -> Path:
    """A design file setting the linear damper's d to 2000 N·s/m (code 2 of 500, 2000)."""
    write(
        folder,
        "space.yaml",
        "variables:\n  damping: {slot: damper.d, unit: '-', values: [500.0, 2000.0]}\n",
    )
    return write(folder, "design.yaml", "design_space: space.yaml\ncodes: {damping: 2}\n")


def test_run_procedure_decodes_the_design_and_explicit_parameters_win(tmp_path, linear_damper):
    """A linear damper's fv force is d·v: the design's d, unless ``parameters`` set it."""
    design = damping_design(tmp_path)
    table = run_procedure(linear_damper, "fv", design=design, velocities=(0.26,))
    assert table["rebound"][0] == pytest.approx(2000.0 * 0.26, rel=0.02)
    mapping = {"design_space": str(tmp_path / "space.yaml"), "codes": {"damping": 2}}
    table = run_procedure(
        linear_damper, "fv", design=mapping, parameters={"damper.d": 500.0}, velocities=(0.26,)
    )
    assert table["rebound"][0] == pytest.approx(500.0 * 0.26, rel=0.02)


def test_base_directory_is_searched_first(tmp_path, masses_space):
    codes = {"amplitude": 2, "second_mass": 3}
    design = {"design_space": masses_space.name, "codes": codes}
    assert load_design(design, base_directory=tmp_path) == {"push.amplitude": 4.0, "m2.m": 7.0}
    assert load_design("design.yaml", base_directory=masses_design(tmp_path, 1, 1).parent) == {
        "push.amplitude": 2.0,
        "m2.m": 1.0,
    }


def test_procedure_command_with_a_design_and_a_band(capsys, tmp_path, linear_damper_file):
    """``--procedure fv --design --band``: the design's d sets the force, the figure is written."""
    code, out, err = run(
        capsys, "simulate", linear_damper_file, "--procedure", "fv", "--velocities", 0.26,
        "--design", damping_design(tmp_path), "--band", "paper_fv_band.yaml",
        "--set", "damper.d=1000", "--out", tmp_path / "fv", "--json",
    )  # fmt: skip
    assert code == 0, err
    assert json.loads(out)["rebound"][0] == pytest.approx(1000.0 * 0.26, rel=0.02)  # --set wins
    assert (tmp_path / "fv" / "fv.png").read_bytes().startswith(b"\x89PNG")

    band = write(tmp_path, "band.yaml", "points:\n  - {velocity: 0.13, direction: up}\n")
    code, _, err = run(
        capsys, "simulate", linear_damper_file, "--procedure", "fv", "--band", band,
        "--out", tmp_path / "bad",
    )  # fmt: skip
    assert code == 1 and err.startswith(f"error: {band}:2: ") and err.count("\n") == 1


# -- catalogue entries ---------------------------------------------------------------------

PARTS = """\
description: parts
units: {mass: kg, stiffness: '-', length: mm}
entries:
  light: {mass: 1.5, stiffness: 2.0, supplier: ACME}
  heavy: {mass: 4.0, stiffness: 3.0, length: 12}
"""


def catalogue_space(tmp_path, values, slots="{m2.m: mass, m1.m: stiffness}"):
    write(tmp_path, "parts.yaml", PARTS)
    return write(
        tmp_path,
        "space.yaml",
        f"description: d\nvariables:\n  part: {{slots: {slots}, values: {values}}}\n",
    )


def test_a_catalogue_variable_sets_every_mapped_slot_from_the_entry(tmp_path):
    space = DesignSpace.load(
        catalogue_space(tmp_path, "[{catalogue: parts.yaml#light}, {catalogue: parts.yaml#heavy}]")
    )
    variable = space.variables["part"]
    assert variable.values == ("light", "heavy") and variable.unit == "entry"
    assert variable.slots == ("m2.m", "m1.m")
    assert space.decode({"part": 2}) == {"m2.m": 4.0, "m1.m": 3.0}


def test_catalogue_units_convert_to_si(tmp_path):
    space = DesignSpace.load(
        catalogue_space(tmp_path, "[{catalogue: parts.yaml#heavy}]", slots="{m2.m: length}")
    )
    assert space.decode({"part": 1}) == {"m2.m": pytest.approx(0.012)}


@pytest.mark.parametrize(
    ("values", "slots", "words"),
    [
        ("[{catalogue: parts.yaml#lite}]", None, ["no entry 'lite'", "did you mean 'light'"]),
        ("[{catalogue: parts.yaml}]", None, ["names no entry", "FILE#ENTRY"]),
        ("[{catalogue: nowhere.yaml#light}]", None, ["nowhere.yaml"]),
        ("[{catalogue: parts.yaml#light}]", "{m2.m: length}", ["no property 'length'"]),
        ("[{catalogue: parts.yaml#light}]", "{m2.m: supplier}", ["is text", "'ACME'"]),
        ("[{catalog: parts.yaml#light}]", None, ["unknown key 'catalog'"]),
    ],
)
def test_bad_catalogue_references_name_the_design_space_line(tmp_path, values, slots, words):
    space = catalogue_space(tmp_path, values, **({"slots": slots} if slots else {}))
    error = error_of(DesignSpace.load, space)
    assert error.location.file == str(space) and error.location.line == 3, str(error)
    for word in words:
        assert word in str(error)


@pytest.mark.parametrize(
    ("catalogue", "line", "words"),
    [
        ("units: {mass: stone}\nentries: {a: {mass: 1}}\n", 1, ["unknown unit 'stone'"]),
        ("entries: {a: {mass: 1}}\n", 1, ["'mass' is a number without a unit", "units"]),
        ("units: {mass: kg}\nentries: {a: {mass: [1]}}\n", 2, ["number or text"]),
        ("entries: {}\n", 1, ["'entries' is empty"]),
    ],
)
def test_bad_catalogues_name_their_own_file_and_line(tmp_path, catalogue, line, words):
    parts = write(tmp_path, "parts.yaml", catalogue)
    space = write(
        tmp_path,
        "space.yaml",
        "variables:\n  part: {slots: {m2.m: mass}, values: [{catalogue: parts.yaml#a}]}\n",
    )
    error = error_of(DesignSpace.load, space)
    assert error.location.file == str(parts) and error.location.line == line, str(error)
    for word in words:
        assert word in str(error)


def test_a_variable_needs_slot_or_slots_and_no_unit_with_entries(tmp_path):
    both = write(
        tmp_path,
        "a.yaml",
        "variables:\n  x: {slot: m2.m, slots: {m1.m: mass}, unit: kg, values: [1]}\n",
    )
    assert "either 'slot'" in str(error_of(DesignSpace.load, both))
    write(tmp_path, "parts.yaml", PARTS)
    unit = write(
        tmp_path,
        "b.yaml",
        "variables:\n  x: {slots: {m2.m: mass}, unit: kg, values: [{catalogue: parts.yaml#light}]}\n",
    )
    assert "remove 'unit'" in str(error_of(DesignSpace.load, unit))


def test_the_shipped_catalogues_and_the_twin_tube_space_load():
    space = DesignSpace.load(CATALOGS / "twintube_space.yaml")
    decoded = space.decode({name: 1 for name in space.variables})
    assert decoded["damper.rebound_valve.youngs_modulus"] == pytest.approx(206e9)
    assert decoded["damper.rebound_valve.bleed_area"] == pytest.approx(0.5e-6)
    stainless = space.variables["rebound_shim"].values.index("0.25mm-1.4310") + 1
    assert space.variables["rebound_shim"].decode(stainless) == {
        "damper.rebound_valve.shim_thickness": pytest.approx(0.25e-3),
        "damper.rebound_valve.youngs_modulus": pytest.approx(190e9),
        "damper.rebound_valve.poisson": pytest.approx(0.3),
    }
    reference = load_design(CATALOGS / "twintube_reference.yaml")
    assert reference["damper.base_valve.shim_thickness"] == pytest.approx(0.35e-3)
