"""Gas spring of a monotube damper: nitrogen behind a floating piston.

Pressures absolute [Pa]; ``m_flow`` [kg/s] INTO the component; a flange's ``f`` [N] is
the force ON the component (see :mod:`components.mechanical`). Sources: the
massless, frictionless floating piston and the values (initial gas pressure, piston
area) of Czop & Wszołek, "Multi-Objective Pareto Optimization of Hydraulic Shock
Absorbers Using a Multi-Domain Modeling Framework", *Appl. Sci.* 15, 12297 (2025), Table 1;
the oil-side balance and polytropic gas after Merritt, *Hydraulic Control Systems*
(Wiley 1967); Dixon, *The Shock Absorber Handbook*, 2nd ed. (2007).
"""

from __future__ import annotations

from acausal.model.component import Parameter, Port, Variable
from acausal.model.domains import HYDRAULIC, TRANSLATIONAL
from acausal.model.symbols import der
from components.oil import _Emulsion


class GasSpring(_Emulsion):
    """Polytropic nitrogen volume behind a floating piston, with the oil space in front of it.

    Axis: the oil side is on the -s side of the piston, the gas on the +s side;
    s = flange.s [m] is the piston position, s0 [m] its position at charge.

    Gas:    V_g = V_g0 - A·(s - s0),   p_g·V_g^n = p_g0·V_g0^n   (p_g = ``gas_pressure``)
    Oil:    V_o = V_o0 + A·(s - s0),   d(ρ(p)·V_o)/dt = port.m_flow,  p = port.p,
            i.e. V_o·dρ/dp·der(p) + ρ·A·der(s) = port.m_flow  (emulsion ρ(p) of
            :mod:`components.oil`, parameters shared with :class:`components.oil.OilChamber`).
    Piston: massless, so its force balance is algebraic:
            (p - p_g)·A + flange.f = 0, flange.f being the force the node applies to
            the piston (ON the component); the node is pushed by -flange.f = (p - p_g)·A
            towards +s, i.e. oil pressure above gas pressure drives the piston into the gas.
    The flange is optional: unconnected, flange.f = 0 and the piston is the paper's
    massless, frictionless one, p = p_g. Join a mass or a
    :class:`components.friction.Friction` to it for a real piston.

    What is exact: the oil mass balance (the oil space's own compressibility is in it,
    and with V_o0 = 0 it reduces to m_flow = ρ(p)·A·der(s), exact for an oil space of
    zero volume); the gas mass is fixed (sealed). What is assumed: polytropic gas with
    constant n (no heat-transfer state), ideal gas, no seal leakage past the piston.

    Exponent: default n = 1.4 (adiabatic N2). The gas-to-wall thermal time constant is
    a few seconds (approx.) while the paper's sine and random tests run at 1–50 Hz,
    so the gas has no time to exchange heat; use n = 1.0 for quasi-static strokes.
    Defaults: p_g0 = 3.0e6 Pa (paper), A = 1.0e-3 m² (the floating piston fills the
    36 mm bore, paper piston area), V_g0 = 1.0e-4 m³ (assumed; the paper gives none),
    V_o0 = 0 (the oil space is usually modelled as the compression chamber).
    No regularisation; valid while V_g > 0 (not guarded: the gas pressure itself
    rises without bound as V_g → 0).
    """

    port = Port(HYDRAULIC, description="oil side")
    flange = Port(TRANSLATIONAL, optional=True, description="floating piston")
    area = Parameter(1.0e-3, unit="m^2", bounds=(0.0, None), description="floating piston")
    gas_volume = Parameter(1.0e-4, unit="m^3", bounds=(0.0, None), description="V_g0 at s0")
    charge_pressure = Parameter(3.0e6, unit="Pa", bounds=(0.0, None), description="p_g0 (paper)")
    polytropic_exponent = Parameter(1.4, bounds=(1.0, 1.67), description="n")
    oil_volume = Parameter(0.0, unit="m^3", bounds=(0.0, None), description="V_o0 at s0")
    s0 = Parameter(0.0, unit="m", description="piston position at charge")
    gas_pressure = Variable(start=3.0e6, unit="Pa", nominal=1.0e6, description="p_g")

    def equations(self):
        stroke = self.flange.s - self.s0
        gas = self.gas_volume - self.area * stroke
        oil = self.oil_volume + self.area * stroke
        rho, slope = self.density(self.port.p)
        return [
            self.gas_pressure
            - self.charge_pressure * (self.gas_volume / gas) ** self.polytropic_exponent,
            oil * slope * der(self.port.p)
            + rho * self.area * der(self.flange.s)
            - self.port.m_flow,
            (self.port.p - self.gas_pressure) * self.area + self.flange.f,
        ]
