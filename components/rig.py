"""Servo-hydraulic test rig (MTS 858-like): double-acting actuator and servo valve.

Conventions as in :mod:`components.hydraulic` and :mod:`components.mechanical`:
pressures absolute [Pa]; ``m_flow`` [kg/s] is the mass flow INTO the component at
a port; a flange's ``f`` [N] is the force ON the component there; positions share
one axis. Defaults are the founding paper's Table 2 (Czop & Wszołek 2025, Appl.
Sci. 15, 12297) where it prints a value, and stated assumptions where it does not.
Physics: Merritt, *Hydraulic Control Systems* (Wiley 1967); Jelali & Kroll, *Hydraulic
Servo-systems* (Springer 2003); Thayer, "Transfer functions for Moog servovalves",
Moog Technical Bulletin 103; Czop & Sławik, *Mech. Syst. Signal Process.* 25:1937
(2011), a coupled damper and servo-hydraulic tester model; the paper's rig is its §3.3.
"""

from __future__ import annotations

import sympy

from acausal.model.component import Component, DerivedParameter, Parameter, Port, Variable
from acausal.model.domains import HYDRAULIC, SIGNAL, TRANSLATIONAL
from acausal.model.smooth import signed_sqrt, smooth_sign
from acausal.model.symbols import der

RHO0 = 870.0  # kg/m³, oil density at the reference pressure (same default as hydraulic.Chamber)


class DoubleActingActuator(Component):
    """Double-acting, double-rod hydraulic cylinder with compressible chambers, leakage and friction.

    Kinematics: x = rod.s - body.s [m] is the piston stroke from mid-stroke,
    v = der(rod.s) [m/s] the piston's absolute velocity, and der(x) = v - der(body.s).
    Pressure on port_a pushes the rod along +s (chamber A grows as x grows).

    Oil (per chamber, i = A, B): ρ(p) = ρ0·exp((p - p_ref)/β), the exact law of a
    constant bulk modulus β; chamber volumes V_A = V_A0 + A_A·x, V_B = V_B0 - A_B·x.
    Mass conservation in each chamber, d(ρ_i·V_i)/dt = inflow::

        ρ_A·V_A/β·der(p_A) + ρ_A·A_A·der(x) = port_a.m_flow - m_leak
        ρ_B·V_B/β·der(p_B) - ρ_B·A_B·der(x) = port_b.m_flow + m_leak
        m_leak = ρ0·C_leak·(p_A - p_B)     (cross-port leakage past the piston, A → B)

    so the oil mass ρ_A·V_A + ρ_B·V_B changes only by the port flows. External
    leakage is neglected.

    Forces: force = p_A·A_A - p_B·A_B - b·der(x) [N] is the force of oil and
    friction on the piston (positive along +s); the piston and rod of mass m obey
    m·der(v) = force + rod.f, and the cylinder body, massless here (fix it or give
    it a mass outside), takes the reaction: body.f = force. Atmospheric pressure
    on the two rod ends cancels for a double rod and is ignored. Friction is
    viscous only (Table 2: 10 N·s/m); it dissipates b·der(x)² >= 0.

    Assumptions: Table 2's "chamber leak rate 1e-11 m³/s" is read as a coefficient
    in m³/(s·Pa) (it then gives an oil-column damping ratio ζ_h = C_leak/A·sqrt(β·m/V_t)
    ≈ 0.24, V_t = V_A + V_B (Merritt), the rig's main damping without a specimen;
    6 L/min at 10 MPa across the piston is a generous leak); the leak mass flow uses ρ0.
    The rod port is optional (unconnected: free rod, rod.f = 0); the body port is not. The
    chamber volumes are at mid-stroke and include the line volumes. The stroke is
    not limited (the LVDT range is ±50 mm; keep |x| < V/A ≈ 0.25 m).
    """

    port_a = Port(HYDRAULIC, description="chamber A (pressure pushes the rod along +s)")
    port_b = Port(HYDRAULIC, description="chamber B (pressure pushes the rod along -s)")
    rod = Port(
        TRANSLATIONAL,
        optional=True,
        description="piston rod, carries the piston mass (free if unconnected)",
    )
    body = Port(TRANSLATIONAL, description="cylinder body (connect to the frame)")

    area_a = Parameter(3.73e-4, unit="m^2", bounds=(0.0, None), description="annulus area A")
    area_b = Parameter(3.73e-4, unit="m^2", bounds=(0.0, None), description="annulus area B")
    volume_a = Parameter(
        9.32e-5, unit="m^3", bounds=(0.0, None), description="chamber A volume at mid-stroke"
    )
    volume_b = Parameter(
        9.32e-5, unit="m^3", bounds=(0.0, None), description="chamber B volume at mid-stroke"
    )
    bulk_modulus = Parameter(1.5e9, unit="Pa", bounds=(0.0, None), description="oil bulk modulus")
    reference_density = Parameter(
        RHO0, unit="kg/m^3", bounds=(0.0, None), description="oil density at p_ref"
    )
    reference_pressure = Parameter(
        1.0e5, unit="Pa", description="pressure of the reference density"
    )
    leakage = Parameter(
        1.0e-11, unit="m^3/(s.Pa)", bounds=(0.0, None), description="cross-port leakage coefficient"
    )
    piston_mass = Parameter(10.0, unit="kg", bounds=(0.0, None), description="piston and rod mass")
    friction = Parameter(
        10.0, unit="N.s/m", bounds=(0.0, None), description="viscous friction coefficient"
    )

    v = Variable(start=0.0, unit="m/s", nominal=0.1, description="piston absolute velocity")
    x = Variable(
        start=0.0, unit="m", nominal=1.0e-2, description="stroke from mid-stroke, rod.s - body.s"
    )
    force = Variable(
        start=0.0, unit="N", nominal=1.0e3, description="oil force minus friction on the piston"
    )
    leak_flow = Variable(
        start=0.0, unit="kg/s", nominal=1.0e-3, description="leak mass flow A -> B"
    )

    def density(self, p):
        return self.reference_density * sympy.exp((p - self.reference_pressure) / self.bulk_modulus)

    def equations(self):
        p_a, p_b = self.port_a.p, self.port_b.p
        rho_a, rho_b = self.density(p_a), self.density(p_b)
        v_a = self.volume_a + self.area_a * self.x
        v_b = self.volume_b - self.area_b * self.x
        xdot = der(self.x)
        return [
            self.x - (self.rod.s - self.body.s),
            der(self.rod.s) - self.v,
            self.leak_flow - self.reference_density * self.leakage * (p_a - p_b),
            rho_a * v_a / self.bulk_modulus * der(p_a)
            + rho_a * self.area_a * xdot
            - (self.port_a.m_flow - self.leak_flow),
            rho_b * v_b / self.bulk_modulus * der(p_b)
            - rho_b * self.area_b * xdot
            - (self.port_b.m_flow + self.leak_flow),
            self.force - (p_a * self.area_a - p_b * self.area_b - self.friction * xdot),
            self.piston_mass * der(self.v) - (self.force + self.rod.f),
            self.body.f - self.force,
        ]


def _land_coefficient(rated_flow, rated_pressure_drop):
    """K_v = Q_rated / sqrt(Δp_rated/2) [m³/(s·√Pa)]: the rated drop is split over two lands."""
    return rated_flow / (rated_pressure_drop / 2.0) ** 0.5


class ServoValve(Component):
    """Four-way, critically lapped servo valve with second-order spool dynamics.

    Spool (normalised position x_v, x_v = ±1 at full opening; command.u normalised
    to ±1 of valve full scale)::

        der(x_v) = w_v,   der(w_v) = ω²·(command.u - x_v) - 2ζω·w_v,   ω = 2π·f_n

    (no spool stroke limit: saturate the command upstream, e.g. the PID's smooth limits).

    Flow per metering land, volumetric, with the rated-flow law
    Q = K_v·opening·r(Δp), r = :func:`acausal.model.smooth.signed_sqrt` with
    transition ``transition_pressure`` (C¹, odd, finite slope at 0), and
    K_v = Q_rated/sqrt(Δp_rated/2) (the rated drop is the total over two lands)::

        Q_PA = K_v·x⁺·r(p_S - p_A) + G·(p_S - p_A)     supply → A
        Q_AT = K_v·x⁻·r(p_A - p_T) + G·(p_A - p_T)     A → return
        Q_PB = K_v·x⁻·r(p_S - p_B) + G·(p_S - p_B)     supply → B
        Q_BT = K_v·x⁺·r(p_B - p_T) + G·(p_B - p_T)     B → return

    with the smooth openings x⁺ = (x_v + |x_v|~)/2, x⁻ = (|x_v|~ - x_v)/2, where
    |x|~ = x·smooth_sign(x, δ) is C¹ and exact for |x| >= δ (``lap_width``). G is
    a tiny laminar leakage on every land that keeps the pressures defined with the
    spool centred. Mass flows use the constant density ρ0; mass is conserved exactly
    (supply.m_flow + return.m_flow + port_a.m_flow + port_b.m_flow = 0)::

        supply.m_flow = ρ0·(Q_PA + Q_PB)     port_a.m_flow = -ρ0·(Q_PA - Q_AT)
        return.m_flow = -ρ0·(Q_AT + Q_BT)    port_b.m_flow = -ρ0·(Q_PB - Q_BT)

    A positive command sends oil to port A.

    Assumptions (the paper prints no valve data): rated 63 L/min at 7 MPa total
    drop, f_n = 150 Hz, ζ = 0.8 (Moog G761-like; servo-valve spools
    typically show 80–250 Hz, 0.5–0.8, approx., Thayer's TB 103); G = 1e-13 m³/(s·Pa) (0.13 L/min per land at 21 MPa);
    supply about 21 MPa and return about 0.1 MPa absolute are set by the pressure
    sources the ports connect to. No flow forces, no hysteresis, no null bias.
    """

    command = Port(
        SIGNAL, direction="input", description="valve command, normalised (±1 = full scale)"
    )
    supply = Port(HYDRAULIC, description="pressure port P (e.g. 21 MPa)")
    tank = Port(HYDRAULIC, description="return port T (e.g. 0.1 MPa abs)")
    port_a = Port(HYDRAULIC, description="control port A (positive command opens P → A)")
    port_b = Port(HYDRAULIC, description="control port B")

    rated_flow = Parameter(
        63.0 / 60000.0,
        unit="m^3/s",
        bounds=(0.0, None),
        description="rated flow at full opening (63 L/min)",
    )
    rated_pressure_drop = Parameter(
        7.0e6, unit="Pa", bounds=(0.0, None), description="total valve drop at rated flow"
    )
    natural_frequency = Parameter(
        150.0, unit="Hz", bounds=(0.0, None), description="spool natural frequency"
    )
    damping_ratio = Parameter(0.8, unit="1", bounds=(0.0, None), description="spool damping ratio")
    leakage = Parameter(
        1.0e-13, unit="m^3/(s.Pa)", bounds=(0.0, None), description="laminar leakage per land"
    )
    transition_pressure = Parameter(
        1.0e5, unit="Pa", bounds=(0.0, None), description="signed_sqrt transition"
    )
    lap_width = Parameter(
        1.0e-3, unit="1", bounds=(0.0, None), description="smoothing width of the openings"
    )
    density = Parameter(
        RHO0, unit="kg/m^3", bounds=(0.0, None), description="density for mass flow"
    )

    coefficient = DerivedParameter(
        function=_land_coefficient,
        arguments=("rated_flow", "rated_pressure_drop"),
        unit="m^3/(s.Pa^0.5)",
        description="flow coefficient per land",
    )

    spool = Variable(start=0.0, unit="1", nominal=1.0, description="normalised spool position")
    spool_velocity = Variable(start=0.0, unit="1/s", nominal=1.0e3, description="spool velocity")

    def equations(self):
        omega = 2 * sympy.pi * self.natural_frequency
        x = self.spool
        magnitude = x * smooth_sign(x, self.lap_width)
        opening_pa = (x + magnitude) / 2
        opening_at = (magnitude - x) / 2
        p_s, p_t, p_a, p_b = self.supply.p, self.tank.p, self.port_a.p, self.port_b.p

        def land(opening, drop):
            return (
                self.coefficient * opening * signed_sqrt(drop, self.transition_pressure)
                + self.leakage * drop
            )

        q_pa = land(opening_pa, p_s - p_a)
        q_at = land(opening_at, p_a - p_t)
        q_pb = land(opening_at, p_s - p_b)
        q_bt = land(opening_pa, p_b - p_t)
        rho = self.density
        return [
            der(self.spool) - self.spool_velocity,
            der(self.spool_velocity)
            - (
                omega**2 * (self.command.u - x)
                - 2 * self.damping_ratio * omega * self.spool_velocity
            ),
            self.supply.m_flow - rho * (q_pa + q_pb),
            self.tank.m_flow + rho * (q_at + q_bt),
            self.port_a.m_flow + rho * (q_pa - q_at),
            self.port_b.m_flow + rho * (q_pb - q_bt),
        ]
