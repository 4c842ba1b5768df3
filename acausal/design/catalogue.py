"""Parts catalogues: real variants with their properties, for design spaces to choose from.

A catalogue file reads::

    description: valve shims in stock
    units: {thickness: mm, outer_diameter: mm, youngs_modulus: GPa}
    entries:
      0.25mm-51CrV4: {thickness: 0.25, outer_diameter: 34, material: 51CrV4,
                      youngs_modulus: 206}

``units`` declares the unit every numeric property is written in (a key of
:data:`acausal.design.units.SI_FACTORS`); a property without a unit must be
text (a material's name, a supplier's part number) and is kept as written.
A design space selects an entry as ``{catalogue: shims.yaml#0.25mm-51CrV4}``:
the file, resolved as every path in the project is, then ``#`` and the entry.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from acausal.design.units import to_si
from acausal.errors import InputDataError, Location, SchemaError, UnknownNameError, did_you_mean
from acausal.model.names import PART_NUMBER, check_name, check_names, shown
from acausal.model.paths import resolve_path
from acausal.model.schema import check_keys, describe_value, expect_mapping, expect_string
from acausal.model.yaml_source import load_yaml

__all__ = ["Catalogue", "CatalogueEntry", "load_entry"]

CATALOGUE_KEYS = ("description", "units", "entries", "notes")


@dataclass(frozen=True)
class CatalogueEntry:
    """One variant of a catalogue.

    Attributes
    ----------
    name:
        The entry's name in its catalogue (``0.25mm-51CrV4``).
    catalogue:
        The catalogue file.
    properties:
        ``{property: value}``: numbers in SI, text as written.
    written:
        The same properties as the catalogue writes them.
    location:
        Where the entry is declared.
    """

    name: str
    catalogue: Path
    properties: dict
    written: dict
    location: Location


@dataclass(frozen=True)
class Catalogue:
    """A parsed catalogue file. Create it with :meth:`Catalogue.load`.

    Attributes
    ----------
    path:
        The file, resolved.
    description:
        What the catalogue lists.
    units:
        ``{property: unit}`` of the numeric properties.
    entries:
        ``{name: CatalogueEntry}`` in the order written.
    """

    path: Path
    description: str
    units: dict[str, str]
    entries: dict[str, CatalogueEntry]

    @classmethod
    def load(cls, path: Path) -> Catalogue:
        """Read and check a catalogue file (``path`` already resolved).

        Raises
        ------
        AcausalError
            For a missing file, malformed YAML, a wrong shape, an unknown unit, or
            a number without a declared unit; each names the file and line.
        """
        document = load_yaml(path)
        data = document.data
        check_keys(data, CATALOGUE_KEYS, "catalogue", required=("entries",))
        where = data.location_of("units")
        units = dict(
            check_names(expect_mapping(data.get("units", {}), "units", where), "units", where)
        )
        for property_name, unit in units.items():
            to_si(
                1.0,
                unit,
                f"catalogue property '{property_name}'",
                data["units"].location_of(property_name),
            )
        where = data.location_of("entries")
        raw = check_names(
            expect_mapping(data["entries"], "entries", where), "entries", where, PART_NUMBER
        )
        if not raw:
            raise SchemaError(
                "'entries' is empty", data.location_of("entries"), "list at least one"
            )
        entries = {}
        for name, value in raw.items():
            location = raw.location_of(name)
            value = check_names(
                expect_mapping(value, f"entries.{name}", location), f"entries.{name}", location
            )
            properties = {}
            for property_name, item in value.items():
                where = value.location_of(property_name)
                if isinstance(item, str):
                    properties[property_name] = item
                elif isinstance(item, (int, float)) and not isinstance(item, bool):
                    if property_name not in units:
                        raise SchemaError(
                            f"entry '{name}': property '{property_name}' is a number without a unit",
                            where,
                            hint=f"declare it under 'units', e.g. units: {{{property_name}: mm}}",
                        )
                    properties[property_name] = to_si(
                        float(item), units[property_name], f"entry '{name}'", where
                    )
                else:
                    raise SchemaError(
                        f"entry '{name}': property '{property_name}' must be a number or text, "
                        f"not {describe_value(item)}",
                        where,
                    )
            entries[str(name)] = CatalogueEntry(
                str(name), document.path, properties, dict(value), location
            )
        return cls(document.path, str(data.get("description", "")).strip(), units, entries)


def load_entry(
    reference, referring: Path | None, location: Location, cache: dict
) -> CatalogueEntry:
    """The entry ``"FILE#ENTRY"`` names; the file resolves against ``referring``'s folder first.

    Parameters
    ----------
    reference:
        The text after ``catalogue:``.
    referring:
        The file the reference is written in.
    location:
        Where it is written, for the messages.
    cache:
        ``{path: Catalogue}`` already read, filled as files are read.

    Raises
    ------
    AcausalError
        For a reference without ``#``, a missing or malformed catalogue, or an
        unknown entry (with the closest names).
    """
    text = expect_string(reference, "catalogue", location)
    file_name, separator, entry_name = text.partition("#")
    if not separator or not file_name or not entry_name:
        raise InputDataError(
            f"catalogue reference {shown(text)} names no entry",
            location,
            hint="write FILE#ENTRY, e.g. catalogue: shims.yaml#0.25mm-51CrV4",
        )
    check_name(entry_name, "catalogue entry", location, PART_NUMBER)
    path = resolve_path(file_name, referring, kind="catalogue", where=location)
    if path not in cache:
        cache[path] = Catalogue.load(path)
    catalogue = cache[path]
    if entry_name not in catalogue.entries:
        raise UnknownNameError(
            f"no entry '{entry_name}' in the catalogue {path}",
            location,
            hint=did_you_mean(entry_name, catalogue.entries, "entries"),
        )
    return catalogue.entries[entry_name]
