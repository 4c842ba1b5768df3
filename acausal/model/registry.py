"""Find component types by name through the ``acausal.components`` entry points.

The core never imports ``components/``: our own parts register themselves in
``pyproject.toml`` exactly as a third-party package would. Two type names are
built in: ``equations`` (a component written as text in YAML) and ``assembly``
(another YAML file used as a component).
"""

from __future__ import annotations

import importlib.util
import inspect
from importlib.metadata import EntryPoint
from pathlib import Path

from acausal.errors import Location, UnknownComponentError
from acausal.plugins import Registry

GROUP = "acausal.components"
BUILTIN_TYPES = ("equations", "assembly")

#: Component classes by type name; the built-in type names are the flatten pass's own.
COMPONENTS = Registry(
    GROUP,
    "component type",
    "component types",
    UnknownComponentError,
    reserved=BUILTIN_TYPES,
    unknown="unknown {kind} '{name}'",
    listing="; `acausal components` lists them all",
)


def registered_components() -> dict[str, EntryPoint | type]:
    """Every registered type name: its entry point (not yet imported), or a class registered here."""
    return COMPONENTS.entries()


def register(type_name: str, component_class: type) -> None:
    """Register a component class under ``type_name`` for this process.

    For notebooks, scripts and tests; a package registers through the
    ``acausal.components`` entry point group instead, so every process finds it.
    """
    COMPONENTS.register(type_name, component_class)


def known_type_names() -> list[str]:
    return sorted([*registered_components(), *BUILTIN_TYPES])


def load_component_class(type_name: str, location: Location | None = None):
    """Import and return the class registered under ``type_name``."""
    return COMPONENTS.get(type_name, location)


def source_files_for(type_name: str) -> list[Path]:
    """Source files whose text decides the behaviour of a registered type, found without importing it.

    We take every ``.py`` file of the top-level package that provides the class,
    so a change to a helper module next to the component also changes the cache key.
    An unknown type has none: the flatten pass then reports it with its file and line.
    """
    entry = registered_components().get(type_name)
    if entry is None:
        return []
    if isinstance(entry, type):  # registered in this process: the file that defines it
        source = inspect.getsourcefile(entry)
        return [Path(source)] if source else []
    top_level = entry.value.split(":")[0].split(".")[0]
    spec = importlib.util.find_spec(top_level)
    if spec is None or spec.origin is None:
        return []
    origin = Path(spec.origin)
    if origin.name == "__init__.py":
        return sorted(origin.parent.rglob("*.py"))
    return [origin]


def describe_all() -> dict[str, dict]:
    """Ports and parameters of every registered type, for ``acausal components``."""
    described = {}
    for name, entry in sorted(registered_components().items()):
        value = (
            f"{entry.__module__}:{entry.__qualname__}" if isinstance(entry, type) else entry.value
        )
        described[name] = {"class": value, **load_component_class(name).describe()}
    return described
