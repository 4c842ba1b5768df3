"""The structural part of ``acausal check``, read from a compiled model's metadata."""

from __future__ import annotations


def structure_report(meta: dict, cached: bool) -> dict:
    """The structural part of ``acausal check``, from a model's metadata."""
    report = {
        "assembly": meta["title"],
        "equations": meta["counts"]["equations"],
        "unknowns": meta["counts"]["unknowns"],
        "states": meta["states"],
        "index": meta["index"],
        "algebraic_loops": meta["algebraic_loops"],
        "compile_seconds": meta["compile_seconds"],
        "cached": cached,
        "modes": [m["states"] for m in meta["modes"]],
        "dynamic_state_selection": meta["dynamic_state_selection"],
        "alias_equations_removed": meta["alias_equations_removed"],
        "differentiated_equations": meta["differentiated_equations"],
        "inputs": [i["name"] for i in meta["inputs"]],
        "outputs": list(meta["outputs"]),
        "notes": list(meta["notes"]),
    }
    if cached and "load_seconds" in meta:
        report["load_seconds"] = meta["load_seconds"]
    if meta["exposed_ports"]:
        report["notes"].append(
            "exposes ports " + ", ".join(meta["exposed_ports"]) + ": checked with them as free ends"
        )
    return report
