"""Writing assemblies given as dicts to YAML files, for the tests that build their own."""

from __future__ import annotations

from pathlib import Path

import yaml

import acausal


def write_assembly(folder: Path, name: str, assembly: dict) -> Path:
    """``folder/name.yaml`` holding ``assembly``, in the order it was written."""
    path = Path(folder) / f"{name}.yaml"
    path.write_text(yaml.safe_dump(assembly, sort_keys=False))
    return path


def compile_in_new_folder(tmp_path_factory, name: str, assembly: dict):
    """Write ``assembly`` into a fresh temporary folder and compile it."""
    return acausal.load(write_assembly(tmp_path_factory.mktemp(name), name, assembly)).compile()
