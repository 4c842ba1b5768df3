"""Benchmark assemblies written on the fly: an N-mass spring-damper chain and an N-chamber ladder.

The ladder is the same model as :mod:`bench.ladder_common` writes by hand, so the
generated and the hand-written code can be timed on identical terms.
"""

from __future__ import annotations

from pathlib import Path

import yaml


def mass_chain(masses: int) -> dict:
    """Frame - spring/damper - mass - ... - mass, the last pushed by a sine force."""
    components = {"frame": {"type": "fixed"}}
    nodes = [["frame.flange"]]
    for i in range(1, masses + 1):
        components[f"mass{i}"] = {"type": "mass", "parameters": {"m": 1.0 + 0.1 * i}}
        components[f"spring{i}"] = {"type": "spring", "parameters": {"c": 1.0e4}}
        components[f"damper{i}"] = {"type": "damper", "parameters": {"d": 20.0}}
        nodes[-1] += [f"spring{i}.flange_a", f"damper{i}.flange_a"]
        nodes.append([f"spring{i}.flange_b", f"damper{i}.flange_b", f"mass{i}.flange"])
    components["push"] = {
        "type": "sine_force",
        "parameters": {"amplitude": 100.0, "frequency": 2.0},
    }
    nodes[-1].append("push.flange")
    connections = nodes
    return {
        "description": f"{masses}-mass spring-damper chain",
        "components": components,
        "connections": connections,
        "outputs": {"last_position": f"mass{masses}.flange.s", "first_position": "mass1.flange.s"},
    }


def ladder(chambers: int) -> dict:
    """Sine pressure source - orifice - chamber - orifice - ... - chamber (closed end)."""
    components = {
        "source": {
            "type": "sine_pressure",
            "parameters": {"mean": 2.0e6, "amplitude": 1.0e6, "frequency": 10.0},
        }
    }
    connections = []
    previous = "source.port"
    for i in range(1, chambers + 1):
        components[f"orifice{i}"] = {
            "type": "orifice",
            "parameters": {
                "area": 2.0e-7,
                "discharge_coefficient": 0.7,
                "density": 870.0,
                "transition_pressure": 1.0e3,
            },
        }
        components[f"chamber{i}"] = {
            "type": "chamber",
            "parameters": {
                "volume": 1.0e-5,
                "bulk_modulus": 1.5e9,
                "reference_density": 870.0,
                "reference_pressure": 1.0e5,
            },
            "start": {"port.p": 2.0e6},
        }
        connections.append([previous, f"orifice{i}.a"])
        connections.append([f"orifice{i}.b", f"chamber{i}.port"])
        previous = f"chamber{i}.port"
    outputs = {f"p{i}": f"chamber{i}.port.p" for i in range(1, chambers + 1)}
    return {
        "description": f"{chambers}-chamber orifice ladder",
        "components": components,
        "connections": connections,
        "outputs": outputs,
    }


def write(assembly: dict, folder: Path, name: str) -> Path:
    path = Path(folder) / f"{name}.yaml"
    path.write_text(yaml.safe_dump(assembly, sort_keys=False))
    return path
