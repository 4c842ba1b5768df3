"""Candidate effects: named changes to an assembly that a diagnosis may credit with a gap.

An effect is any object with

- ``name``: what it is called (``friction``);
- ``description``: the physics it adds, in words;
- ``parameters``: ``{name: EffectParameter}``, each with the parameters of the
  changed assembly it sets (:class:`Target`: a path or a glob pattern and the law
  from the effect's parameter to that parameter's value), its null value and its
  range;
- ``apply(assembly, options) -> assembly``: the assembly tree as plain YAML data
  (each sub-assembly's document inline under its component's ``document`` key,
  see :func:`assembly_tree`) with the change made; ``options`` come from the
  measurement set's ``effects: {name: {...}}``;
- optionally ``scope(options) -> str``: the prefix its patterns are matched under.

At its null values the changed assembly reproduces the baseline (exactly, except
``valve_inertia``, whose null is a 40 kHz stack, about an 8 µs lag), so the
hypotheses nest: the diagnosis fits an effect's parameters starting from the null. Effects are found
under the entry-point group ``acausal.effects`` (``name = "package.module:Effect"``,
a class or an instance) or registered for one process with :func:`register`.

Built in (defaults for the damper library's ``*_on_rig`` assemblies, whose damper
is the sub-assembly ``damper`` and whose rig is ``rig``; ``effects: {name:
{within: PREFIX}}`` or ``{between: [A, B]}`` in measurement.yaml moves them):

- ``friction``: Coulomb friction of the rod seal and guide, the ``friction``
  component (F = F_c·smooth_sign(v), F_s = F_c, no viscous part: peak-velocity
  data cannot tell stiction from Coulomb friction) in parallel between
  ``[damper.rod, damper.body]``; F_c 0–300 N.
- ``mount_hysteresis``: the top mount's rate-independent (Berg-type) friction, the
  same component between ``[mount.flange_a, mount.flange_b]``; F_c 0–150 N. In
  series with the damper it barely moves the peak forces; loops and the PSD see it.
- ``cavitation``: part of the gas charge lost (a leaking floating-piston seal or
  fill), p_g0 → (1 − ℓ)·p_g0, ℓ 0–0.9. The emulsion law of the oil chambers
  (:mod:`components.oil`) then lets the low-pressure chamber's entrained gas expand
  as 1/p: the density-law picture of vapour and gas release, with the pressure
  floored near zero and the force saturating (compression, monotube) once the
  valve's Δp exceeds the charge.
- ``aeration``: gas entrained in the oil, the gas/oil mass ratio r of every
  emulsion chamber raised by Δr, 0–1e-3 (at 30 bar and 309 K, Δr = 1e-3 is 2.6 %
  gas by volume and an effective bulk modulus of about 0.1 GPa): lost motion and
  softened force build-up after each reversal.
- ``valve_inertia``: shim-stack dynamics, every ``shim_stack_valve`` replaced by
  ``dynamic_shim_stack_valve``, whose lift follows the quasi-static lift as a
  critically damped oscillator (the stack's mass on its stiffness, the squeezed
  oil film behind it as the damper). The parameter is the stack's period 1/f_n,
  25 µs–50 ms (f_n 40 kHz down to 20 Hz): linear in it, the force's lag (2/ω)
  and the spectrum's roll-off grow from nothing. The top is past any healthy
  stack: a squeeze film that damps harder near the seat slows a stack beyond its
  1/f_n. A first-order lag of the lift rolls the spectrum off at the wrong slope
  to stand for a stack.
- ``thermal``: the oil ΔT away from the stated temperature, −20…+40 K: the
  emulsion's gas temperature T + ΔT, the gas charge heated at constant volume
  p_g0·(T + ΔT)/T, the liquid's density ρ·(1 − α·ΔT) with α = 7e-4 1/K (mineral
  oil's volumetric expansion), and any ``viscosity`` μ·exp(−b·ΔT) with b = 0.035
  1/K (μ halves per 20 K, a typical damper oil). The damper library's valves are
  turbulent orifices (no μ): there the temperature acts through the gas and ρ.
- ``rig_compliance``: compliance added to the test rig's actuator oil column (hoses,
  entrained air), β → β/(1 + c), c 0–0.5. The paper's rig under its PID loses
  stability near c = 1 (measured: at β/2 the 0.13 m/s stroke cannot be reached), so
  the range stops at half of that.
"""

from __future__ import annotations

import copy
import fnmatch
import hashlib
import math
import tempfile
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import yaml

from acausal import load
from acausal.errors import AcausalError, InputDataError, UnknownNameError
from acausal.files import write_atomically
from acausal.model.paths import resolve_path
from acausal.model.yaml_source import load_yaml, plain
from acausal.plugins import Registry

__all__ = [
    "EFFECTS",
    "ENTRY_POINT_GROUP",
    "Aeration",
    "Cavitation",
    "ComponentSwap",
    "EffectParameter",
    "MountHysteresis",
    "ParallelFriction",
    "ParameterChange",
    "RigCompliance",
    "SealFriction",
    "Target",
    "Thermal",
    "ValveInertia",
    "assembly_tree",
    "available_effects",
    "changed_model",
    "component_at",
    "effect_targets",
    "get_effect",
    "register",
    "write_assembly_tree",
]

ENTRY_POINT_GROUP = "acausal.effects"
THERMAL_EXPANSION = 7.0e-4  # 1/K, mineral oil's volumetric expansion
VISCOSITY_TEMPERATURE = 0.035  # 1/K, μ = μ0·exp(−b·ΔT): μ halves per 20 K


# Laws from an effect parameter θ to a model parameter's value, given the baseline's
# values ``{path: SI}``. Module-level functions: a hypothesis pickles with them.
def set_to(theta, path, baseline):
    """The parameter is θ."""
    return theta


def raised_by(theta, path, baseline):
    """The baseline's value plus θ."""
    return baseline[path] + theta


def reduced_by_fraction(theta, path, baseline):
    """The baseline's value times (1 − θ)."""
    return baseline[path] * (1.0 - theta)


def reciprocal(theta, path, baseline):
    """1/θ: a frequency [Hz] from a period [s]."""
    return 1.0 / theta


def softened_by_compliance(theta, path, baseline):
    """A stiffness with compliance θ of its own added in series: k/(1 + θ)."""
    return baseline[path] / (1.0 + theta)


def heated_gas_charge(theta, path, baseline):
    """A gas charge at constant volume warmed by θ [K] from its component's temperature."""
    temperature = baseline[path.rsplit(".", 1)[0] + ".temperature"]
    return baseline[path] * (temperature + theta) / temperature


def expanded_liquid(theta, path, baseline):
    """A liquid density warmed by θ [K]: ρ·(1 − α·θ)."""
    return baseline[path] * (1.0 - THERMAL_EXPANSION * theta)


def thinned_viscosity(theta, path, baseline):
    """A viscosity warmed by θ [K]: μ·exp(−b·θ)."""
    return baseline[path] * math.exp(-VISCOSITY_TEMPERATURE * theta)


@dataclass(frozen=True)
class Target:
    """The model parameters one effect parameter sets, and how.

    Attributes
    ----------
    pattern:
        A parameter path, or a glob pattern over the paths (``*.temperature``),
        matched under the effect's scope (``damper`` → ``damper.*.temperature``).
    law:
        ``law(theta, path, baseline) -> value``: the parameter's value [SI] at the
        effect parameter θ, from the baseline's values ``{path: value}``.
    """

    pattern: str
    law: Callable = set_to


@dataclass(frozen=True)
class EffectParameter:
    """One parameter of an effect.

    Attributes
    ----------
    targets:
        The model parameters it sets (:class:`Target`; a bare path is set to θ).
    null:
        The value at which the changed assembly is the baseline.
    low, high:
        Its range [SI].
    unit:
        Its unit, for the report.
    optional:
        Targets that need not exist (``viscosity``: only where the model has one).
    """

    targets: tuple
    null: float
    low: float
    high: float
    unit: str = ""
    optional: tuple = ()

    def resolved(self, parameter_names, scope: str = "") -> tuple[tuple[str, Callable], ...]:
        """``((path, law), ...)``: the targets matched against a model's parameter paths."""
        matched = []
        for required, targets in ((True, self.targets), (False, self.optional)):
            for target in targets:
                target = target if isinstance(target, Target) else Target(target)
                pattern = f"{scope}.{target.pattern}" if scope else target.pattern
                paths = fnmatch.filter(parameter_names, pattern)
                if required and not paths:
                    return ()
                matched += [(path, target.law) for path in sorted(paths)]
        return tuple(matched)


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
        The inserted component's name (at the top level of the assembly).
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

    def scope(self, options: Mapping) -> str:
        return ""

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


class ParameterChange:
    """An effect that changes parameter values only: the assembly's structure stays.

    Parameters
    ----------
    name, description:
        The effect's name and physics in words.
    parameters:
        ``{name: EffectParameter}``.
    within:
        The default scope of its patterns (a sub-assembly's name, ``""`` for the
        whole model); ``effects: {name: {within: PREFIX}}`` overrides it.
    """

    def __init__(self, name, description, parameters, within):
        self.name, self.description = name, description
        self.parameters, self.within = dict(parameters), within

    def scope(self, options: Mapping) -> str:
        return options.get("within", self.within)

    def apply(self, assembly: dict, options: Mapping) -> dict:
        return assembly


class ComponentSwap(ParameterChange):
    """An effect that replaces every component of one type in its scope by another type.

    The new type must accept the old one's parameters (a subclass that adds some);
    its own parameters are the effect's.
    """

    def __init__(self, name, description, parameters, within, replaced, replacement):
        super().__init__(name, description, parameters, within)
        self.replaced, self.replacement = replaced, replacement

    def apply(self, assembly: dict, options: Mapping) -> dict:
        changed = copy.deepcopy(assembly)
        scope = self.scope(options)
        document = component_at(changed, scope).get("document") if scope else changed
        if document is None:
            raise InputDataError(
                f"the effect {self.name} acts within '{scope}', which is not a sub-assembly",
                hint=f"name a sub-assembly under effects: {{{self.name}: {{within: ...}}}}",
            )
        for component in _components(document):
            if component.get("type") == self.replaced:
                component["type"] = self.replacement
        return changed


def _components(document: dict):
    """Every component entry of a document and of the sub-assembly documents inside it."""
    for component in (document.get("components") or {}).values():
        if isinstance(component, dict):
            yield component
            if "document" in component:
                yield from _components(component["document"])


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
Cavitation = ParameterChange(
    "cavitation",
    "part of the gas charge lost; the low-pressure chamber's entrained gas expands as 1/p "
    "(vapour and gas release) and the force saturates",
    {
        "charge_loss": EffectParameter(
            (Target("*.charge_pressure", reduced_by_fraction),), 0.0, 0.0, 0.9
        )
    },
    "damper",
)
Aeration = ParameterChange(
    "aeration",
    "gas entrained in the oil: the emulsion's gas/oil mass ratio raised",
    {"gas_ratio": EffectParameter((Target("*.gas_oil_mass_ratio", raised_by),), 0.0, 0.0, 1.0e-3)},
    "damper",
)
ValveInertia = ComponentSwap(
    "valve_inertia",
    "shim-stack dynamics: each stack's lift follows the quasi-static lift as a critically "
    "damped oscillator of period 1/f_n",
    {
        "stack_period": EffectParameter(
            (Target("*.natural_frequency", reciprocal),), 2.5e-5, 2.5e-5, 5.0e-2, "s"
        )
    },
    "damper",
    "shim_stack_valve",
    "dynamic_shim_stack_valve",
)
Thermal = ParameterChange(
    "thermal",
    "the oil warmer or colder than stated: gas temperature and charge, oil density, viscosity",
    {
        "temperature_rise": EffectParameter(
            (Target("*.temperature", raised_by),),
            0.0,
            -20.0,
            40.0,
            "K",
            optional=(
                Target("*.charge_pressure", heated_gas_charge),
                Target("*.reference_density", expanded_liquid),
                Target("*.density", expanded_liquid),
                Target("*.viscosity", thinned_viscosity),
            ),
        )
    },
    "damper",
)
RigCompliance = ParameterChange(
    "rig_compliance",
    "compliance added to the rig actuator's oil column (hoses, entrained air)",
    {
        "added_compliance": EffectParameter(
            (Target("*actuator.bulk_modulus", softened_by_compliance),), 0.0, 0.0, 0.5
        )
    },
    "rig",
)


#: The effects by name; an entry point naming a class is instantiated.
EFFECTS = Registry(
    ENTRY_POINT_GROUP,
    "effect",
    "effects",
    UnknownNameError,
    built_in={
        effect.name: effect
        for effect in (
            SealFriction,
            MountHysteresis,
            Cavitation,
            Aeration,
            ValveInertia,
            Thermal,
            RigCompliance,
        )
    },
    instantiate=True,
)


def register(effect) -> None:
    """Make ``effect`` available by its ``name`` in this process."""
    EFFECTS.register(effect.name, effect)


def available_effects() -> dict:
    """``{name: effect}``: the built-ins, the entry points (loaded) and the ones registered here."""
    return {name: EFFECTS.get(name) for name in EFFECTS.entries()}


def get_effect(name: str):
    """The effect called ``name``, or an error naming the closest known ones."""
    return EFFECTS.get(name)


def assembly_tree(assembly_path: Path) -> dict:
    """An assembly file as plain data, each sub-assembly's document under its ``document`` key.

    Every ``file:`` is made absolute, so the tree can be written anywhere.
    """
    data = plain(load_yaml(assembly_path).data)  # bounded, and plain for yaml.safe_dump
    for component in (data.get("components") or {}).values():
        if isinstance(component, dict) and component.get("type") == "assembly":
            inner = resolve_path(component["file"], Path(assembly_path), "assembly")
            component["file"] = str(inner)
            component["document"] = assembly_tree(inner)
    return data


def component_at(tree: dict, path: str) -> dict:
    """The component entry at dotted ``path`` of an :func:`assembly_tree`."""
    document, entry = tree, None
    for name in path.split("."):
        if entry is not None:
            document = entry.get("document")
        components = (document or {}).get("components") or {}
        if name not in components:
            raise InputDataError(
                f"no component '{path}' in the assembly",
                hint="name a component of the assembly (sub-assemblies with dots) under "
                "effects: {name: {within: ...}} in measurement.yaml",
            )
        entry = components[name]
    return entry


def _written(tree: dict, pristine: dict, folder: Path, stem: str) -> dict:
    """The tree as assembly data: each edited sub-document written to ``folder``, the rest by file."""
    data = copy.deepcopy(tree)
    for name, component in (data.get("components") or {}).items():
        if isinstance(component, dict) and "document" in component:
            original = pristine["components"][name]["document"]
            document = component.pop("document")
            if document != original:
                inner = _written(document, original, folder, f"{stem}.{name}")
                path = folder / f"{stem}.{name}.yaml"
                write_atomically(path, yaml.safe_dump(inner, sort_keys=False))
                component["file"] = str(path)
    return data


def write_assembly_tree(tree: dict, pristine: dict, stem: str) -> Path:
    """Write a changed :func:`assembly_tree` as assembly files; the top-level file's path.

    Only the sub-assemblies that differ from ``pristine`` (the tree as read) are
    written; the others stay their own files. The folder is named by the content,
    in the temporary folder, so the compile cache finds a change again. Files are
    replaced atomically: processes that rebuild the same change at once (the fold
    workers) never read a half-written file.
    """
    digest = hashlib.sha256(yaml.safe_dump(tree, sort_keys=False).encode()).hexdigest()[:12]
    folder = Path(tempfile.gettempdir()) / f"acausal-effects-{digest}"
    folder.mkdir(exist_ok=True)
    path = folder / f"{stem}.yaml"
    write_atomically(path, yaml.safe_dump(_written(tree, pristine, folder, stem), sort_keys=False))
    return path


def effect_targets(effect, options: Mapping, model) -> dict:
    """``{parameter: ((path, law), ...)}`` of ``effect`` in the changed ``model``.

    Raises
    ------
    InputDataError
        If a parameter's targets are not in the model (the effect does not apply).
    """
    scope = effect.scope(options) if hasattr(effect, "scope") else ""
    resolved = {}
    for name, parameter in effect.parameters.items():
        resolved[name] = parameter.resolved(model.parameter_names, scope)
        if not resolved[name]:
            wanted = ", ".join(t.pattern if isinstance(t, Target) else t for t in parameter.targets)
            raise InputDataError(
                f"the effect {effect.name} does not apply to {model.metadata['title']}: "
                f"no parameter {wanted} under '{scope or 'the top level'}'",
                hint=f"say in which sub-assembly it acts under effects: in measurement.yaml, "
                f"e.g. effects: {{{effect.name}: {{within: {scope or 'damper'}}}}}",
            )
    return resolved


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
        If an effect's change does not compile (a port it names is not in the
        assembly) or its parameters are not in the changed model.
    """
    pristine = assembly_tree(assembly_path)
    tree = pristine
    names = "+".join(effect.name for effect, _ in effects)
    try:
        for effect, options in effects:
            tree = effect.apply(tree, options)
        if tree == pristine:
            # Parameters only: the baseline's own file, and its compiled model.
            model = load(assembly_path).compile()
        else:
            stem = f"{Path(assembly_path).stem}+{names}"
            model = load(write_assembly_tree(tree, pristine, stem)).compile()
    except AcausalError as error:
        raise InputDataError(
            f"the effect(s) {names} do not apply to {assembly_path}: {error.message}",
            hint="name where the effect acts under effects: in measurement.yaml, e.g. "
            "effects: {friction: {between: [damper.rod, damper.body]}} or "
            "{aeration: {within: damper}}",
        ) from None
    for effect, options in effects:
        effect_targets(effect, options, model)
    return model
