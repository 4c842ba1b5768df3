"""Loading YAML with line numbers, the schema helpers, and the file search rule."""

from __future__ import annotations

import copy
import importlib
import sys
import textwrap
from pathlib import Path

import pytest

from acausal.errors import Location, MissingFileError, SchemaError, YamlSyntaxError
from acausal.model.paths import installed_folders, resolve_path
from acausal.model.schema import (
    check_keys,
    expect_mapping,
    expect_number,
    expect_sequence,
    expect_string,
)
from acausal.model.yaml_source import Document, LocatedMapping, LocatedSequence, load_yaml


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text).lstrip("\n"), encoding="utf-8")
    return path


QUARTER_CAR = """
name: quarter car            # line 1
components:                  # line 2
  body:                      # line 3
    type: mass               # line 4
    parameters: {m: 400.0}   # line 5
  spring:                    # line 6
    type: spring             # line 7
connections:                 # line 8
  - [body.flange, spring.a]  # line 9
  -                          # line 10
    - spring.b               # line 11
    - ground                 # line 12
outputs:                     # line 13
  x: body.s                  # line 14
"""


# ---------------------------------------------------------------------------
# load_yaml


def test_load_gives_the_tree_with_plain_scalars(tmp_path):
    document = load_yaml(write(tmp_path, "car.yaml", QUARTER_CAR))
    assert isinstance(document, Document)
    data = document.data
    assert data == {
        "name": "quarter car",
        "components": {
            "body": {"type": "mass", "parameters": {"m": 400.0}},
            "spring": {"type": "spring"},
        },
        "connections": [["body.flange", "spring.a"], ["spring.b", "ground"]],
        "outputs": {"x": "body.s"},
    }
    assert type(data["name"]) is str
    assert type(data["components"]["body"]["parameters"]["m"]) is float


def test_every_mapping_key_and_item_knows_its_line(tmp_path):
    path = write(tmp_path, "car.yaml", QUARTER_CAR)
    data = load_yaml(path).data
    file = str(path.resolve())
    assert isinstance(data, LocatedMapping)
    assert data.location == Location(file=file, line=1)
    assert data.location_of("components") == Location(file=file, line=2)
    components = data["components"]
    assert isinstance(components, LocatedMapping)
    assert components.location.line == 3
    assert components.location_of("spring").line == 6
    assert components["body"].location_of("parameters").line == 5
    assert components["body"]["parameters"].location.line == 5
    connections = data["connections"]
    assert isinstance(connections, LocatedSequence)
    assert connections.location.line == 9
    assert [connections.location_of(index).line for index in range(2)] == [9, 11]
    assert connections.location_of(-1).line == 11
    assert [connections[1].location_of(index).line for index in range(2)] == [11, 12]
    assert data.location_of("outputs").line == 13


def test_unknown_key_or_index_falls_back_to_the_container(tmp_path):
    data = load_yaml(write(tmp_path, "car.yaml", QUARTER_CAR)).data
    assert data["components"].location_of("damper") == data["components"].location
    assert data["connections"].location_of(7) == data["connections"].location


def test_path_is_resolved_and_text_kept_exactly(tmp_path, monkeypatch):
    text = "a: 1\r\nb: [2, 3]\r\n# trailing comment\r\n"
    (tmp_path / "crlf.yaml").write_bytes(text.encode("utf-8"))
    monkeypatch.chdir(tmp_path)
    document = load_yaml("crlf.yaml")
    assert document.path == (tmp_path / "crlf.yaml").resolve()
    assert document.path.is_absolute()
    assert document.text == text
    assert document.data == {"a": 1, "b": [2, 3]}
    assert document.data.location_of("b").line == 2
    assert document.location(4) == Location(file=str(document.path), line=4)


def test_merge_keys_work_and_explicit_keys_override(tmp_path):
    path = write(
        tmp_path,
        "merge.yaml",
        """
        defaults: &defaults
          c: 1.0
          k: 2.0
        damper:
          type: damper
          <<: *defaults
          c: 3.0
        """,
    )
    damper = load_yaml(path).data["damper"]
    assert damper == {"type": "damper", "c": 3.0, "k": 2.0}
    assert list(damper) == ["type", "c", "k"] or list(damper) == ["type", "k", "c"]
    assert list(damper)[0] == "type"
    assert damper.location_of("c").line == 7
    assert damper.location_of("k").line == 3


def test_anchors_and_aliases_share_the_value(tmp_path):
    path = write(tmp_path, "alias.yaml", "a: &x [1, 2]\nb: *x\n")
    data = load_yaml(path).data
    assert data["a"] == data["b"] == [1, 2]


@pytest.mark.parametrize(
    "text",
    [
        "a: 1\nb: 2\na: 3\n",
        "outer:\n  m: 1\n  k: 2\n  m: 4\n",
        "list:\n  - {x: 1, x: 2}\n",
    ],
)
def test_duplicate_keys_are_an_error(tmp_path, text):
    path = write(tmp_path, "duplicate.yaml", text)
    with pytest.raises(SchemaError) as caught:
        load_yaml(path)
    message = str(caught.value)
    assert "duplicate key" in message
    assert message.startswith(f"{path.resolve()}:")
    assert "already set at line" in caught.value.hint


def test_duplicate_key_names_both_lines(tmp_path):
    path = write(tmp_path, "duplicate.yaml", "a: 1\nb: 2\na: 3\n")
    with pytest.raises(SchemaError) as caught:
        load_yaml(path)
    assert caught.value.location.line == 3
    assert "line 1" in caught.value.hint


@pytest.mark.parametrize(
    ("text", "line", "column", "hint_fragment"),
    [
        ("a:\n\t- 1\n", 2, 1, "tabs"),
        ("a: b: c\n", 1, 5, "quote"),
        ("a: [1, 2\nb: 3\n", 2, 2, "comma"),
        ("a: 1\n---\nb: 2\n", 2, 1, "'---'"),
        ("a: *nothing\n", 1, 4, "anchor"),
        ('a: "unclosed\n', 2, 1, "quote"),
    ],
)
def test_malformed_yaml_names_file_line_and_column(tmp_path, text, line, column, hint_fragment):
    path = write(tmp_path, "bad.yaml", text)
    with pytest.raises(YamlSyntaxError) as caught:
        load_yaml(path)
    error = caught.value
    message = str(error)
    assert message.startswith(f"{path.resolve()}:{line}: ")
    assert f"line {line}, column {column}" in message
    assert hint_fragment in error.hint
    assert error.details["column"] == column
    assert error.__cause__ is None and error.__suppress_context__


def test_python_tags_are_refused_and_not_run(tmp_path):
    marker = tmp_path / "marker"
    path = write(
        tmp_path,
        "evil.yaml",
        f"a: !!python/object/apply:os.system ['touch {marker}']\n",
    )
    # The tag is file text, so it is not quoted; the hint names the rule.
    with pytest.raises(YamlSyntaxError, match=r"constructor for the tag.*!!python/\.\.\."):
        load_yaml(path)
    assert not marker.exists()


def test_control_characters_are_a_syntax_error(tmp_path):
    path = tmp_path / "control.yaml"
    path.write_text("a: 1\nb: \x07\n", encoding="utf-8")
    with pytest.raises(YamlSyntaxError) as caught:
        load_yaml(path)
    assert caught.value.location.line == 2


def test_non_utf8_text_is_a_syntax_error_with_the_line(tmp_path):
    path = tmp_path / "latin1.yaml"
    path.write_bytes("a: 1\nname: Müller\n".encode("latin-1"))
    with pytest.raises(YamlSyntaxError, match="UTF-8") as caught:
        load_yaml(path)
    assert caught.value.location.line == 2


@pytest.mark.parametrize("text", ["", "\n\n", "# only a comment\n", "---\n"])
def test_an_empty_document_is_a_schema_error(tmp_path, text):
    path = tmp_path / "empty.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(SchemaError, match="empty"):
        load_yaml(path)


@pytest.mark.parametrize(
    ("text", "what"), [("- a\n- b\n", "a list"), ("42\n", "a number"), ("hello\n", "text")]
)
def test_a_top_level_that_is_not_a_mapping_is_a_schema_error(tmp_path, text, what):
    path = tmp_path / "top.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(SchemaError, match="top level must be a mapping") as caught:
        load_yaml(path)
    assert what in str(caught.value)


def test_a_complex_key_is_a_schema_error(tmp_path):
    path = write(tmp_path, "key.yaml", "? [a, b]\n: 1\n")
    with pytest.raises(SchemaError, match="plain value"):
        load_yaml(path)


def test_a_missing_file_is_a_missing_file_error(tmp_path):
    with pytest.raises(MissingFileError, match="no such file") as caught:
        load_yaml(tmp_path / "nope.yaml")
    assert caught.value.location.file == str((tmp_path / "nope.yaml").resolve())


def test_a_folder_is_a_missing_file_error(tmp_path):
    with pytest.raises(MissingFileError, match="folder"):
        load_yaml(tmp_path)


def test_located_containers_copy_with_their_locations():
    where = Location(file="f.yaml", line=3)
    mapping = LocatedMapping({"a": 1}, location=where, key_locations={"a": where})
    assert mapping.copy().location_of("a") == where
    assert copy.deepcopy(mapping).location_of("a") == where
    sequence = LocatedSequence([1, 2], location=where, item_locations=[where, where])
    assert sequence.copy().location_of(1) == where
    assert copy.deepcopy(sequence).location == where
    assert LocatedMapping(a=1) == {"a": 1} and LocatedMapping().location is None


# ---------------------------------------------------------------------------
# Schema helpers

HERE = Location(file="car.yaml", line=7)


def test_expect_mapping_and_sequence():
    assert expect_mapping({"a": 1}, "components", HERE) == {"a": 1}
    assert expect_sequence([1], "connections", HERE) == [1]
    with pytest.raises(SchemaError) as caught:
        expect_mapping([1, 2], "components.body.parameters", HERE)
    message = str(caught.value)
    assert message.startswith("car.yaml:7: ")
    assert "'components.body.parameters' must be a mapping" in message
    assert "a list" in message
    with pytest.raises(SchemaError, match="'connections' must be a list, but it is empty"):
        expect_sequence(None, "connections", HERE)


def test_a_located_value_supplies_its_own_location_when_none_is_given():
    mapping = LocatedMapping(location=HERE)
    with pytest.raises(SchemaError) as caught:
        expect_sequence(mapping, "connections")
    assert caught.value.location == HERE


@pytest.mark.parametrize(
    ("value", "number"),
    [(3, 3.0), (2.5, 2.5), ("1e-6", 1e-6), ("-2.5E+3", -2500.0), (" .5 ", 0.5), ("1.0e6", 1e6)],
)
def test_expect_number_accepts_numbers_and_numeric_text(value, number):
    result = expect_number(value, "parameters.c", HERE)
    assert result == number and type(result) is float


@pytest.mark.parametrize(
    ("value", "fragment"),
    [
        (True, "true/false"),
        (False, "true/false"),
        ("abc", "the text 'abc'"),
        ("nan", "the text 'nan'"),
        ("1_000", "the text '1_000'"),
        (None, "empty"),
        ([1], "a list"),
        (float("inf"), "finite"),
        (float("nan"), "finite"),
    ],
)
def test_expect_number_refuses_the_rest(value, fragment):
    with pytest.raises(SchemaError) as caught:
        expect_number(value, "parameters.c", HERE)
    assert fragment in str(caught.value)
    assert "'parameters.c'" in str(caught.value)
    assert str(caught.value).startswith("car.yaml:7: ")


def test_expect_number_can_allow_infinity():
    assert expect_number(float("inf"), "limit", HERE, finite=False) == float("inf")


def test_yaml_reads_1e_minus_6_as_text_and_expect_number_fixes_it(tmp_path):
    data = load_yaml(write(tmp_path, "numbers.yaml", "a: 1e-6\nb: 1.0e-6\nc: yes\n")).data
    assert data["a"] == "1e-6" and data["b"] == 1e-6
    assert expect_number(data["a"], "a", data.location_of("a")) == 1e-6
    with pytest.raises(SchemaError, match="yes/no"):
        expect_number(data["c"], "c", data.location_of("c"))


def test_expect_string():
    assert expect_string("mass", "components.body.type", HERE) == "mass"
    assert expect_string("", "description", HERE, allow_empty=True) == ""
    with pytest.raises(SchemaError, match="must be text, but it is the number 12"):
        expect_string(12, "components.body.type", HERE)
    with pytest.raises(SchemaError, match="must not be empty"):
        expect_string("  ", "components.body.type", HERE)


def test_check_keys_suggests_the_closest_allowed_key(tmp_path):
    path = write(tmp_path, "typo.yaml", "type: mass\nparamters: {m: 1}\n")
    data = load_yaml(path).data
    check_keys(data, ["type", "paramters"], "components.body", required=["type"])
    with pytest.raises(SchemaError) as caught:
        check_keys(data, ["type", "parameters", "start"], "components.body")
    error = caught.value
    assert str(error).startswith(f"{path.resolve()}:2: ")
    assert "unknown key 'paramters' in 'components.body'" in str(error)
    assert "did you mean 'parameters'?" in error.hint
    assert "allowed keys: type, parameters, start" in error.hint
    assert error.details["suggestion"] == "parameters"


def test_check_keys_without_a_close_match_lists_the_allowed_keys():
    with pytest.raises(SchemaError) as caught:
        check_keys({"zzz": 1}, ["type"], "components.body")
    assert "did you mean" not in caught.value.hint
    assert "allowed keys: type" in caught.value.hint


def test_check_keys_explains_a_key_yaml_read_as_a_boolean(tmp_path):
    data = load_yaml(write(tmp_path, "bool.yaml", "type: mass\non: 1\n")).data
    with pytest.raises(SchemaError, match="keys must be text") as caught:
        check_keys(data, ["type", "on"], "components.body")
    assert "quotes" in caught.value.hint
    assert caught.value.location.line == 2


def test_check_keys_reports_a_missing_required_key(tmp_path):
    path = tmp_path / "missing.yaml"
    path.write_text("# a body\n\nparameters: {}\n", encoding="utf-8")
    data = load_yaml(path).data
    with pytest.raises(SchemaError, match="missing key 'type' in 'components.body'") as caught:
        check_keys(data, ["parameters"], "components.body", required=["type"])
    assert caught.value.location.line == 3


# ---------------------------------------------------------------------------
# resolve_path


@pytest.fixture
def installed(tmp_path, monkeypatch):
    """Stand-in ``assemblies`` and ``catalogs`` packages on sys.path."""
    site = tmp_path / "site"
    for package in ("assemblies", "catalogs"):
        write(site, f"{package}/__init__.py", "")
    monkeypatch.syspath_prepend(str(site))
    for package in ("assemblies", "catalogs"):
        monkeypatch.delitem(sys.modules, package, raising=False)
    importlib.invalidate_caches()
    return site


def test_a_relative_path_resolves_against_the_referring_file_first(tmp_path, monkeypatch):
    model = write(tmp_path, "models/car.yaml", "a: 1\n")
    beside = write(tmp_path, "models/parts/damper.yaml", "a: 1\n")
    write(tmp_path, "cwd/parts/damper.yaml", "a: 1\n")
    monkeypatch.chdir(tmp_path / "cwd")
    assert resolve_path("parts/damper.yaml", model) == beside.resolve()


def test_then_against_the_working_directory(tmp_path, monkeypatch):
    model = write(tmp_path, "models/car.yaml", "a: 1\n")
    in_cwd = write(tmp_path, "cwd/parts/damper.yaml", "a: 1\n")
    monkeypatch.chdir(tmp_path / "cwd")
    assert resolve_path("parts/damper.yaml", model) == in_cwd.resolve()
    assert resolve_path("parts/damper.yaml") == in_cwd.resolve()


def test_then_against_the_installed_folders(tmp_path, monkeypatch, installed):
    in_catalogs = write(installed, "catalogs/dampers.yaml", "a: 1\n")
    monkeypatch.chdir(tmp_path)
    assert resolve_path("dampers.yaml", kind="catalogue") == in_catalogs.resolve()
    assert resolve_path("dampers.yaml", kind="assembly") == in_catalogs.resolve()


def test_kind_orders_the_installed_folders(tmp_path, monkeypatch, installed):
    in_assemblies = write(installed, "assemblies/shared.yaml", "a: 1\n")
    in_catalogs = write(installed, "catalogs/shared.yaml", "a: 1\n")
    monkeypatch.chdir(tmp_path)
    assert resolve_path("shared.yaml", kind="assembly") == in_assemblies.resolve()
    assert resolve_path("shared.yaml") == in_assemblies.resolve()
    assert resolve_path("shared.yaml", kind="catalogue") == in_catalogs.resolve()
    assert resolve_path("shared.yaml", kind="catalog") == in_catalogs.resolve()
    assert installed_folders("catalogue") == [installed / "catalogs", installed / "assemblies"]


def test_an_absolute_path_is_used_as_is(tmp_path, monkeypatch):
    target = write(tmp_path, "elsewhere/x.yaml", "a: 1\n")
    monkeypatch.chdir(tmp_path)
    assert resolve_path(str(target), tmp_path / "models" / "car.yaml") == target.resolve()
    with pytest.raises(MissingFileError) as caught:
        resolve_path(tmp_path / "elsewhere" / "none.yaml", tmp_path / "car.yaml")
    assert caught.value.details["tried"] == [str(tmp_path / "elsewhere" / "none.yaml")]


def test_a_missing_file_lists_every_place_tried_in_order(tmp_path, monkeypatch, installed):
    model = write(tmp_path, "models/car.yaml", "a: 1\n")
    (tmp_path / "cwd").mkdir()
    monkeypatch.chdir(tmp_path / "cwd")
    where = Location(file=str(model), line=9)
    with pytest.raises(MissingFileError) as caught:
        resolve_path("dampers.yaml", model, kind="catalogue", where=where)
    error = caught.value
    expected = [
        str(tmp_path / "models" / "dampers.yaml"),
        str(tmp_path / "cwd" / "dampers.yaml"),
        str(installed / "catalogs" / "dampers.yaml"),
        str(installed / "assemblies" / "dampers.yaml"),
    ]
    assert error.details["tried"] == expected
    message = str(error)
    assert message.startswith(f"{model}:9: ")
    assert "cannot find the catalogue file 'dampers.yaml'" in message
    positions = [message.index(place) for place in expected]
    assert positions == sorted(positions)


def test_a_missing_file_names_the_referring_file_without_a_location(tmp_path, monkeypatch):
    model = write(tmp_path, "car.yaml", "a: 1\n")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(MissingFileError) as caught:
        resolve_path("none.yaml", model)
    assert str(caught.value).startswith(f"{model}: ")


def test_a_folder_of_that_name_is_not_a_match(tmp_path, monkeypatch):
    (tmp_path / "parts.yaml").mkdir()
    monkeypatch.chdir(tmp_path)
    with pytest.raises(MissingFileError, match="a folder, not a file"):
        resolve_path("parts.yaml")


def test_the_real_installed_folders_are_found_without_importing(monkeypatch):
    for package in ("assemblies", "catalogs"):
        monkeypatch.delitem(sys.modules, package, raising=False)
    folders = installed_folders("assembly")
    assert [folder.name for folder in folders] == ["assemblies", "catalogs"]
    assert all((folder / "__init__.py").is_file() for folder in folders)
    assert "assemblies" not in sys.modules and "catalogs" not in sys.modules


def test_an_unknown_kind_is_a_programming_error():
    with pytest.raises(ValueError, match="kind"):
        resolve_path("x.yaml", kind="sausage")
