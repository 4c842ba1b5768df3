"""Semi-active (CVSA / CDC) damping valve: a current-controlled proportional relief valve.

Pressures are absolute [Pa]; ``m_flow`` [kg/s] is the mass flow INTO the component at
a port; the current is a causal signal [A]. Sources: Savaresi, Poussot-Vassal,
Spelta, Sename & Dugard, *Semi-Active Suspension Control Design for Vehicles*
(Elsevier 2010) for the CVSA/CDC valve, a solenoid-set, usually pilot-operated
restriction; Dixon, *The Shock Absorber Handbook*, 2nd ed. (2007); the orifice law of
Merritt, *Hydraulic Control Systems* (Wiley 1967) ch. 3, regularised as in
:class:`components.hydraulic.Orifice`. The lag (≈ 5–20 ms) and current range
(≈ 0.3–1.8 A) are approximate engineering values, not from a data sheet.
"""

from __future__ import annotations

import sympy

from acausal.model.component import Component, Parameter, Port, Variable
from acausal.model.domains import HYDRAULIC, SIGNAL
from acausal.model.smooth import signed_sqrt, smooth_ramp
from acausal.model.symbols import der


class ProportionalValve(Component):
    """Current-controlled proportional damping valve: pilot-set relief main stage parallel to a bleed.

    Model chosen (a current-dependent pilot pressure rather than a current-dependent
    area): the solenoid current sets the pilot, hence the relief (set) pressure of the
    main stage; a fixed bleed is in parallel. Δp = a.p - b.p [Pa]; i = ``current.u`` [A].

    Solenoid lag (first order; the coil's L/R of 1–2 ms is lumped into τ)::

        τ·der(setting) = i - setting                  setting [A], the lagged current
        p_set          = p_min + k_i·setting          set_pressure [Pa]

    Main stage (C¹; R = :func:`acausal.model.smooth.smooth_ramp`): the spool follows the
    opening its pressure balance asks for with a first-order lag τ_m::

        e       = R(Δp - p_set, w_p) + R(-Δp - p_set, w_p)   excess over p_set [Pa], even in Δp
        u       = e/Δp_span                                  demanded opening, linear in the excess
        τ_m·der(opening) = u/sqrt(1 + u²) - opening          opening in [0, 1), saturating smoothly
        A       = A_bleed + A_max·opening
        a.m_flow = Cd·A·sqrt(2ρ)·signed_sqrt(Δp, p_tr),  a.m_flow + b.m_flow = 0

    In steady state A = A_bleed + A_c·A_max/sqrt(A_c² + A_max²) with A_c = A_max·e/Δp_span
    (the series law of the quasi-static valve). Why the spool state: with a quasi-static
    opening the flow is flat below p_set (bleed only) and steep above it, so a Newton
    solve for Δp (valve fed by an imposed flow, or in series with another restriction,
    no volume between) from a guess below the knee overshoots into the saturated branch
    and diverges. With the opening a state, the flow law at a given opening is a plain
    orifice, strictly increasing and concave in |Δp|, and Newton converges from the
    previous step's value. (Like every square-root law it still creeps from a guess
    more than about four times the root: near zero flow, start at the outlet pressure.)

    Properties: for any opening in [0, 1) the flow is odd, strictly increasing in Δp and
    has the sign of Δp, so Δp·a.m_flow >= 0 (dissipative) whatever p_set. In steady state
    A >= A_bleed > 0 is even in Δp and non-decreasing in |Δp|, and non-increasing in
    p_set: at a fixed flow the pressure drop (hence the damper force) rises with the
    current whenever the relief stage is open (Δp > p_set); below p_set only the bleed
    passes (the low-speed, bleed-dominated branch). opening starts at 0 (closed); start
    it at its steady value to skip the first τ_m.

    Regularisations (declared widths): smooth_ramp is exactly 0 for x <= 0 and exactly x
    for x >= 2·w_p, w_p = ``opening_width`` [Pa] (default 1e4 Pa = 0.1 bar, small
    against set pressures of 0.2–5 MPa); signed_sqrt with p_tr = ``transition_pressure``
    [Pa] (1 kPa, laminar region at small Δp); u/sqrt(1 + u²) is smooth at u = 0.

    Assumptions: pilot quasi-static, main stage a first-order lag (no spool inertia,
    overshoot, flow forces or hysteresis); linear current-to-set-pressure map (valid
    over the valve's rated current, ≈ 0.3–1.8 A, approx.; for i >= 0, p_set >= p_min
    > 0); constant density for the flow law; fail-safe behaviour at zero current is
    p_min. Defaults (approx., not from a data sheet): τ = 7 ms, τ_m = 1 ms (assumed: a
    pilot-operated main stage faster than the solenoid), p_min = 0.2 MPa, k_i =
    2.5 MPa/A (≈ 4.7 MPa at 1.8 A), A_max = 20 mm², Δp_span = 1 MPa, A_bleed = 0.1 mm²,
    Cd = 0.7, ρ = 870 kg/m³.

    Sources: Savaresi et al., *Semi-Active Suspension Control
    Design for Vehicles* (2010); Merritt, *Hydraulic Control Systems* (1967) ch. 3.
    """

    a = Port(HYDRAULIC, description="inlet (either side; the law is odd)")
    b = Port(HYDRAULIC, description="outlet")
    current = Port(SIGNAL, direction="input", description="solenoid current [A]")

    time_constant = Parameter(
        7.0e-3, unit="s", bounds=(1.0e-6, None), description="solenoid lag τ (§5: 5–20 ms)"
    )
    main_stage_time_constant = Parameter(
        1.0e-3, unit="s", bounds=(1.0e-6, None), description="main-stage lag τ_m"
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
    opening = Variable(start=0.0, nominal=1.0, description="main stage, 0 closed, 1 A_max")

    def demanded_opening(self, dp, set_pressure):
        """u/sqrt(1 + u²), u = excess/Δp_span: the steady opening at Δp and p_set."""
        w = self.opening_width
        excess = smooth_ramp(dp - set_pressure, w) + smooth_ramp(-dp - set_pressure, w)
        demand = excess / self.opening_span
        return demand / sympy.sqrt(1 + demand**2)

    def mass_flow(self, dp, opening):
        area = self.bleed_area + self.maximum_area * opening
        law = self.discharge_coefficient * sympy.sqrt(2 * self.density)
        return law * area * signed_sqrt(dp, self.transition_pressure)

    def equations(self):
        dp = self.a.p - self.b.p
        return [
            self.time_constant * der(self.setting) - (self.current.u - self.setting),
            self.set_pressure - (self.minimum_set_pressure + self.set_pressure_gain * self.setting),
            self.main_stage_time_constant * der(self.opening)
            - (self.demanded_opening(dp, self.set_pressure) - self.opening),
            self.a.m_flow - self.mass_flow(dp, self.opening),
            self.a.m_flow + self.b.m_flow,
        ]
