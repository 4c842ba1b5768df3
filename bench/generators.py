"""Hidden-effect generators for the blind validation of the diagnosis: NOT the library's candidates.

Each generator models an effect differently from the candidate that is to
explain it (:mod:`acausal.diagnose.effects`), so a diagnosis that credits the
right candidate has recognised the physics, not re-found its own equations:

============== ============================================ =================================
effect         generator (here)                             candidate (the library)
============== ============================================ =================================
cavitation     a cavity-volume state per oil node that      lost charge; the emulsion's
               opens below a gas-release pressure           entrained gas expands as 1/p
aeration       free gas pockets, adiabatic (n = 1.4)        entrained gas mass, isothermal
valve_inertia  second-order stack, squeeze-film damping     second-order stack, one constant
               ζ from 4 on the seat to 1 wide open          ζ = 1 (critical)
friction       Stribeck curve with a viscous part           Coulomb, F_s = F_c
mount_         Dahl friction (a force state with a finite   Coulomb friction in parallel
hysteresis     pre-sliding stiffness) in parallel           with the mount (rigid-plastic)
thermal        the oil warming through the programme (the   one constant ΔT: linear
               NVH record warmer than the sine tests);      expansion α = 7e-4 /K, ideal
               cubic expansion, van der Waals N2 charge     gas charge
rig_compliance hose volumes behind laminar restrictions on  a softer bulk modulus of the
               both actuator chambers (a compliance that    actuator's oil column (no lag)
               lags)
============== ============================================ =================================

The components register for this process only (:func:`register_generators`).
Equations are in SI; a hydraulic port's ``m_flow`` is the mass flow into the
component, as in :mod:`components.oil`.
"""

from __future__ import annotations

import sympy

from acausal.model.component import Component, Parameter, Port, Variable
from acausal.model.domains import HYDRAULIC
from acausal.model.registry import register
from acausal.model.smooth import smooth_sign
from acausal.model.symbols import der
from components.mechanical import _TwoFlange
from components.valves import ShimStackValve

__all__ = [
    "CavityVolume",
    "DahlFriction",
    "GasPocket",
    "SqueezeFilmShimStackValve",
    "register_generators",
]


class _Void(Component):
    """Something that takes room in an oil node: the node's liquid has V_void less room.

    Liquid mass M = ρ_l(p)·(V_node − V_void), so the void takes
    port.m_flow = −d(ρ_l·V_void)/dt = −(dρ_l/dp·V_void·der(p) + ρ_l·der(V_void)),
    with the liquid law ρ_l = ρ_0·exp((p − p_ref)/β).
    """

    port = Port(HYDRAULIC)
    bulk_modulus = Parameter(1.6e9, unit="Pa", bounds=(0.0, None))
    reference_density = Parameter(870.0, unit="kg/m^3", bounds=(0.0, None))
    reference_pressure = Parameter(1.0e5, unit="Pa", bounds=(0.0, None))

    def liquid(self):
        density = self.reference_density * sympy.exp(
            (self.port.p - self.reference_pressure) / self.bulk_modulus
        )
        return density, density / self.bulk_modulus


class CavityVolume(_Void):
    """A cavity of vapour and released gas that opens when the node falls below p_r.

    State V_c [m³] >= 0:

        der(V_c) = (p_r − p)/R · g,   g = (1 − s)/2 + (1 + s)/2 · V_c/(V_c + ε),
        s = smooth_sign(p − p_r + w, w)

    below p_r − 2w the cavity grows at (p_r − p)/R; above p_r it collapses, ever
    slower as V_c → 0 (so V_c stays >= 0). R = ``release_resistance`` [Pa·s/m³]
    keeps the node within R·Q of p_r while it cavitates; ε = ``collapse_volume``.
    """

    release_pressure = Parameter(5.0e3, unit="Pa", description="p_r: vapour and gas release")
    release_resistance = Parameter(5.0e5, unit="Pa.s/m^3", bounds=(0.0, None))
    collapse_volume = Parameter(1.0e-9, unit="m^3", bounds=(0.0, None))
    transition = Parameter(500.0, unit="Pa", bounds=(0.0, None), description="w")
    cavity = Variable(start=0.0, unit="m^3", nominal=1.0e-6, description="V_c")

    def equations(self):
        density, slope = self.liquid()
        p = self.port.p
        side = smooth_sign(p - self.release_pressure + self.transition, self.transition)
        share = (1 - side) / 2 + (1 + side) / 2 * self.cavity / (self.cavity + self.collapse_volume)
        return [
            der(self.cavity) - (self.release_pressure - p) / self.release_resistance * share,
            self.port.m_flow + slope * self.cavity * der(p) + density * der(self.cavity),
        ]


class GasPocket(_Void):
    """Free gas in an oil node, compressed adiabatically: V_b = V_b0·(p_0/p)^(1/n)."""

    gas_volume = Parameter(1.0e-7, unit="m^3", bounds=(0.0, None), description="V_b0 at p_0")
    pocket_pressure = Parameter(3.0e6, unit="Pa", bounds=(0.0, None), description="p_0")
    polytropic_exponent = Parameter(1.4, bounds=(1.0, 1.67), description="n")

    def equations(self):
        density, slope = self.liquid()
        p = self.port.p
        volume = self.gas_volume * (self.pocket_pressure / p) ** (1 / self.polytropic_exponent)
        # dV_b/dp = −V_b/(n·p)
        return [
            self.port.m_flow
            + (slope * volume - density * volume / (self.polytropic_exponent * p)) * der(p)
        ]


class SqueezeFilmShimStackValve(ShimStackValve):
    """Shim stack on its stiffness with a squeeze-film damper that stiffens towards the seat.

        der(lift) = lift_rate,
        der(lift_rate) = ω²·(lift_static − lift) − 2·ζ(lift)·ω·lift_rate,   ω = 2π·f_n
        ζ(lift) = ζ_open + (ζ_seat − ζ_open)·(h_f/(h_f + lift))³

    The oil squeezed out of the gap between stack and seat resists as 1/h³
    (Reynolds' squeeze film), so the stack leaves and meets the seat slowly and
    moves freely once open: ζ_seat = 4 on the seat, ζ_open = 1 (critical) wide
    open, over a film scale h_f = 30 µm. ζ >= 1 everywhere, so the lift stays
    >= 0 without a seat contact. The candidate damps with one constant ζ.
    """

    natural_frequency = Parameter(500.0, unit="Hz", bounds=(0.0, None), description="f_n")
    open_damping_ratio = Parameter(1.0, bounds=(1.0, None), description="ζ_open")
    seat_damping_ratio = Parameter(4.0, bounds=(1.0, None), description="ζ_seat")
    film_thickness = Parameter(30e-6, unit="m", bounds=(0.0, None), description="h_f")
    lift_rate = Variable(start=0.0, unit="m/s", nominal=0.1)

    def lift_equation(self, dp):
        return der(self.lift) - self.lift_rate

    def equations(self):
        dp = self.a.p - self.b.p
        omega = 2 * sympy.pi * self.natural_frequency
        film = (self.film_thickness / (self.film_thickness + self.lift)) ** 3
        damping = (
            self.open_damping_ratio + (self.seat_damping_ratio - self.open_damping_ratio) * film
        )
        return [
            *super().equations(),
            der(self.lift_rate)
            - (
                omega**2 * (self.static_lift(dp) - self.lift) - 2 * damping * omega * self.lift_rate
            ),
        ]


class DahlFriction(_TwoFlange):
    """Dahl friction: a force state that reaches ±F_c over a pre-sliding travel of ~F_c/σ.

        der(F) = σ·v·(1 − (F/F_c)·smooth_sign(v, v_w)),   v = der(s_b − s_a)

    flange_b.f = F, flange_a.f = −F. At a reversal the element is a spring of
    stiffness σ [N/m]; after a travel of a few F_c/σ it slides at |F| → F_c. |F|
    stays <= F_c from F = 0. Dahl, *The Aerospace Corporation* TOR-0158 (1968).
    """

    coulomb = Parameter(50.0, unit="N", bounds=(0.0, None), description="F_c")
    stiffness = Parameter(5.0e5, unit="N/m", bounds=(0.0, None), description="σ")
    velocity_width = Parameter(1.0e-4, unit="m/s", bounds=(0.0, None), description="v_w")
    force = Variable(start=0.0, unit="N", nominal=10.0, description="F")

    def equations(self):
        v = der(self.elongation())
        # F/F_c without dividing by zero at the null (F_c = 0 keeps F = 0: der(F) = σ·v·(1 − 0)
        # would not, so the slope is scaled by F_c/(F_c + ε)).
        share = self.coulomb / (self.coulomb + 1e-6)
        return [
            der(self.force)
            - self.stiffness * v * share
            * (1 - self.force / (self.coulomb + 1e-6) * smooth_sign(v, self.velocity_width)),
            self.flange_b.f - self.force,
            self.flange_a.f + self.force,
        ]  # fmt: skip


def register_generators() -> None:
    """Make the generators' component types known in this process."""
    register("dahl_friction", DahlFriction)
    register("cavity_volume", CavityVolume)
    register("gas_pocket", GasPocket)
    register("squeeze_film_shim_stack_valve", SqueezeFilmShimStackValve)
