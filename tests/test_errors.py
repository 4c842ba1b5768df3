"""Errors users cause: each is an :class:`acausal.AcausalError` that says where and what.

Every test writes a small broken assembly, provokes one error class and checks
the exception type, its machine-readable ``kind`` and that ``str(error)`` names
the file, the YAML line (where YAML gives one) and the offending component or
port. Most errors are raised before any numba compilation, so they are cheap;
the run-time errors (unknown ``--set`` parameter, bounds, integrator failure)
need a compiled model and reuse two small ones.

A hypothesis test then mutates a valid assembly at random and checks that the
result either compiles or fails with an ``AcausalError`` carrying a file, never
with any other exception.
"""

from __future__ import annotations

import copy
import textwrap
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import acausal
from acausal import AcausalError
from acausal.errors import (
    DomainMismatchError,
    EquationSyntaxError,
    ForbiddenNameError,
    InitialisationError,
    InputDataError,
    IntegratorError,
    MissingFileError,
    SchemaError,
    SingularSystemError,
    UnbalancedSystemError,
    UnconnectedPortError,
    UnknownComponentError,
    UnknownNameError,
    UnknownParameterError,
    YamlSyntaxError,
)

REPOSITORY = Path(__file__).resolve().parent.parent
TWO_MASSES = REPOSITORY / "assemblies" / "examples" / "two_masses.yaml"

BLOW_UP = """\
description: der(x) = x**2 from x = 1, which reaches infinity at t = 1
components:
  blow:
    type: equations
    parameters: {k: 1.0}
    variables: {x: 1.0}
    equations:
      - der(x) = k*x**2
outputs: {x: blow.x}
"""


def write(folder: Path, name: str, text: str) -> Path:
    """Write ``text`` (dedented) to ``folder/name`` and return the path."""
    path = folder / name
    path.write_text(textwrap.dedent(text))
    return path


def compile_error(path: Path) -> AcausalError:
    """Load and compile ``path``, which must fail with an AcausalError; return it."""
    with pytest.raises(AcausalError) as caught:
        acausal.load(path).compile()
    return caught.value


def assert_located(error: AcausalError, path: Path, line: int | None = None) -> None:
    """``error`` names ``path`` (and ``line``) in its location and at the start of its text."""
    assert error.location.file == str(path.resolve())
    text = str(error)
    if line is None:
        assert text.startswith(f"{path.resolve()}"), text
    else:
        assert error.location.line == line, text
        assert text.startswith(f"{path.resolve()}:{line}: "), text


@pytest.fixture(scope="module")
def two_masses():
    """The two-masses example, compiled once for the run-time error tests."""
    return acausal.load(TWO_MASSES).compile()


# -- YAML and schema ------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text, line, words",
    [
        pytest.param(
            "components:\n  m1: {type: mass}\n   m2: {type: mass}\n",
            3,
            "indentation",
            id="bad-indentation",
        ),
        pytest.param(
            "components:\n  m1: {type: mass}\nconnections:\n  - [m1.flange, m2.flange\n",
            5,
            "not closed",
            id="unclosed-bracket",
        ),
    ],
)
def test_malformed_yaml(tmp_path, text, line, words):
    """Malformed YAML raises YamlSyntaxError (kind ``yaml``) at ``file:line`` with a plain hint.

    An over-indented key and an unclosed ``[`` list are both reported at the
    line where the parser noticed, with the column in ``details`` and a hint
    in plain words (indentation; a list not closed).
    """
    path = write(tmp_path, "broken.yaml", text)
    with pytest.raises(YamlSyntaxError) as caught:
        acausal.load(path)
    error = caught.value
    assert error.kind == "yaml"
    assert_located(error, path, line)
    assert error.details["column"] >= 1
    assert words in str(error)


def test_unknown_component_type_suggests_the_closest(tmp_path):
    """A misspelt type raises UnknownComponentError naming the component and suggesting 'mass'."""
    path = write(
        tmp_path,
        "typo.yaml",
        """\
        components:
          wall: {type: fixed}
          m1: {type: mas, parameters: {m: 2.0}}
        connections:
          - [wall.flange, m1.flange]
        """,
    )
    error = compile_error(path)
    assert isinstance(error, UnknownComponentError)
    assert error.kind == "unknown_component"
    assert_located(error, path, 3)
    assert error.location.component == "m1"
    assert "component 'm1'" in str(error)
    assert "'mas'" in str(error)
    assert "did you mean 'mass'" in str(error)


def test_unknown_parameter(tmp_path):
    """A parameter the type does not declare raises UnknownParameterError naming it and the known ones."""
    path = write(
        tmp_path,
        "parameter.yaml",
        """\
        components:
          wall: {type: fixed}
          k: {type: spring, parameters: {c: 100.0, stiffness: 5.0}}
          m1: {type: mass}
        connections:
          - [wall.flange, k.flange_a]
          - [k.flange_b, m1.flange]
        """,
    )
    error = compile_error(path)
    assert isinstance(error, UnknownParameterError)
    assert error.kind == "unknown_parameter"
    assert_located(error, path, 3)
    assert error.location.component == "k"
    assert "component 'k'" in str(error)
    assert "'stiffness'" in str(error)
    assert "s_rel0" in str(error)  # the known parameters are listed


def test_unconnected_port(tmp_path):
    """A required port left unconnected raises UnconnectedPortError naming component and port."""
    path = write(
        tmp_path,
        "loose.yaml",
        """\
        components:
          wall: {type: fixed}
          k: {type: spring}
          m1: {type: mass}
        connections:
          - [wall.flange, k.flange_a]
        """,
    )
    error = compile_error(path)
    assert isinstance(error, UnconnectedPortError)
    assert error.kind == "unconnected_port"
    assert error.location.file == str(path.resolve())
    assert error.location.line in (3, 4)  # k.flange_b or m1.flange, whichever is found first
    assert (error.location.component, error.location.port) in {("k", "flange_b"), ("m1", "flange")}
    where = error.location
    assert str(error).startswith(f"{path.resolve()}:{where.line}: component '{where.component}'")
    assert f"port '{where.port}'" in str(error)


def test_connection_across_domains(tmp_path):
    """Joining a translational flange with a hydraulic port raises DomainMismatchError.

    The error points at the connection's line and names both ports and both domains.
    """
    path = write(
        tmp_path,
        "domains.yaml",
        """\
        components:
          m1: {type: mass}
          ch: {type: chamber}
        connections:
          - [m1.flange, ch.port]
        """,
    )
    error = compile_error(path)
    assert isinstance(error, DomainMismatchError)
    assert error.kind == "domain_mismatch"
    assert_located(error, path, 5)
    text = str(error)
    assert "'m1.flange' (translational)" in text
    assert "'ch.port' (hydraulic)" in text


def test_unknown_output_path(tmp_path):
    """An output naming no variable raises UnknownNameError at the output's line, with a suggestion."""
    path = write(
        tmp_path,
        "output.yaml",
        """\
        components:
          osc:
            type: equations
            variables: {x: 1.0}
            equations:
              - der(x) = -x
        outputs: {x: osc.z}
        """,
    )
    error = compile_error(path)
    assert isinstance(error, UnknownNameError)
    assert error.kind == "unknown_name"
    assert_located(error, path, 7)
    assert "'osc.z'" in str(error)
    assert "did you mean 'osc.x'" in str(error)


def test_schema_error_for_a_misspelt_key(tmp_path):
    """A misspelt top-level key raises SchemaError at its line, suggesting the right key."""
    path = write(
        tmp_path,
        "schema.yaml",
        """\
        components:
          m1: {type: mass}
        conections:
          - [m1.flange, m1.flange]
        """,
    )
    with pytest.raises(SchemaError) as caught:
        acausal.load(path)
    error = caught.value
    assert error.kind == "schema"
    assert_located(error, path, 3)
    assert "'conections'" in str(error)
    assert "did you mean 'connections'" in str(error)


# -- missing files --------------------------------------------------------------------------


def test_missing_assembly_file(tmp_path):
    """A missing assembly raises MissingFileError whose location and text name the file."""
    missing = tmp_path / "nowhere.yaml"
    with pytest.raises(MissingFileError) as caught:
        acausal.load(missing)
    error = caught.value
    assert error.kind == "missing_file"
    assert error.location.file == str(missing)
    assert str(error).startswith(f"{missing}: ")
    assert error.details["tried"] == [str(missing)]


def test_missing_subassembly_file_lists_every_place_tried(tmp_path, monkeypatch):
    """A missing sub-assembly names the including file, line and component, and every place tried.

    The search order is: the including file's folder, the working directory,
    then the installed ``assemblies/`` and ``catalogs/`` folders.
    """
    models = tmp_path / "models"
    elsewhere = tmp_path / "elsewhere"
    models.mkdir()
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    path = write(
        models,
        "outer.yaml",
        """\
        description: includes a part that does not exist
        components:
          inner: {type: assembly, file: parts/damper_part.yaml}
        """,
    )
    with pytest.raises(MissingFileError) as caught:
        acausal.load(path)
    error = caught.value
    assert error.kind == "missing_file"
    assert_located(error, path, 3)
    assert error.location.component == "inner"
    tried = error.details["tried"]
    expected = [
        str(models / "parts" / "damper_part.yaml"),
        str(elsewhere / "parts" / "damper_part.yaml"),
        str(REPOSITORY / "assemblies" / "parts" / "damper_part.yaml"),
        str(REPOSITORY / "catalogs" / "parts" / "damper_part.yaml"),
    ]
    assert tried[:2] == expected[:2]
    assert set(expected[2:]) <= set(tried)
    for place in tried:
        assert place in str(error)


# -- text equations -------------------------------------------------------------------------


@pytest.mark.parametrize(
    "equation, name",
    [("der(x) = __import__('os')", "__import__"), ("der(x) = open('x')", "open")],
)
def test_forbidden_name_in_text_equation(tmp_path, equation, name):
    """``__import__`` and ``open`` in a text equation raise ForbiddenNameError at the equation's line."""
    path = write(
        tmp_path,
        "forbidden.yaml",
        f"""\
        components:
          blk:
            type: equations
            variables: {{x: 1.0}}
            equations:
              - {equation}
        """,
    )
    error = compile_error(path)
    assert isinstance(error, ForbiddenNameError)
    assert error.kind == "forbidden_name"
    assert_located(error, path, 6)
    assert error.location.component == "blk"
    assert "component 'blk'" in str(error)
    assert f"'{name}'" in str(error)
    assert error.details["name"] == name


def test_equation_syntax_error(tmp_path):
    """An unclosed parenthesis in a text equation raises EquationSyntaxError at the equation's line."""
    path = write(
        tmp_path,
        "syntax.yaml",
        """\
        components:
          blk:
            type: equations
            variables: {x: 1.0}
            equations:
              - der(x) = (x
        """,
    )
    error = compile_error(path)
    assert isinstance(error, EquationSyntaxError)
    assert error.kind == "equation_syntax"
    assert_located(error, path, 6)
    assert error.location.component == "blk"
    assert "der(x) = (x" in str(error)
    assert error.details["column"] >= 1


# -- balance and structure ------------------------------------------------------------------

OVER_DETERMINED = """\
components:
  osc:
    type: equations
    variables: {x: 1.0, y: 0.0}
    equations:
      - der(x) = -x
      - y = x**2
      - y = sin(x)
"""

UNDER_DETERMINED = """\
components:
  osc:
    type: equations
    variables: {x: 1.0, y: 0.0}
    equations:
      - der(x) = -x
"""


def test_over_determined_text_component(tmp_path):
    """One equation too many raises UnbalancedSystemError whose ``surplus`` lists the culprits.

    Every culprit names its component, and the surplus equation (the third,
    ``y = sin(x)``) is among them.
    """
    path = write(tmp_path, "over.yaml", OVER_DETERMINED)
    error = compile_error(path)
    assert isinstance(error, UnbalancedSystemError)
    assert error.kind == "unbalanced"
    assert_located(error, path, 2)
    assert error.location.component == "osc"
    assert "3 equations for 2 unknowns" in str(error)
    surplus = error.details["surplus"]
    assert surplus
    assert all("osc" in culprit for culprit in surplus)
    assert any("equation 3" in culprit and "sin(osc.x)" in culprit for culprit in surplus)
    assert error.to_json()["surplus"] == surplus


def test_under_determined_surplus_names_the_variable(tmp_path):
    """A variable with no equation raises UnbalancedSystemError whose ``surplus`` names it and its component."""
    path = write(tmp_path, "under.yaml", UNDER_DETERMINED)
    error = compile_error(path)
    assert isinstance(error, UnbalancedSystemError)
    assert error.kind == "unbalanced"
    assert "1 equations for 2 unknowns" in str(error)
    assert error.details["surplus"] == ["osc.y (component 'osc')"]
    assert "osc.y" in str(error)


def test_under_determined_error_names_the_file(tmp_path):
    """The under-determined error starts with the file (and line) of the component at fault."""
    path = write(tmp_path, "under.yaml", UNDER_DETERMINED)
    error = compile_error(path)
    assert isinstance(error, UnbalancedSystemError)
    assert error.location.file == str(path.resolve())
    assert str(error).startswith(f"{path.resolve()}:")
    assert error.location.component == "osc"


def test_component_without_equations_is_located_at_its_entry(tmp_path):
    """A text component whose equations were deleted is named at its ``components:`` entry."""
    path = write(
        tmp_path,
        "bare.yaml",
        """\
        components:
          osc:
            type: equations
            variables: {x: 1.0}
        """,
    )
    error = compile_error(path)
    assert isinstance(error, UnbalancedSystemError)
    assert error.location.file == str(path.resolve())
    assert error.location.line == 2
    assert "osc.x" in str(error)


@pytest.mark.parametrize(
    "text, culprits",
    [
        pytest.param(
            """\
            components:
              blk:
                type: equations
                variables: {x: 1.0, y: 0.0}
                equations:
                  - x = 1
                  - x**2 = 1
            """,
            ["blk.y", "component 'blk'"],
            id="two-equations-in-x-none-in-y",
        ),
        pytest.param(
            """\
            components:
              m1: {type: mass}
              wall: {type: fixed}
              drive: {type: position_source}
            connections:
              - [m1.flange, wall.flange, drive.flange]
            inputs:
              lift: drive.position
            """,
            ["wall", "drive.position"],
            id="mass-both-fixed-and-driven",
        ),
    ],
)
def test_structurally_singular(tmp_path, text, culprits):
    """As many equations as unknowns but no matching raises SingularSystemError naming the culprits.

    Two equations in ``x`` with ``y`` in none, and a flange both held by a
    fixed point and moved by a position source (equal counts, since the second
    reaction force is an unknown too), are both structurally singular.
    """
    path = write(tmp_path, "singular.yaml", text)
    error = compile_error(path)
    assert isinstance(error, SingularSystemError)
    assert error.kind == "singular"
    assert error.location.file == str(path.resolve())
    assert str(error).startswith(f"{path.resolve()}:{error.location.line}: ")
    assert "structurally singular" in str(error)
    assert error.details["surplus"]
    for culprit in culprits:
        assert culprit in str(error)


# -- run time -------------------------------------------------------------------------------


def test_unknown_set_parameter(two_masses):
    """Overriding a parameter that does not exist raises UnknownNameError naming file, path and the closest."""
    with pytest.raises(UnknownNameError) as caught:
        two_masses.simulate(0.1, parameters={"m1.mass": 2.0})
    error = caught.value
    assert error.kind == "unknown_name"
    assert str(TWO_MASSES) in str(error)
    assert "'m1.mass'" in str(error)
    assert "did you mean 'm1.m'" in str(error)


def test_parameter_outside_bounds_in_yaml(tmp_path):
    """A negative mass in the YAML raises InputDataError at the component's line, naming the parameter."""
    path = write(
        tmp_path,
        "negative.yaml",
        """\
        components:
          wall: {type: fixed}
          m1: {type: mass, parameters: {m: -1.0}}
        connections:
          - [wall.flange, m1.flange]
        """,
    )
    error = compile_error(path)
    assert isinstance(error, InputDataError)
    assert error.kind == "input"
    assert_located(error, path, 3)
    assert error.location.component == "m1"
    assert "'m1.m'" in str(error)
    assert "outside its bounds" in str(error)


@pytest.mark.parametrize("value", ["true", "no", "[1.0, 2.0]", "{start: 1}"])
def test_a_parameter_that_is_not_a_number_in_yaml_is_refused(tmp_path, value):
    """``m: true`` is a mistake, not 1 kg: refused at the component's line, as a list or mapping is."""
    path = write(
        tmp_path,
        "not_a_number.yaml",
        f"""\
        components:
          wall: {{type: fixed}}
          m1: {{type: mass, parameters: {{m: {value}}}}}
        connections:
          - [wall.flange, m1.flange]
        """,
    )
    error = compile_error(path)
    assert isinstance(error, (InputDataError, SchemaError))
    assert_located(error, path, 3)
    assert "'m1.m'" in str(error) and "must be a number" in str(error)


@pytest.mark.parametrize("value", [-1.0, float("nan"), "heavy", True])
def test_parameter_outside_bounds_at_run_time(two_masses, value):
    """A bad override (negative, NaN, not a number) raises InputDataError naming the file and component."""
    with pytest.raises(InputDataError) as caught:
        two_masses.simulate(0.1, parameters={"m1.m": value})
    error = caught.value
    assert error.kind == "input"
    assert error.location.file == str(TWO_MASSES)
    assert error.location.component == "m1"
    assert str(error).startswith(f"{TWO_MASSES}: component 'm1': parameter 'm1.m'")


def test_integrator_failure_names_time_step_and_state(tmp_path):
    """der(x) = x**2 from x = 1 to t = 2 raises IntegratorError near t = 1, naming step and state."""
    path = write(tmp_path, "blow_up.yaml", BLOW_UP)
    model = acausal.load(path).compile()
    with pytest.raises(IntegratorError) as caught:
        model.simulate(2.0, sample_rate=10.0)
    error = caught.value
    assert error.kind == "integrator"
    assert error.details["time"] == pytest.approx(1.0, abs=1e-3)
    assert 0 < error.details["step"] < 1e-3
    assert error.details["state"] == "blow.x"
    text = str(error)
    assert str(path.resolve()) in text
    assert "t = 1 s" in text
    assert "blow.x" in text
    assert f"{error.details['step']:.3g}" in text


NO_STEADY_STATE = """\
description: der(x) = 1 + x**2 is never zero, so there is no steady state
components:
  blk:
    type: equations
    variables: {x: 1.0}
    equations:
      - der(x) = 1 + x**2
outputs: {x: blk.x}
initial: steady_state
"""

NO_REAL_SOLUTION = """\
description: y**2 = -1 - x**2 has no real solution, so the start cannot be initialised
components:
  blk:
    type: equations
    variables: {x: 1.0, y: 1.0}
    equations:
      - der(x) = -x
      - y**2 = -1 - x**2
outputs: {y: blk.y}
"""


def test_initialisation_without_steady_state(tmp_path):
    """``initial: steady_state`` with no equilibrium raises InitialisationError naming file and state."""
    path = write(tmp_path, "steady.yaml", NO_STEADY_STATE)
    model = acausal.load(path).compile()
    with pytest.raises(InitialisationError) as caught:
        model.simulate(1.0, sample_rate=10.0)
    error = caught.value
    assert error.kind == "initialisation"
    assert str(path.resolve()) in str(error)
    assert "der(blk.x)" in str(error)


def test_initialisation_failure_names_the_block(tmp_path):
    """Algebraic start equations with no real solution raise InitialisationError naming blk.y."""
    path = write(tmp_path, "no_solution.yaml", NO_REAL_SOLUTION)
    model = acausal.load(path).compile()
    with pytest.raises(InitialisationError) as caught:
        model.simulate(1.0, sample_rate=10.0)
    error = caught.value
    assert error.kind == "initialisation"
    assert str(path.resolve()) in str(error)
    assert "blk.y" in str(error)


# -- random broken assemblies ---------------------------------------------------------------

MUTATION_BASE = {
    "description": "a small assembly of every domain, mutated by the hypothesis test",
    "components": {
        "wall": {"type": "fixed"},
        "k": {"type": "spring", "parameters": {"c": 100.0}},
        "m1": {"type": "mass", "parameters": {"m": 1.0}, "start": {"flange.s": 0.1}},
        "push": {"type": "force_source"},
        "level": {"type": "constant", "parameters": {"value": 2.0}},
        "src": {"type": "sine_pressure", "parameters": {"mean": 2.0e6, "amplitude": 1.0e5}},
        "r": {"type": "laminar_restriction"},
        "ch": {"type": "chamber"},
        "drive": {"type": "position_source"},
        "k2": {"type": "spring", "parameters": {"c": 50.0}},
        "osc": {
            "type": "equations",
            "parameters": {"a": 1.0},
            "variables": {"x": 1.0},
            "ports": {"out": {"domain": "signal", "direction": "output"}},
            "equations": ["der(x) = -a*x", "out.u = x"],
        },
    },
    "connections": [
        ["wall.flange", "k.flange_a"],
        ["k.flange_b", "m1.flange", "push.flange", "k2.flange_b"],
        ["level.output", "push.force"],
        ["drive.flange", "k2.flange_a"],
        ["src.port", "r.a"],
        ["r.b", "ch.port"],
    ],
    "inputs": {"lift": {"to": "drive.position", "default": 0.0, "unit": "m"}},
    "outputs": {"s": "m1.flange.s", "p": "ch.port.p", "x": "osc.x"},
}
MECHANICAL_PORTS = [
    "wall.flange",
    "k.flange_a",
    "k.flange_b",
    "m1.flange",
    "push.flange",
    "drive.flange",
]
HYDRAULIC_PORTS = ["src.port", "r.a", "r.b", "ch.port"]
SIGNAL_PORTS = ["level.output", "push.force", "drive.position", "osc.out"]
SUB_ASSEMBLIES = [
    str(REPOSITORY / "assemblies" / "examples" / "suspension_stage.yaml"),
    str(REPOSITORY / "assemblies" / "examples" / "pendulum.yaml"),
    "suspension_stage.yaml",
    "mutant.yaml",
    "nowhere.yaml",
]
TYPE_NAMES = ["mass", "mas", "Mass", "spring", "chamber", "gain", "assembly", "equations", ""]
ODD_VALUES = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-5, 5),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
    st.lists(st.text(max_size=4), max_size=2),
    st.dictionaries(st.text(max_size=4), st.integers(), max_size=2),
)
EQUATIONS = st.sampled_from(
    [
        "der(x) = -a*x",
        "x = 2",
        "der(x) = __import__('os')",
        "der(x) = open('f')",
        "der(x) = y",
        "der(x) = (x",
        "x.__class__ = 1",
        "der(der(x)) = 1",
        "",
    ]
)
TEXT_SNIPPETS = st.one_of(
    st.sampled_from(
        [":", "[", "]", "{", "}", "-", " ", "  ", "\t", "\n", "#", "'", '"', ",", "&a", "*a"]
        + ["!!python/object/apply:os.system ['true']", "<<: ", "---\n", "\x00", "\ufeff"]
    ),
    st.text(max_size=4),
)
MUTATIONS = [
    "delete_key",
    "rename_type",
    "bogus_parameter",
    "drop_connection",
    "cross_domain",
    "duplicate_equation",
    "replace_equation",
    "replace_value",
    "rename_reference",
    "expose_port",
    "add_subassembly",
    "delete_text",
    "insert_text",
]
# Valid mutants beyond this many per session run only the symbolic passes (build_model),
# where every model error is raised; the numba compilation is the same for all of them.
FULL_COMPILES = 1
_full_compiles = 0


def _paths(node, prefix=()):
    """Every (path, value) of mappings and lists under ``node``, for picking something to mutate."""
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for key, value in items:
        yield prefix + (key,), value
        if isinstance(value, (dict, list)):
            yield from _paths(value, prefix + (key,))


def _parent(data, path):
    for key in path[:-1]:
        data = data[key]
    return data


def _add_connection(data: dict, node: list) -> None:
    """Append a connection node, unless an earlier mutation made ``connections`` a non-list."""
    connections = data.setdefault("connections", [])
    if isinstance(connections, list):
        connections.append(node)


def _mutate(data: dict, text_edits: list, draw) -> None:
    """Apply one random mutation, to the data or (recorded in ``text_edits``) to its YAML text."""
    kind = draw(st.sampled_from(MUTATIONS))
    components = data.get("components") if isinstance(data.get("components"), dict) else {}
    names = sorted(components, key=str)
    connections = data.get("connections") if isinstance(data.get("connections"), list) else []
    if kind == "delete_key":
        paths = [p for p, _ in _paths(data) if isinstance(_parent(data, p), dict)]
        path = draw(st.sampled_from(paths)) if paths else None
        if path:
            del _parent(data, path)[path[-1]]
    elif kind == "rename_type" and names:
        name = draw(st.sampled_from(names))
        if isinstance(components[name], dict):
            components[name]["type"] = draw(st.one_of(st.sampled_from(TYPE_NAMES), ODD_VALUES))
    elif kind == "bogus_parameter" and names:
        name = draw(st.sampled_from(names))
        if isinstance(components[name], dict):
            parameters = components[name].setdefault("parameters", {})
            if isinstance(parameters, dict):
                key = draw(st.sampled_from(["bogus", "mass", "m", "c", "a", "value", "1"]))
                parameters[key] = draw(st.one_of(st.floats(-10, 10), ODD_VALUES))
    elif kind == "drop_connection" and connections:
        del connections[draw(st.integers(0, len(connections) - 1))]
    elif kind == "cross_domain":
        first = draw(st.sampled_from(MECHANICAL_PORTS + SIGNAL_PORTS))
        _add_connection(data, [first, draw(st.sampled_from(HYDRAULIC_PORTS))])
    elif kind in ("duplicate_equation", "replace_equation"):
        osc = components.get("osc")
        if isinstance(osc, dict) and isinstance(osc.get("equations"), list) and osc["equations"]:
            if kind == "duplicate_equation":
                osc["equations"].append(draw(st.sampled_from(osc["equations"])))
            else:
                index = draw(st.integers(0, len(osc["equations"]) - 1))
                osc["equations"][index] = draw(EQUATIONS)
    elif kind == "replace_value":
        paths = [p for p, _ in _paths(data)]
        if paths:
            path = draw(st.sampled_from(paths))
            _parent(data, path)[path[-1]] = draw(ODD_VALUES)
    elif kind == "rename_reference":
        references = [p for p, v in _paths(data) if isinstance(v, str) and "." in v]
        if references:
            path = draw(st.sampled_from(references))
            _parent(data, path)[path[-1]] = draw(
                st.sampled_from(["m1.flang", "m1", "nobody.port", "osc.y", "m1.flange.f", ".", ""])
            )
    elif kind == "expose_port":
        ports = data.setdefault("ports", {})
        if isinstance(ports, dict):  # not if an earlier mutation replaced it
            ports[draw(st.sampled_from(["base", "rod"]))] = draw(
                st.sampled_from(MECHANICAL_PORTS + HYDRAULIC_PORTS + SIGNAL_PORTS + ["m1.v"])
            )
    elif kind == "add_subassembly" and isinstance(data.get("components"), dict):
        part = {"type": "assembly", "file": draw(st.sampled_from(SUB_ASSEMBLIES))}
        if draw(st.booleans()):
            part["parameters"] = {
                draw(st.sampled_from(["body.m", "spring.c", "bogus.x", "body"])): 1.0
            }
        data["components"]["part"] = part
        if draw(st.booleans()):
            _add_connection(
                data, [draw(st.sampled_from(["part.base", "part.rod", "part"])), "m1.flange"]
            )
    elif kind == "delete_text":
        text_edits.append(("delete", draw(st.integers(0, 10_000)), draw(st.integers(1, 6))))
    elif kind == "insert_text":
        text_edits.append(("insert", draw(st.integers(0, 10_000)), draw(TEXT_SNIPPETS)))


def _edit_text(text: str, edits: list) -> str:
    for kind, position, argument in edits:
        position %= len(text) + 1
        if kind == "delete":
            text = text[:position] + text[position + argument :]
        else:
            text = text[:position] + argument + text[position:]
    return text


@pytest.fixture(scope="module")
def mutants_folder(tmp_path_factory):
    return tmp_path_factory.mktemp("mutants")


def test_mutation_base_is_valid(mutants_folder):
    """The unmutated base assembly compiles, so every failure of a mutant is due to the mutation."""
    path = mutants_folder / "base.yaml"
    path.write_text(yaml.safe_dump(MUTATION_BASE, sort_keys=False, default_flow_style=None))
    from acausal.compile.build import build_model
    from acausal.compile.pipeline import PassTimer

    build_model(acausal.load(path), PassTimer(), {"close_exposed_ports": False})


@settings(
    max_examples=max(100, settings.default.max_examples),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(data=st.data())
def test_random_broken_assemblies_raise_only_located_acausal_errors(mutants_folder, data):
    """Random mutations of a valid assembly compile or raise an AcausalError with a file, nothing else.

    Mutations: delete a key anywhere, rename a component type, add a bogus or
    badly typed parameter, drop a connection, connect across domains,
    duplicate or replace a text equation, replace any value by one of another
    type, break a dotted reference, and delete or insert characters in the YAML
    text. A mutant that loads is compiled: through numba for the first one of
    the session, through all symbolic passes (``build_model``, where model
    errors are raised) for the rest, to keep the test cheap.
    """
    global _full_compiles
    mutated = copy.deepcopy(MUTATION_BASE)
    edits: list = []
    for _ in range(data.draw(st.integers(1, 3), label="mutations")):
        _mutate(mutated, edits, data.draw)
    text = _edit_text(yaml.safe_dump(mutated, sort_keys=False, default_flow_style=None), edits)
    path = mutants_folder / "mutant.yaml"
    path.write_text(text, encoding="utf-8")
    try:
        assembly = acausal.load(path)
        if _full_compiles < FULL_COMPILES:
            _full_compiles += 1
            assembly.compile()
        else:
            from acausal.compile.build import build_model
            from acausal.compile.pipeline import PassTimer

            build_model(assembly, PassTimer(), {"close_exposed_ports": bool(assembly.ports)})
        event("valid")
    except AcausalError as error:
        event(type(error).__name__)
        assert error.location.file, f"{type(error).__name__} without a file: {error}"
        assert str(error)
        assert error.kind


def test_a_file_name_with_a_line_break_gives_a_one_line_error(tmp_path):
    """The location prefix escapes the file name, so the message stays one line."""
    path = write(tmp_path, "two\nlines.yaml", "components: [\n")
    error = compile_error(path)
    assert "\n" not in str(error)
    assert "two\\nlines.yaml:" in str(error)


def test_a_zero_mass_names_the_expression_it_makes_infinite(two_masses, recwarn):
    """m = 0 is inside the bounds [0, inf) but 1/m is not finite: named, without a numpy warning."""
    with pytest.raises(InputDataError) as caught:
        two_masses.simulate(0.1, parameters={"m1.m": 0.0})
    assert "not finite: 1/m1.m" in str(caught.value)
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)]
