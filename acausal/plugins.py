"""Plugins by name: built-ins, an entry-point group, and this process's registrations.

Component types, procedures, objectives and diagnosis effects are plugins, each
kind in one :class:`Registry`. A package provides plugins under the kind's
entry-point group (``acausal.components``, ``acausal.procedures``,
``acausal.objectives``, ``acausal.effects``), so every process finds them; a
notebook, script or test registers one for its own process with
:meth:`Registry.register`. Worker processes do not share that process's
registrations: :meth:`Registry.snapshot` hands them over as data, and
:meth:`Registry.install` registers them in the worker.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from importlib.metadata import EntryPoint, entry_points

from acausal.errors import AcausalError, Location, did_you_mean

__all__ = ["Registry"]


class Registry:
    """The plugins of one kind, by name.

    A name is looked up in the built-ins, then the entry-point group, then this
    process's registrations; a registration wins over an entry point of the same
    name, a built-in over both.

    Parameters
    ----------
    group:
        The entry-point group (``"acausal.procedures"``).
    kind:
        What one plugin is called in messages (``"procedure"``, ``"component type"``).
    plural:
        The same for several, in the did-you-mean hint (``"procedures"``).
    error:
        The error class of an unknown or unloadable name: its ``kind`` is what
        ``--json`` reports.
    built_in:
        ``{name: plugin}`` that ship with acausal.
    reserved:
        Names the caller handles itself, not plugins (the component types
        ``equations`` and ``assembly``): they cannot be registered and are
        suggested for a misspelt name.
    instantiate:
        Whether a class loaded from an entry point is instantiated (objectives,
        effects) or is the plugin itself (component classes, procedures).
    unknown:
        The message for an unknown name, with ``{kind}`` and ``{name}`` filled in.
    listing:
        Appended to the did-you-mean hint, to say where the full list is shown.
    """

    def __init__(
        self,
        group: str,
        kind: str,
        plural: str,
        error: type[AcausalError],
        built_in: Mapping[str, object] | None = None,
        reserved: Iterable[str] = (),
        instantiate: bool = False,
        unknown: str = "no {kind} '{name}'",
        listing: str = "",
    ):
        self.group, self.kind, self.plural, self.error = group, kind, plural, error
        self.built_in = dict(built_in or {})
        self.reserved = tuple(reserved)
        self.instantiate, self.unknown, self.listing = instantiate, unknown, listing
        #: ``{name: plugin}`` registered in this process (:meth:`register` adds to it).
        self.in_process: dict[str, object] = {}
        self._entry_points: dict[str, EntryPoint] | None = None

    def entry_points(self) -> dict[str, EntryPoint]:
        """``{name: entry point}`` of the group, read once per process (installing a package needs a restart)."""
        if self._entry_points is None:
            self._entry_points = {entry.name: entry for entry in entry_points(group=self.group)}
        return self._entry_points

    def entries(self) -> dict[str, object]:
        """``{name: plugin or entry point}``: the built-ins, the group's entry points (not yet loaded), this process's."""
        found = dict(self.built_in)
        for name, entry in self.entry_points().items():
            found.setdefault(name, entry)
        found.update(self.in_process)
        return found

    def register(self, name: str, plugin) -> None:
        """Register ``plugin`` under ``name`` for this process.

        For notebooks, scripts and tests; a package registers through the
        entry-point group instead, so that every process finds it.

        Raises
        ------
        ValueError
            If ``name`` is a built-in's or a reserved name.
        """
        if name in self.built_in or name in self.reserved:
            raise ValueError(f"'{name}' is a built-in {self.kind}")
        self.in_process[name] = plugin

    def get(self, name: str, location: Location | None = None):
        """The plugin called ``name``, its entry point loaded (and a class instantiated if so set).

        Raises
        ------
        AcausalError
            Of the registry's error class: for an unknown name (naming the
            closest ones), or an entry point that cannot be loaded.
        """
        entries = self.entries()
        if name not in entries:
            raise self.error(
                self.unknown.format(kind=self.kind, name=name),
                location,
                hint=did_you_mean(name, [*entries, *self.reserved], self.plural) + self.listing,
            )
        if name in self.built_in or name in self.in_process:
            return entries[name]
        # An entry point, told by where it came from, not by its type: with dask imported,
        # importlib_metadata's finder answers first, and its EntryPoint is another class.
        entry = entries[name]
        try:
            loaded = entry.load()
        except (ImportError, AttributeError) as error:
            raise self.error(
                f"{self.kind} '{name}' is registered as '{entry.value}' but cannot be loaded: "
                f"{error}",
                location,
                hint="reinstall the package that provides it (pip install -e .)",
            ) from error
        return loaded() if self.instantiate and isinstance(loaded, type) else loaded

    def snapshot(self, names: Iterable[str] | None = None) -> dict[str, object]:
        """This process's registrations (only those of ``names``, if given), for a worker process.

        The snapshot pickles when its plugins do (defined at a module's top level).
        """
        wanted = self.in_process if names is None else names
        return {name: self.in_process[name] for name in wanted if name in self.in_process}

    def install(self, snapshot: Mapping[str, object]) -> None:
        """Register, in this (worker) process, the plugins of another's :meth:`snapshot`."""
        for name, plugin in snapshot.items():
            self.register(name, plugin)
