"""Semi-active (CVSA / CDC) damping valve: a current-controlled proportional relief valve.

Pressures are absolute [Pa]; ``m_flow`` [kg/s] is the mass flow INTO the component at
a port; the current is a causal signal [A]. Reference:
``/work/shared/reference/damper-physics.md`` §5 ("CVSA / CDC semi-active": a solenoid,
pilot-operated proportional valve modelled as a restriction with a current-dependent
pilot pressure p_pilot(i), a first-order lag τ ≈ 5–20 ms, current ≈ 0.3–1.8 A) and §2
(orifice law and its regularisation).
"""

from __future__ import annotations

import sympy

from acausal.model.component import Component, Parameter, Port, Variable
from acausal.model.domains import HYDRAULIC, SIGNAL
from acausal.model.smooth import signed_sqrt, smooth_ramp
from acausal.model.symbols import der


class ProportionalValve(Component):
    """Current-controlled proportional damping valve: pilot-set relief stage parallel to a bleed.

    Model chosen (reference §5, the p_pilot(i) option): the solenoid current sets the
    pilot, hence the relief (set) pressure of the main stage; a fixed bleed is in
    parallel. Δp = a.p - b.p [Pa]; i = ``current.u`` [A].

    Solenoid lag (first order; the coil's L/R of 1–2 ms is lumped into τ)::

        τ·der(setting) = i - setting                  setting [A], the lagged current
        p_set          = p_min + k_i·setting          set_pressure [Pa]

    Main-stage opening and flow (C¹; R = :func:`acausal.model.smooth.smooth_ramp`)::

        e     = R(Δp - p_set, w_p) + R(-Δp - p_set, w_p)     excess over p_set [Pa], even in Δp
        A_c   = A_max·e/Δp_span                              linear opening with the excess
        A     = A_bleed + A_c·A_max/sqrt(A_c² + A_max²)      saturates smoothly at A_max
        a.m_flow = Cd·A·sqrt(2ρ)·signed_sqrt(Δp, p_tr),  a.m_flow + b.m_flow = 0

    Flow is odd in Δp (a symmetric, two-way valve; in a uniflow CDC damper the check
    valves make the flow one-way through it, which this law also covers). Properties:
    A >= A_bleed > 0 is even in Δp and non-decreasing in |Δp|, signed_sqrt is odd and
    strictly increasing, so the flow is odd, strictly increasing in Δp and has the sign
    of Δp: Δp·a.m_flow >= 0 (dissipative) whatever p_set. A is non-increasing in p_set,
    so at a fixed flow the pressure drop (hence the damper force) rises with the
    current whenever the relief stage is open (Δp > p_set); below p_set only the bleed
    passes (the low-speed, bleed-dominated branch).

    Regularisations (declared widths): smooth_ramp is exactly 0 for x <= 0 and exactly x
    for x >= 2·w_p, w_p = ``opening_width`` [Pa] (default 1e4 Pa = 0.1 bar, small
    against set pressures of 0.2–5 MPa); signed_sqrt with p_tr = ``transition_pressure``
    [Pa] (1 kPa, laminar region at small Δp); the series law A_c·A_max/sqrt(A_c² + A_max²)
    = (A_c⁻² + A_max⁻²)^(-1/2) is smooth at A_c = 0.

    Assumptions: quasi-static main stage and pilot (no spool inertia, no pilot-flow
    dynamics, no hysteresis); linear current-to-set-pressure map (valid over the
    valve's rated current, ≈ 0.3–1.8 A, reference §5; for i >= 0, p_set >= p_min > 0);
    constant density for the flow law; fail-safe behaviour at zero current is p_min.
    Defaults (approx., not from a data sheet): τ = 7 ms, p_min = 0.2 MPa, k_i = 2.5 MPa/A
    (≈ 4.7 MPa at 1.8 A), A_max = 20 mm², Δp_span = 1 MPa, A_bleed = 0.1 mm², Cd = 0.7,
    ρ = 870 kg/m³.

    Use: drive it from chambers (pressure states). Joined directly to an imposed mass
    flow, Δp is left to the Newton solve, which can fail where the flat bleed-only branch
    (Δp < p_set) meets the relief branch.

    Sources: damper-physics.md §2, §5; Savaresi et al., *Semi-Active Suspension Control
    Design for Vehicles* (2010); Merritt, *Hydraulic Control Systems* (1967) ch. 3.
    """

    a = Port(HYDRAULIC, description="inlet (either side; the law is odd)")
    b = Port(HYDRAULIC, description="outlet")
    current = Port(SIGNAL, direction="input", description="solenoid current [A]")

    time_constant = Parameter(
        7.0e-3, unit="s", bounds=(1.0e-6, None), description="solenoid lag τ (§5: 5–20 ms)"
    )
    minimum_set_pressure = Parameter(
        2.0e5, unit="Pa", bounds=(0.0, None), description="p_min, set pressure at 0 A"
    )
    set_pressure_gain = Parameter(
        2.5e6, unit="Pa/A", bounds=(0.0, None), description="k_i, set pressure per ampere"
    )
    maximum_area = Parameter(
        2.0e-5, unit="m^2", bounds=(0.0, None), description="A_max, main stage"
    )
    opening_span = Parameter(
        1.0e6, unit="Pa", bounds=(0.0, None), description="Δp_span, excess for A_c = A_max"
    )
    bleed_area = Parameter(1.0e-7, unit="m^2", bounds=(0.0, None), description="A_bleed, fixed")
    discharge_coefficient = Parameter(0.7, bounds=(0.0, 1.0))
    density = Parameter(870.0, unit="kg/m^3", bounds=(0.0, None))
    opening_width = Parameter(
        1.0e4, unit="Pa", bounds=(0.0, None), description="w_p, C¹ width of the relief onset"
    )
    transition_pressure = Parameter(
        1.0e3, unit="Pa", bounds=(0.0, None), description="p_tr of signed_sqrt"
    )

    setting = Variable(start=0.0, unit="A", nominal=1.0, description="lagged current")
    set_pressure = Variable(start=2.0e5, unit="Pa", nominal=1.0e6, description="p_set")

    def area(self, dp, set_pressure):
        w = self.opening_width
        excess = smooth_ramp(dp - set_pressure, w) + smooth_ramp(-dp - set_pressure, w)
        opening = self.maximum_area * excess / self.opening_span
        main = opening * self.maximum_area / sympy.sqrt(opening**2 + self.maximum_area**2)
        return self.bleed_area + main

    def mass_flow(self, dp, set_pressure):
        law = self.discharge_coefficient * sympy.sqrt(2 * self.density)
        return law * self.area(dp, set_pressure) * signed_sqrt(dp, self.transition_pressure)

    def equations(self):
        dp = self.a.p - self.b.p
        return [
            self.time_constant * der(self.setting) - (self.current.u - self.setting),
            self.set_pressure - (self.minimum_set_pressure + self.set_pressure_gain * self.setting),
            self.a.m_flow - self.mass_flow(dp, self.set_pressure),
            self.a.m_flow + self.b.m_flow,
        ]
