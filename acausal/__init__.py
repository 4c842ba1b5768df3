"""acausal: acausal component modelling in Python.

``acausal.load(path)`` reads a YAML assembly; ``.compile()`` turns it into a
compiled model (or loads it from the cache); ``.simulate(stop_time, ...)`` runs it.
Components subclass :class:`acausal.Component` and register through the
``acausal.components`` entry point group.
"""

from __future__ import annotations

import dataclasses
import importlib
from pathlib import Path
from typing import TYPE_CHECKING

from acausal import procedures
from acausal.design import load_design
from acausal.errors import AcausalError
from acausal.model import assembly as parsed

if TYPE_CHECKING:
    from acausal.simulate.model import CompiledModel

__version__ = "0.1.0"
__all__ = [
    "run_procedure",
    "AcausalError",
    "Assembly",
    "load",
    "Component",
    "Parameter",
    "DerivedParameter",
    "Variable",
    "Port",
    "der",
    "time",
]

_LAZY = {
    "Component": "acausal.model.component",
    "Parameter": "acausal.model.component",
    "DerivedParameter": "acausal.model.component",
    "Variable": "acausal.model.component",
    "Port": "acausal.model.component",
    "der": "acausal.model.symbols",
    "time": "acausal.model.symbols",
}


class Assembly(parsed.Assembly):
    """An assembly read by :func:`load`, one call away from the compiler.

    The model layer parses and checks assemblies and never imports the compiler;
    this package sits above every layer, so the two methods that compile live here.
    """

    def compile(self, close_exposed_ports: bool | None = None) -> CompiledModel:
        """Compile (or load from the cache) into a :class:`~acausal.simulate.model.CompiledModel`."""
        # deferred: numba loads only when a model is compiled, not for `import acausal`
        from acausal.simulate.model import compile_model

        return compile_model(self, close_exposed_ports)

    def check(self) -> dict:
        """What ``acausal check`` reports (counts, index, states, loops, timings, initial values)."""
        # deferred: numba loads only when a model is checked, not for `import acausal`
        from acausal.simulate.model import check_assembly

        return check_assembly(self)


def load(path: str | Path) -> Assembly:
    """Read an assembly file; relative paths resolve as the package documents."""
    assembly = parsed.load(path)
    return Assembly(**{f.name: getattr(assembly, f.name) for f in dataclasses.fields(assembly)})


def run_procedure(model, name: str, design=None, parameters=None, **options) -> dict:
    """Run procedure ``name`` on a compiled model, at a design, and return its JSON table.

    The procedures take parameters only (:func:`acausal.procedures.run_procedure`);
    a design is decoded into parameter overrides here, above both layers.

    Parameters
    ----------
    model, name, options:
        As for :func:`acausal.procedures.run_procedure`: the compiled model, the
        procedure (``"fv"``, ``"nvh"``, ``"stress"`` or a plugin) and its options.
    design:
        A design mapping ``{"design_space": PATH, "codes": {variable: code}}`` or the
        path of a design file (:func:`acausal.design.load_design`); its decoded
        values are parameter overrides, and its slots must be parameters of ``model``.
    parameters:
        Parameter overrides for every run; they win over the design's values.
    """
    if design is not None:
        parameters = {**load_design(design, model=model), **(parameters or {})}
    return procedures.run_procedure(model, name, parameters=parameters, **options)


def __getattr__(name):
    # The component API pulls in sympy; a warm start that only simulates never needs it.
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'acausal' has no attribute {name!r}")
