"""Hydraulics with mass flow as the through variable: chambers, restrictions, pressure sources.

Pressures are absolute [Pa]; ``m_flow`` [kg/s] is the mass flow INTO the
component at a port, so mass is conserved exactly at nodes and across restrictions.
"""

from __future__ import annotations

import sympy

from acausal.model.component import Component, Parameter, Port
from acausal.model.domains import HYDRAULIC, SIGNAL
from acausal.model.smooth import signed_sqrt
from acausal.model.symbols import der, time


class Chamber(Component):
    """Fixed volume of oil with a constant bulk modulus.

    Density ρ(p) = ρ0·exp((p - p_ref)/β), the exact law of constant β = ρ·dp/dρ.
    Mass balance: d(ρV)/dt = port.m_flow, i.e. V·ρ(p)/β·der(p) = port.m_flow.
    Volume V [m³], bulk modulus β [Pa], ρ0 [kg/m³] at p_ref [Pa].
    """

    port = Port(HYDRAULIC)
    volume = Parameter(1.0e-5, unit="m^3", bounds=(0.0, None))
    bulk_modulus = Parameter(1.5e9, unit="Pa", bounds=(0.0, None))
    reference_density = Parameter(870.0, unit="kg/m^3", bounds=(0.0, None))
    reference_pressure = Parameter(1.0e5, unit="Pa")

    def density(self):
        return self.reference_density * sympy.exp(
            (self.port.p - self.reference_pressure) / self.bulk_modulus
        )

    def equations(self):
        return [
            self.volume * self.density() / self.bulk_modulus * der(self.port.p) - self.port.m_flow
        ]


class LaminarRestriction(Component):
    """Linear (laminar) restriction: a.m_flow = G·(a.p - b.p), G [kg/(s·Pa)]; mass passes through."""

    a = Port(HYDRAULIC)
    b = Port(HYDRAULIC)
    conductance = Parameter(1.0e-9, unit="kg/(s.Pa)", bounds=(0.0, None))

    def equations(self):
        return [
            self.a.m_flow + self.b.m_flow,
            self.a.m_flow - self.conductance * (self.a.p - self.b.p),
        ]


class Orifice(Component):
    """Sharp-edged orifice: turbulent square-root law with a C¹ laminar region.

    a.m_flow = Cd·A·sqrt(2ρ)·r(Δp), Δp = a.p - b.p, where r is sign(Δp)·sqrt(|Δp|)
    for |Δp| >= p_tr and an odd cubic inside (:func:`acausal.model.smooth.signed_sqrt`),
    so the flow is odd, strictly increasing and C¹ in Δp. ρ is a constant density
    [kg/m³] for the flow law; A [m²]; p_tr [Pa], the transition pressure.
    """

    a = Port(HYDRAULIC)
    b = Port(HYDRAULIC)
    area = Parameter(2.0e-7, unit="m^2", bounds=(0.0, None))
    discharge_coefficient = Parameter(0.7, bounds=(0.0, 1.0))
    density = Parameter(870.0, unit="kg/m^3", bounds=(0.0, None))
    transition_pressure = Parameter(1.0e3, unit="Pa", bounds=(0.0, None))

    def equations(self):
        law = self.discharge_coefficient * self.area * sympy.sqrt(2 * self.density)
        flow = law * signed_sqrt(self.a.p - self.b.p, self.transition_pressure)
        return [self.a.m_flow + self.b.m_flow, self.a.m_flow - flow]


class PressureSource(Component):
    """Holds its port at the pressure of its input signal [Pa], delivering any flow."""

    port = Port(HYDRAULIC)
    pressure = Port(SIGNAL, direction="input", description="pressure [Pa]")

    def equations(self):
        return [self.port.p - self.pressure.u]


class SinePressure(Component):
    """Holds its port at p(t) = mean + amplitude·sin(2π·frequency·t) [Pa]."""

    port = Port(HYDRAULIC)
    mean = Parameter(2.0e6, unit="Pa")
    amplitude = Parameter(1.0e6, unit="Pa")
    frequency = Parameter(10.0, unit="Hz", bounds=(0.0, None))

    def equations(self):
        return [
            self.port.p
            - self.mean
            - self.amplitude * sympy.sin(2 * sympy.pi * self.frequency * time)
        ]
