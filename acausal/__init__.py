"""acausal: acausal component modelling in Python.

``acausal.load(path)`` reads a YAML assembly; ``.compile()`` turns it into a
compiled model (or loads it from the cache); ``.simulate(stop_time, ...)`` runs it.
Components subclass :class:`acausal.Component` and register through the
``acausal.components`` entry point group.
"""

from __future__ import annotations

from acausal.errors import AcausalError
from acausal.model.assembly import load

__version__ = "0.1.0"
__all__ = [
    "run_procedure",
    "AcausalError",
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
    "run_procedure": "acausal.procedures",
    "Component": "acausal.model.component",
    "Parameter": "acausal.model.component",
    "DerivedParameter": "acausal.model.component",
    "Variable": "acausal.model.component",
    "Port": "acausal.model.component",
    "der": "acausal.model.symbols",
    "time": "acausal.model.symbols",
}


def __getattr__(name):
    # The component API pulls in sympy; a warm start that only simulates never needs it.
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'acausal' has no attribute {name!r}")
