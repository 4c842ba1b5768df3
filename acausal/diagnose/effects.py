"""Candidate effects: named changes to an assembly that a diagnosis may credit with a gap.

An effect is any object with

- ``name``: what it is called (``friction``);
- ``description``: the physics it adds, in words;
- ``parameters``: ``{name: EffectParameter}``, each with the parameter paths it
  sets in the changed assembly, its null value and its range;
- ``apply(assembly, options) -> assembly``: the top-level assembly as plain YAML
  data (sub-assembly ``file:`` paths already absolute) with the change made;
  ``options`` come from the measurement set's ``effects: {name: {...}}``.

At its null values the changed assembly reproduces the baseline exactly, so
the hypotheses nest: the diagnosis fits an effect's parameters starting from
the null. Effects are found under the entry-point group ``acausal.effects``
(``name = "package.module:Effect"``, a class or an instance) or registered for
one process with :func:`register`.

Built in, each the ``friction`` component (F = F_c·smooth_sign(v), F_s = F_c, no
viscous part: peak-velocity data cannot tell stiction from Coulomb friction)
inserted in parallel between two ports (options ``between: [A, B]``):

- ``friction``: the rod seal and guide, default ``[damper.rod, damper.body]``
  (the damper library's ports), F_c 0–300 N;
- ``mount_hysteresis``: the top mount's rate-independent (Berg-type) friction,
  default ``[mount.flange_a, mount.flange_b]``, F_c 0–150 N. In series with the
  damper it barely moves the peak forces; loops and the PSD see it.
"""

from __future__ import annotations

import copy
import hashlib
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass
from importlib.metadata import entry_points
from pathlib import Path

import yaml

from acausal.errors import InputDataError, UnknownNameError, did_you_mean

__all__ = [
    "ENTRY_POINT_GROUP",
    "EffectParameter",
    "MountHysteresis",
    "ParallelFriction",
    "SealFriction",
    "available_effects",
    "changed_model",
    "get_effect",
    "register",
]

ENTRY_POINT_GROUP = "acausal.effects"


@dataclass(frozen=True)
class EffectParameter:
    """One parameter of an effect.

    Attributes
    ----------
    paths:
        The parameter paths of the changed assembly it sets, all to the same value.
    null:
        The value at which the changed assembly is the baseline.
    low, high:
        Its range [SI].
    unit:
        Its unit, for the report.
    """

    paths: tuple[str, ...]
    null: float
    low: float
    high: float
    unit: str = ""


class ParallelFriction:
    """Coulomb friction inserted in parallel between two ports of the assembly.

    Parameters
    ----------
    name, description:
        The effect's name and physics in words.
    between:
        The default ports ``(a, b)``; the measurement set's ``effects: {name:
        {between: [a, b]}}`` overrides them.
    component:
        The inserted component's name.
    highest:
        The top of the Coulomb force's range [N].
    """

    def __init__(self, name, description, between, component, highest):
        self.name, self.description = name, description
        self.between, self.component = tuple(between), component
        # F_s = F_c: peak-velocity data cannot tell stiction from Coulomb friction.
        self.parameters = {
            "coulomb": EffectParameter(
                (f"{component}.coulomb", f"{component}.static"), 0.0, 0.0, highest, "N"
            )
        }

    def apply(self, assembly: dict, options: Mapping) -> dict:
        a, b = options.get("between", self.between)
        changed = copy.deepcopy(assembly)
        changed["components"][self.component] = {
            "type": "friction",
            "parameters": {"viscous": 0.0, "coulomb": 0.0, "static": 0.0},
        }
        changed.setdefault("connections", []).extend(
            [[f"{self.component}.flange_a", a], [f"{self.component}.flange_b", b]]
        )
        return changed


SealFriction = ParallelFriction(
    "friction",
    "Coulomb friction at the rod seal and guide, F = F_c·sign(v), in parallel with the damper",
    ("damper.rod", "damper.body"),
    "effect_seal_friction",
    300.0,
)
MountHysteresis = ParallelFriction(
    "mount_hysteresis",
    "rate-independent (Berg-type) friction of the rubber top mount, in parallel with its "
    "elastic and viscous law",
    ("mount.flange_a", "mount.flange_b"),
    "effect_mount_friction",
    150.0,
)


_BUILT_IN = {effect.name: effect for effect in (SealFriction, MountHysteresis)}
_REGISTERED_IN_PROCESS: dict = {}


def register(effect) -> None:
    """Make ``effect`` available by its ``name`` in this process."""
    if effect.name in _BUILT_IN:
        raise ValueError(f"'{effect.name}' is a built-in effect")
    _REGISTERED_IN_PROCESS[effect.name] = effect


def available_effects() -> dict:
    """``{name: effect}``: the built-ins, the entry points and the ones registered here."""
    effects = dict(_BUILT_IN)
    for point in entry_points(group=ENTRY_POINT_GROUP):
        loaded = point.load()
        effects[point.name] = loaded() if isinstance(loaded, type) else loaded
    effects.update(_REGISTERED_IN_PROCESS)
    return effects


def get_effect(name: str):
    """The effect called ``name``, or an error listing the known ones."""
    effects = available_effects()
    if name not in effects:
        raise UnknownNameError(f"no effect '{name}'", hint=did_you_mean(name, effects, "effects"))
    return effects[name]


def changed_model(assembly_path: Path, effects: list[tuple[object, Mapping]]):
    """Compile (or load from the cache) the assembly with ``effects`` applied in order.

    Parameters
    ----------
    assembly_path:
        The baseline's top-level assembly file.
    effects:
        ``[(effect, options), ...]``.

    Raises
    ------
    InputDataError
        If an effect's change does not compile (a port it names is not in the assembly).
    """
    from acausal import load
    from acausal.errors import AcausalError
    from acausal.model.paths import resolve_path

    data = yaml.safe_load(Path(assembly_path).read_text())
    for component in (data.get("components") or {}).values():
        if isinstance(component, dict) and component.get("type") == "assembly":
            component["file"] = str(
                resolve_path(component["file"], Path(assembly_path), "assembly")
            )
    for effect, options in effects:
        data = effect.apply(data, options)
    text = yaml.safe_dump(data, sort_keys=False)
    names = "+".join(effect.name for effect, _ in effects)
    # A folder per change, named by its content: the compile cache finds it again.
    digest = hashlib.sha256(text.encode()).hexdigest()[:12]
    folder = Path(tempfile.gettempdir()) / f"acausal-effects-{digest}"
    folder.mkdir(exist_ok=True)
    path = folder / f"{Path(assembly_path).stem}+{names}.yaml"
    path.write_text(text)
    try:
        return load(path).compile()
    except AcausalError as error:
        raise InputDataError(
            f"the effect(s) {names} do not apply to {assembly_path}: {error.message}",
            hint="name the ports the effect acts between under effects: in measurement.yaml, "
            "e.g. effects: {friction: {between: [damper.rod, damper.body]}}",
        ) from None
