"""Reading YAML model files with the line of every mapping, key and list item.

Assemblies and catalogues are YAML. Every error about them must point at the
line that caused it, so :func:`load_yaml` parses with a safe loader (never full
loading: no Python objects, no ``!!python/...`` tags) that records where each
mapping, key and list item was written. Mappings come back as
:class:`LocatedMapping` and lists as :class:`LocatedSequence`, which behave as
``dict`` and ``list`` but also answer ``location_of(key)``. Scalars stay plain
Python values.

Parsing is bounded, because a model file may be any path and any content: a
file above :data:`MAX_YAML_BYTES` is refused unread, nesting deeper than
:data:`MAX_YAML_DEPTH` and documents of more than :data:`MAX_YAML_NODES` values
(an alias counted as the values it stands for, so a "billion laughs" file stops
at once) are refused while composing, each with a located error.

The loaders built on top check the shape of each value with
:mod:`acausal.model.schema`.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from acausal.errors import InputDataError, Location, SchemaError, YamlSyntaxError, shorten
from acausal.files import read_text
from acausal.model.schema import describe_value

__all__ = [
    "Document",
    "LocatedMapping",
    "LocatedSequence",
    "load_yaml",
    "plain",
]

#: The largest YAML file read, in bytes. The shipped assemblies and catalogues
#: are below 30 kB; this leaves a hundredfold margin and keeps the scan (pure
#: Python, to record every line) under 3 s.
MAX_YAML_BYTES = 4 * 2**20
#: The deepest nesting of mappings and lists. Models nest a handful of levels;
#: the composer recurses per level, and Python's stack is some 1000 frames.
MAX_YAML_DEPTH = 200
#: The most values (mappings, lists and scalars) in a document, an alias counted
#: as the values it repeats. The largest shipped file holds about 300; 50,000
#: compose in some 2 s and 50 MB.
MAX_YAML_NODES = 50_000
#: The most digits of an integer: Python refuses to convert more than 4300, and
#: no parameter or code needs more than a few.
MAX_INTEGER_DIGITS = 100


class LocatedMapping(dict):
    """A ``dict`` that knows where it, and each of its keys, was written.

    Parameters
    ----------
    *args, **kwargs:
        As for ``dict``.
    location:
        Where the mapping starts (file and line), or ``None`` if unknown.
    key_locations:
        The location of each key, for keys whose line is known.

    Attributes
    ----------
    is_document:
        Whether this is a file's top level (set by :func:`load_yaml`), where
        :func:`check_keys` first asks whether the file is of the expected kind.
    """

    def __init__(
        self,
        *args: Any,
        location: Location | None = None,
        key_locations: Mapping[Any, Location] | None = None,
        **kwargs: Any,
    ):
        super().__init__(*args, **kwargs)
        self.location = location
        self.key_locations: dict[Any, Location] = dict(key_locations or {})
        self.is_document = False

    def location_of(self, key: Any) -> Location | None:
        """The location of ``key``, or of the mapping itself if the key's is unknown.

        Falling back to the mapping's own location lets an error about a
        *missing* key still point at the mapping that should have held it.
        """
        return self.key_locations.get(key, self.location)

    def copy(self) -> LocatedMapping:
        return LocatedMapping(self, location=self.location, key_locations=self.key_locations)


class LocatedSequence(list):
    """A ``list`` that knows where it, and each of its items, was written.

    Parameters
    ----------
    iterable:
        The items, as for ``list``.
    location:
        Where the list starts (file and line), or ``None`` if unknown.
    item_locations:
        The location of each item, in order.
    """

    def __init__(
        self,
        iterable: Iterable[Any] = (),
        location: Location | None = None,
        item_locations: Iterable[Location] = (),
    ):
        super().__init__(iterable)
        self.location = location
        self.item_locations: list[Location] = list(item_locations)

    def location_of(self, index: int) -> Location | None:
        """The location of item ``index`` (negative indices count from the end).

        Falls back to the list's own location if the item's is unknown or the
        index is out of range.
        """
        try:
            return self.item_locations[index]
        except IndexError:
            return self.location

    def copy(self) -> LocatedSequence:
        return LocatedSequence(self, location=self.location, item_locations=self.item_locations)


@dataclass(frozen=True)
class Document:
    """A parsed YAML file.

    Attributes
    ----------
    path:
        The file, resolved to an absolute path.
    text:
        The file's exact text (decoded from UTF-8, line endings untouched), so the
        compiler can hash it.
    data:
        The parsed tree: a :class:`LocatedMapping` at the top.
    """

    path: Path
    text: str
    data: LocatedMapping

    def location(self, line: int | None = None) -> Location:
        """A location in this file, at ``line`` if given."""
        return Location(file=str(self.path), line=line)


# ---------------------------------------------------------------------------
# The loader


_MERGE_TAG = "tag:yaml.org,2002:merge"
_MERGE_MARK = object()  # stands for where '<<' was written, in a mapping's key order


class _LocatingLoader(yaml.SafeLoader):
    """A SafeLoader that builds located mappings and lists and refuses duplicate keys.

    It also bounds the document while composing it: the nesting depth, and the
    number of values with each alias counted as the size of what it refers to.
    """

    def __init__(self, text: str, file: str):
        super().__init__(text)
        self.file = file
        self.depth = 0
        self.values = 0
        self.anchored_sizes: dict[int, int] = {}  # id of an anchored node: its values

    def location_of_node(self, node: yaml.Node) -> Location:
        return self.location_of_mark(node.start_mark)

    def location_of_mark(self, mark: yaml.Mark) -> Location:
        return Location(file=self.file, line=mark.line + 1)

    def compose_node(self, parent: yaml.Node | None, index: Any) -> yaml.Node:
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            node = super().compose_node(parent, index)
            if id(node) not in self.anchored_sizes:
                # The alias stands inside what it names: the value would be infinite.
                raise SchemaError(
                    "an alias refers to the mapping or list that contains it",
                    location=self.location_of_mark(event.start_mark),
                    hint="an alias (*name) may only repeat a value written before it",
                )
            self._count(self.anchored_sizes[id(node)], event.start_mark)
            return node
        if self.depth >= MAX_YAML_DEPTH:
            raise InputDataError(
                f"the file nests mappings and lists more than {MAX_YAML_DEPTH} levels deep",
                location=self.location_of_mark(event.start_mark),
                hint="a model nests a few levels: is this the file you meant?",
            )
        before = self.values
        self._count(1, event.start_mark)
        self.depth += 1
        node = super().compose_node(parent, index)
        self.depth -= 1
        if event.anchor is not None:
            self.anchored_sizes[id(node)] = self.values - before
        return node

    def _count(self, values: int, mark: yaml.Mark) -> None:
        """Add ``values`` to the document's count, refusing it beyond the budget."""
        self.values += values
        if self.values > MAX_YAML_NODES:
            raise InputDataError(
                f"the file holds more than {MAX_YAML_NODES:,} values "
                "(counting each alias as the values it repeats)",
                location=self.location_of_mark(mark),
                hint="a model holds a few thousand: is this the file you meant, "
                "or do aliases (*name) repeat each other?",
            )


def _construct_integer(loader: _LocatingLoader, node: yaml.ScalarNode) -> int:
    # Python refuses to convert (or print) integers beyond 4300 digits with an
    # exception of its own; nothing in a model needs more than a few.
    if len(node.value) > MAX_INTEGER_DIGITS:
        raise SchemaError(
            f"the integer has more than {MAX_INTEGER_DIGITS} digits",
            location=loader.location_of_node(node),
            hint="write a number of a sensible size, e.g. 1.5e120",
        )
    return loader.construct_yaml_int(node)


def _construct_located_mapping(loader: _LocatingLoader, node: yaml.MappingNode):
    mapping = LocatedMapping(location=loader.location_of_node(node))
    # Yield the empty mapping first, as PyYAML's own constructors do, so that
    # anchors referring back to it and deep nesting work without recursion.
    yield mapping
    first_seen: dict[Any, int] = {}
    for key_node, _ in node.value:
        if key_node.tag == _MERGE_TAG:
            continue
        key = loader.construct_object(key_node, deep=True)
        key_location = loader.location_of_node(key_node)
        try:
            hash(key)
        except TypeError:
            raise SchemaError(
                f"a key must be a plain value (text or a number), not {describe_value(key)}",
                location=key_location,
                hint="remove the '?' complex key or put the key in quotes",
            ) from None
        if key in first_seen:
            raise SchemaError(
                f"duplicate key '{shorten(key)}' in the mapping that starts at line "
                f"{mapping.location.line}",
                location=key_location,
                hint=f"the key is already set at line {first_seen[key]}; "
                "YAML would silently keep only the last one, so remove or rename one",
            )
        first_seen[key] = key_location.line
    has_merge = any(key_node.tag == _MERGE_TAG for key_node, _ in node.value)
    written_order = [
        _MERGE_MARK if key_node.tag == _MERGE_TAG else loader.construct_object(key_node)
        for key_node, _ in node.value
    ]
    # Merge keys ("<<: *defaults") are expanded here; explicit keys come after the
    # merged ones, so they override them, as YAML specifies.
    loader.flatten_mapping(node)
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        mapping[key] = loader.construct_object(value_node, deep=False)
        mapping.key_locations[key] = loader.location_of_node(key_node)
    if has_merge:
        # Keep the keys in the order written, the merged ones where '<<' stood, so
        # that errors about "the first unknown key" follow the file.
        explicit = set(first_seen)
        merged = [key for key in mapping if key not in explicit]
        order: list[Any] = []
        for key in written_order:
            if key is _MERGE_MARK:
                order.extend(merged)
                merged = []
            else:
                order.append(key)
        items = [(key, mapping[key]) for key in order]
        mapping.clear()
        mapping.update(items)


def _construct_located_sequence(loader: _LocatingLoader, node: yaml.SequenceNode):
    sequence = LocatedSequence(location=loader.location_of_node(node))
    yield sequence
    for item_node in node.value:
        sequence.append(loader.construct_object(item_node, deep=False))
        sequence.item_locations.append(loader.location_of_node(item_node))


_LocatingLoader.add_constructor("tag:yaml.org,2002:map", _construct_located_mapping)
_LocatingLoader.add_constructor("tag:yaml.org,2002:seq", _construct_located_sequence)
_LocatingLoader.add_constructor("tag:yaml.org,2002:int", _construct_integer)


# Plain-word explanations of PyYAML's commonest complaints, matched on its message.
_SYNTAX_HINTS = [
    ("'\\t'", "YAML indentation must use spaces, not tabs"),
    (
        "mapping values are not allowed here",
        "a ':' appears where a value was expected: quote values that contain ': ', "
        "or check that this line is indented like its neighbours",
    ),
    (
        "could not find expected ':'",
        "a key is missing its ':', or a line is indented differently from its neighbours",
    ),
    ("expected <block end>", "the indentation is inconsistent: align keys of the same level"),
    ("but found another document", "a file holds one document: remove the extra '---'"),
    (
        "could not determine a constructor",
        "tags such as !!python/... are not allowed: write plain values",
    ),
    ("found undefined alias", "define the anchor (&name) before using it (*name)"),
    (
        "found unknown escape character",
        "in double quotes a backslash starts an escape: use single quotes, or write '\\\\'",
    ),
    ("expected ',' or ']'", "a [ list ] is not closed, or an item in it is missing a comma"),
    ("expected ',' or '}'", "a { mapping } is not closed, or an entry is missing a comma"),
    ("found unexpected end of stream", "a quote is not closed"),
    ("special characters are not allowed", "remove the control character from the file"),
]
_DEFAULT_SYNTAX_HINT = "check the indentation, the colons and the quoting around this line"


def _syntax_hint(problem: str) -> str:
    for fragment, hint in _SYNTAX_HINTS:
        if fragment in problem:
            return hint
    return _DEFAULT_SYNTAX_HINT


def _line_and_column(text: str, position: int) -> tuple[int, int]:
    """1-based line and column of a character offset."""
    before = text[:position]
    line = before.count("\n") + 1
    column = position - (before.rfind("\n") + 1) + 1
    return line, column


# PyYAML quotes what it found: one character is a help ('\t'), a longer quote
# (an anchor, a tag: never with spaces) is the file's own text, which may be
# any file's.
_LONG_QUOTE = re.compile(r"'[^'\s]{7,}'|\"[^\"\s]{7,}\"")


def _without_quotes(problem: str) -> str:
    return _LONG_QUOTE.sub("(text not shown)", problem)


def _syntax_error(error: yaml.YAMLError, text: str, file: str) -> YamlSyntaxError:
    problem = getattr(error, "problem", None) or "invalid YAML"
    line = column = None
    if isinstance(error, yaml.MarkedYAMLError) and error.problem_mark is not None:
        mark = error.problem_mark
        line, column = mark.line + 1, mark.column + 1
        message = f"invalid YAML at line {line}, column {column}: {_without_quotes(problem)}"
        if error.context:
            message += f", {_without_quotes(error.context)}"
            context_mark = error.context_mark
            if context_mark is not None and (context_mark.line, context_mark.column) != (
                mark.line,
                mark.column,
            ):
                message += (
                    f" that started at line {context_mark.line + 1}, "
                    f"column {context_mark.column + 1}"
                )
    elif isinstance(error, yaml.reader.ReaderError):
        line, column = _line_and_column(text, error.position)
        problem = f"unacceptable character #x{error.character:04x}: {error.reason}"
        message = f"invalid YAML at line {line}, column {column}: {problem}"
    else:
        # Not str(error): it would quote the line around the mark.
        message = f"invalid YAML: {_without_quotes(problem)}"
    return YamlSyntaxError(
        message,
        location=Location(file=file, line=line),
        hint=_syntax_hint(problem),
        details={"column": column} if line is not None else None,
    )


def load_yaml(path: str | os.PathLike) -> Document:
    """Read and parse a YAML file, recording the line of every mapping, key and list item.

    Parameters
    ----------
    path:
        The file. It is resolved to an absolute path; finding it by the search
        rule is :func:`acausal.model.paths.resolve_path`'s job, not this one's.

    Returns
    -------
    Document
        The resolved path, the exact text and the parsed tree (a
        :class:`LocatedMapping`).

    Raises
    ------
    MissingFileError
        If the file does not exist, cannot be read or is not a regular file.
    InputDataError
        If the file is larger than :data:`MAX_YAML_BYTES`, nests deeper than
        :data:`MAX_YAML_DEPTH` or holds more than :data:`MAX_YAML_NODES` values.
    YamlSyntaxError
        If the text is not valid YAML (or not UTF-8); the message names the
        line and column, never the text.
    SchemaError
        If a mapping repeats a key, a key is not a plain value, an alias refers
        to what contains it, the document is empty or its top level is not a
        mapping.
    """
    resolved = Path(path).expanduser().resolve()
    file = str(resolved)
    text = read_text(
        resolved,
        MAX_YAML_BYTES,
        hint="model files are a few kB: is this the file you meant?",
        decode_error=YamlSyntaxError,
    )

    try:
        # The reader checks for unprintable characters as it is built, so the
        # constructor can fail too.
        loader = _LocatingLoader(text, file)
        try:
            data = loader.get_single_data()
        finally:
            loader.dispose()
    except yaml.YAMLError as error:
        raise _syntax_error(error, text, file) from None

    if data is None:
        raise SchemaError(
            "the file is empty (it holds no YAML document)",
            location=Location(file=file, line=1),
        )
    if not isinstance(data, LocatedMapping):
        # Named, not quoted: the file may be anything (a password file, a .env).
        raise SchemaError(
            "the top level must be a mapping of keys to values, "
            f"but it is {describe_value(data, quote=False)}",
            location=Location(file=file, line=getattr(getattr(data, "location", None), "line", 1)),
            hint="start the file with 'key: value' lines",
        )
    data.is_document = True
    return Document(path=resolved, text=text, data=data)


def plain(value: Any) -> Any:
    """A parsed tree as plain ``dict`` and ``list`` (for ``yaml.safe_dump``), locations dropped."""
    if isinstance(value, Mapping):
        return {key: plain(item) for key, item in value.items()}
    if isinstance(value, list):
        return [plain(item) for item in value]
    return value
