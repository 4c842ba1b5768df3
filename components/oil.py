"""Damper oil: emulsion chambers (fixed and moving wall), piston-band leakage, check valves.

Pressures are absolute [Pa]; ``m_flow`` [kg/s] is the mass flow INTO the component at
a port; a flange's ``f`` [N] is the force ON the component (Modelica's convention, see
:mod:`components.mechanical`). Defaults are the founding paper's values, Table 1 of
Czop & Wszołek, "Multi-Objective Pareto Optimization of Hydraulic Shock
Absorbers Using a Multi-Domain Modeling Framework", *Appl. Sci.* 15, 12297 (2025).

Emulsion law (Merritt, *Hydraulic Control Systems*, Wiley 1967, ch. 2). The oil
carries entrained nitrogen of fixed mass; per unit mass of mixture the gas mass
fraction is x = r/(1 + r), r the gas/oil mass ratio. Each phase keeps its own volume:

    v(p)   = (1 - x)/ρ_l(p) + x·R_s·T/p            specific volume [m³/kg]
    ρ_l(p) = ρ_0·exp((p - p_ref)/β)                 liquid, constant bulk modulus β
    ρ(p)   = 1/v(p)
    dρ/dp  = ρ²·[(1 - x)/(ρ_l·β) + x·R_s·T/p²]

The gas is isothermal at the oil temperature T (bubbles are small, so heat exchange
with the oil is fast: n = 1). No dissolution: it takes seconds to minutes
(Gholizadeh, Burton & Schoenau, *Int. J. Fluid Power* 12(3), 2011, compare the
models that include it). The
law holds for p > 0 only; as p falls the gas volume grows as 1/p, which keeps the
pressure positive: this is how the paper represents cavitation. With r = 0 it is
exactly :class:`components.hydraulic.Chamber`'s liquid.
"""

from __future__ import annotations

import sympy

from acausal.model.component import Component, Parameter, Port, Variable
from acausal.model.domains import HYDRAULIC, TRANSLATIONAL
from acausal.model.smooth import signed_sqrt, smooth_max, smooth_step
from acausal.model.symbols import der

NITROGEN_GAS_CONSTANT = 296.8  # J/(kg·K), R/M with M = 28.013 g/mol


def emulsion_density(p, reference_density, reference_pressure, bulk_modulus, ratio, R, T):
    """ρ(p) and dρ/dp of the oil–gas emulsion (module docstring); sympy or float arguments."""
    x = ratio / (1 + ratio)
    liquid = reference_density * sympy.exp((p - reference_pressure) / bulk_modulus)
    rho = 1 / ((1 - x) / liquid + x * R * T / p)
    slope = rho**2 * ((1 - x) / (liquid * bulk_modulus) + x * R * T / p**2)
    return rho, slope


class _Emulsion(Component):
    bulk_modulus = Parameter(
        1.6e9, unit="Pa", bounds=(0.0, None), description="liquid bulk modulus (paper)"
    )
    reference_density = Parameter(
        870.0, unit="kg/m^3", bounds=(0.0, None), description="liquid density at p_ref"
    )
    reference_pressure = Parameter(1.0e5, unit="Pa", bounds=(0.0, None))
    gas_oil_mass_ratio = Parameter(
        1.0e-8, bounds=(0.0, 1.0), description="entrained gas mass / oil mass (paper)"
    )
    temperature = Parameter(309.0, unit="K", bounds=(0.0, None), description="oil and gas (paper)")
    gas_constant = Parameter(
        NITROGEN_GAS_CONSTANT, unit="J/(kg.K)", bounds=(0.0, None), description="R_s of N2"
    )

    def density(self, p):
        return emulsion_density(
            p,
            self.reference_density,
            self.reference_pressure,
            self.bulk_modulus,
            self.gas_oil_mass_ratio,
            self.gas_constant,
            self.temperature,
        )


class OilChamber(_Emulsion):
    """Fixed volume of oil–gas emulsion (module docstring for ρ(p)).

    Mass balance d(ρ(p)·V)/dt = port.m_flow, written V·dρ/dp·der(p) = port.m_flow,
    with the exact dρ/dp of the emulsion law, so mass is conserved to solver tolerance.
    Volume V [m³]; liquid β [Pa] (1.6e9, paper), ρ_0 [kg/m³] at p_ref [Pa]; gas/oil
    mass ratio r [1] (1e-8, paper), T [K] (309, paper), R_s [J/(kg·K)] (296.8, N2).
    Valid for p > 0 (absolute). No regularisation is needed.
    """

    port = Port(HYDRAULIC)
    volume = Parameter(1.0e-5, unit="m^3", bounds=(0.0, None))

    def equations(self):
        _, slope = self.density(self.port.p)
        return [self.volume * slope * der(self.port.p) - self.port.m_flow]


class MovingWallChamber(_Emulsion):
    """Emulsion chamber with one moving wall (a piston face) on a translational flange.

    Geometry: V_geom = V0 + σ·A·(s - s0), s = flange.s [m]; σ = +1 (default) when the
    chamber lies on the -s side of the wall, so moving the wall to +s enlarges it;
    σ = -1 for a chamber on the +s side. (Values between scale the area; use ±1.)
    Guard: V = smooth_max(V_geom, V_min, w_V) (see :func:`acausal.model.smooth.smooth_max`), C¹, >= V_min
    and exact for V_geom >= V_min + w_V; w_V = ``guard_width`` [m³].
    Mass balance: d(ρ(p)·V)/dt = port.m_flow, i.e. V·dρ/dp·der(p) + ρ·der(V) = port.m_flow.
    Wall force: the pressurised chamber pushes the wall outwards, i.e. towards larger V,
    with (p - p_amb)·A; the force ON this component at the flange is the reaction,
    flange.f = -σ·(p - p_amb)·A. p_amb [Pa] acts on the other side of the wall area
    (set it to 0 for absolute pressure forces, or pair two chambers on one piston).
    The volume ``volume_now`` [m³] is a variable (recordable). Emulsion as in the module
    docstring; A [m²], V0 [m³] at s0 [m].
    """

    port = Port(HYDRAULIC)
    flange = Port(TRANSLATIONAL)
    volume = Parameter(1.0e-5, unit="m^3", bounds=(0.0, None), description="V0 at s = s0")
    area = Parameter(1.0e-3, unit="m^2", bounds=(0.0, None), description="wall area (paper piston)")
    s0 = Parameter(0.0, unit="m", description="wall position at which V = V0")
    orientation = Parameter(1.0, bounds=(-1.0, 1.0), description="σ = +1: V grows with s")
    ambient_pressure = Parameter(0.0, unit="Pa", description="pressure behind the wall area")
    minimum_volume = Parameter(1.0e-8, unit="m^3", bounds=(0.0, None), description="guard floor")
    guard_width = Parameter(1.0e-8, unit="m^3", bounds=(0.0, None), description="guard C¹ width")
    volume_now = Variable(start=1.0e-5, unit="m^3", nominal=1.0e-5, description="chamber volume")

    def equations(self):
        rho, slope = self.density(self.port.p)
        geometric = self.volume + self.orientation * self.area * (self.flange.s - self.s0)
        guarded = smooth_max(geometric, self.minimum_volume, self.guard_width)
        return [
            self.volume_now - guarded,
            self.volume_now * slope * der(self.port.p)
            + rho * der(self.volume_now)
            - self.port.m_flow,
            self.flange.f + self.orientation * (self.port.p - self.ambient_pressure) * self.area,
        ]


class SealLeakage(Component):
    """Piston-band leakage: annular-gap Poiseuille + Couette flow and the film's shear force.

    Geometry: piston (flange_b) in a bore (flange_a), diameter D [m], radial gap h [m],
    band length L [m], eccentricity ε [1] (0 concentric, < 1); oil viscosity μ [Pa·s],
    density ρ [kg/m³] (constant for the flow law). Port a is on the -s side of the
    piston, port b on the +s side; Δp = a.p - b.p; v = der(flange_b.s - flange_a.s),
    the piston's velocity relative to the bore (a Variable, ``v``).

    Volume flow from a to b, measured relative to the piston (the frame of chambers
    whose moving wall is the piston with the full bore area πD²/4, gap included):

        Q = πDh³·(1 + 1.5ε²)·Δp/(12μL) - πDh·v/2

    (relative to the piston the bore drags the gap oil backwards at mean speed v/2).
    a.m_flow = ρQ = -b.m_flow.

    Film force, derived from the gap profile u(y) = v·y/h + Δp/(2μL)·y(h - y): on the
    piston the shear is -μv/h + hΔp/(2L) per area; the chambers (bore area) already
    apply Δp·πDh to the piston that in truth acts on the gap annulus, so the net extra
    force on the piston is -F with

        F = μπDL·v/(h·sqrt(1 - ε²)) + πDh·Δp/2,

    and +F on the bore: flange_b.f = F, flange_a.f = -F (tension convention, like
    :class:`components.mechanical.Damper`). The cross terms cancel in the power, so
    Δp·Q + F·v = πDh³(1 + 1.5ε²)Δp²/(12μL) + μπDLv²/(h·sqrt(1 - ε²)) >= 0: the part
    is passive. The eccentric shear factor 1/sqrt(1 - ε²) is the exact mean of 1/h(θ)
    for h(θ) = h(1 + ε cos θ); the Poiseuille factor 1 + 1.5ε² is Merritt's. Laminar,
    fully developed, inertia-free flow. No regularisation needed (linear).
    Defaults: the paper's 36 mm bore; h 10 µm, L 10 mm, μ 0.013 Pa·s (assumed).
    """

    a = Port(HYDRAULIC)
    b = Port(HYDRAULIC)
    flange_a = Port(TRANSLATIONAL, description="bore / tube")
    flange_b = Port(TRANSLATIONAL, description="piston")
    diameter = Parameter(0.036, unit="m", bounds=(0.0, None), description="bore (paper)")
    gap = Parameter(1.0e-5, unit="m", bounds=(0.0, None), description="radial clearance")
    length = Parameter(0.01, unit="m", bounds=(0.0, None), description="band length")
    eccentricity = Parameter(0.0, bounds=(0.0, 0.99))
    viscosity = Parameter(0.013, unit="Pa.s", bounds=(0.0, None), description="dynamic μ")
    density = Parameter(870.0, unit="kg/m^3", bounds=(0.0, None))
    v = Variable(start=0.0, unit="m/s", nominal=1.0, description="piston velocity rel. bore")

    def volume_flow(self, dp, v):
        D, h, e = self.diameter, self.gap, self.eccentricity
        poiseuille = sympy.pi * D * h**3 * (1 + sympy.Rational(3, 2) * e**2) * dp
        return poiseuille / (12 * self.viscosity * self.length) - sympy.pi * D * h * v / 2

    def film_force(self, dp, v):
        D, h, e = self.diameter, self.gap, self.eccentricity
        shear = self.viscosity * sympy.pi * D * self.length * v / (h * sympy.sqrt(1 - e**2))
        return shear + sympy.pi * D * h * dp / 2

    def equations(self):
        dp = self.a.p - self.b.p
        force = self.film_force(dp, self.v)
        return [
            self.v - der(self.flange_b.s - self.flange_a.s),
            self.a.m_flow - self.density * self.volume_flow(dp, self.v),
            self.a.m_flow + self.b.m_flow,
            self.flange_b.f - force,
            self.flange_a.f + force,
        ]


class CheckValve(Component):
    """One-way valve: an orifice whose area opens smoothly with the forward pressure drop.

    Δp = a.p - b.p (forward a → b).
    Area A(Δp) = A_leak + (A_open - A_leak)·S(Δp), S = :func:`acausal.model.smooth.smooth_step` from 0 at
    p_crack to 1 at p_open (C¹ cubic, zero slope at both ends; not a clip).
    Flow a.m_flow = Cd·A(Δp)·sqrt(2ρ)·signed_sqrt(Δp, p_tr) = -b.m_flow, the orifice law
    of :class:`components.hydraulic.Orifice` with its C¹ laminar region |Δp| < p_tr.
    In reverse (Δp < p_crack) only the leak area passes. Quasi-static (no lift state,
    no hysteresis). Defaults: piston compression check, crack 0.5 bar, full open
    1.0 bar (approx.), 20 mm² open, 1e-9 m² leak, p_tr 1 kPa.
    """

    a = Port(HYDRAULIC)
    b = Port(HYDRAULIC)
    open_area = Parameter(2.0e-5, unit="m^2", bounds=(0.0, None))
    leak_area = Parameter(1.0e-9, unit="m^2", bounds=(0.0, None))
    crack_pressure = Parameter(5.0e4, unit="Pa", description="Δp where opening starts")
    open_pressure = Parameter(1.0e5, unit="Pa", description="Δp where fully open (> crack)")
    discharge_coefficient = Parameter(0.7, bounds=(0.0, 1.0))
    density = Parameter(870.0, unit="kg/m^3", bounds=(0.0, None))
    transition_pressure = Parameter(1.0e3, unit="Pa", bounds=(0.0, None))

    def area(self, dp):
        opening = smooth_step(dp, self.crack_pressure, self.open_pressure)
        return self.leak_area + (self.open_area - self.leak_area) * opening

    def equations(self):
        dp = self.a.p - self.b.p
        law = self.discharge_coefficient * self.area(dp) * sympy.sqrt(2 * self.density)
        flow = law * signed_sqrt(dp, self.transition_pressure)
        return [self.a.m_flow + self.b.m_flow, self.a.m_flow - flow]
