"""Twin-tube damper parts: the reserve chamber (oil under a low-pressure gas cushion).

Pressures are absolute [Pa]; ``m_flow`` [kg/s] is the mass flow INTO the component at
a port. Sources: twin-tube layout, reserve charge pressure (1–8 bar, approx.) and the
base valve between compression chamber and reserve: Dixon, *The Shock Absorber
Handbook*, 2nd ed. (Wiley/SAE 2007); emulsion oil and polytropic gas as in
:mod:`components.oil` and :mod:`components.gas` (Merritt, *Hydraulic Control Systems*,
1967).

The base valve is not a component here: it is an assembly of existing parts between
the compression chamber and the reserve, a ``check_valve`` (intake, reserve →
compression) in parallel with a ``shim_stack_valve`` (compression → reserve), optionally
with an ``orifice`` bleed::

    base_compression: {type: shim_stack_valve}          # a: compression chamber, b: reserve
    base_intake: {type: check_valve, parameters: {crack_pressure: 1.0e4, open_pressure: 3.0e4}}
    reserve: {type: reserve_chamber, start: {port.p: {start: 2.5e5, fixed: true}}}
    connections:
      - [compression.port, base_compression.a, base_intake.b]
      - [base_compression.b, base_intake.a, reserve.port]

(intake crack 0.1–0.5 bar, approx.; tests/test_semiactive_twintube.py runs it).
"""

from __future__ import annotations

from acausal.model.component import Parameter, Port, Variable
from acausal.model.domains import HYDRAULIC
from acausal.model.symbols import der
from components.oil import _Emulsion


class ReserveChamber(_Emulsion):
    """Reserve tube of a twin-tube damper: oil under a sealed polytropic gas cushion.

    A rigid volume V_t [m³] holds oil (volume V_o) and gas (volume V_g) with V_o + V_g
    = V_t. The free surface is massless and the reserve is lumped (no hydrostatic head),
    so the oil and the gas share one pressure p = port.p. Gas of fixed mass, polytropic:

        p·V_g^n = p_0·V_g0^n,   i.e.  V_g = V_g0·(p_0/p)^(1/n)      (``gas_volume``)
        V_o = V_t - V_g                                              (``oil_volume``)

    Oil mass balance (emulsion ρ(p) of :mod:`components.oil`, shared parameters):

        d(ρ(p)·V_o)/dt = port.m_flow,   with der(V_o) = -der(V_g) = V_g/(n·p)·der(p):
        [V_o·dρ/dp + ρ·V_g/(n·p)]·der(p) = port.m_flow

    so p is the one state and the oil mass ρ(p)·V_o changes exactly by the port flow
    (mass-conserving to solver tolerance); oil in displaces gas one for one in volume.
    The initial oil volume follows from the start pressure: V_o(0) = V_t - V_g0·(p_0/p(0))^(1/n);
    start port.p at p_0 for the charged state (V_g = V_g0).

    Parameters: V_t = ``volume`` (2.5e-4 m³, approx. for a 250 mm reserve annulus),
    p_0 = ``charge_pressure`` (2.5e5 Pa; 1–8 bar is usual, Dixon 2007), V_g0 =
    ``charge_gas_volume`` (1.0e-4 m³ at p_0, assumed), n = ``polytropic_exponent`` (1.4,
    adiabatic: the gas–wall thermal time constant is seconds; use 1.0 for
    slow strokes); oil β, ρ_0, p_ref, entrained-gas ratio, T, R_s as in
    :class:`components.oil.OilChamber`.

    Assumptions: ideal gas with constant n, no gas dissolution, no aeration or foaming of
    the reserve by the base-valve jet (a known risk; not modelled), no
    wall compliance. Valid while 0 < V_g < V_t (not guarded: if the oil would fill the
    tube, p rises without bound; V_o < 0 means the reserve has run dry, which the user
    must avoid by sizing). No regularisation needed.
    """

    port = Port(HYDRAULIC, description="to the base valve")
    volume = Parameter(2.5e-4, unit="m^3", bounds=(0.0, None), description="V_t, oil + gas")
    charge_pressure = Parameter(2.5e5, unit="Pa", bounds=(0.0, None), description="p_0")
    charge_gas_volume = Parameter(
        1.0e-4, unit="m^3", bounds=(0.0, None), description="V_g0, gas volume at p_0"
    )
    polytropic_exponent = Parameter(1.4, bounds=(1.0, 1.67), description="n")
    gas_volume = Variable(start=1.0e-4, unit="m^3", nominal=1.0e-4, description="V_g")
    oil_volume = Variable(start=1.5e-4, unit="m^3", nominal=1.0e-4, description="V_o")

    def equations(self):
        p = self.port.p
        n = self.polytropic_exponent
        rho, slope = self.density(p)
        return [
            self.gas_volume - self.charge_gas_volume * (self.charge_pressure / p) ** (1 / n),
            self.oil_volume - (self.volume - self.gas_volume),
            (self.oil_volume * slope + rho * self.gas_volume / (n * p)) * der(p) - self.port.m_flow,
        ]
