"""Rubber top mount with the founding paper's force and displacement multipliers.

Sources: the multipliers are design variables x5 (force) and x6 (displacement),
0.6–1.4, of Czop & Wszołek, "Multi-Objective Pareto Optimization of Hydraulic Shock
Absorbers Using a Multi-Domain Modeling Framework", *Appl. Sci.* 15, 12297 (2025),
§5.2 and Table 6. Typical mount stiffness and loss angle (approx.): Kaldas et al.,
*Shock and Vibration* (2014), the paper's ref. [5]; Sjöberg & Kari, *Veh. Syst. Dyn.*
37:217–236 (2002); Berg, *Veh. Syst. Dyn.* 30:197–212 (1998) for the friction left out.
"""

from __future__ import annotations

from acausal.model.component import Parameter, Variable
from acausal.model.symbols import der
from components.mechanical import _TwoFlange


class TopMount(_TwoFlange):
    """Progressive elastic + Kelvin viscous mount between two flanges, scaled by s_F and s_x.

    x = flange_b.s - flange_a.s - x0 [m] (compression negative), v = der(x) [m/s]
    (a Variable, ``v``). Reference characteristic

        F_ref(x, v) = k1·x + k3·x³ + c·v

    and the paper's map F = s_F·F_ref(x/s_x, v/s_x), so stiffness and damping scale by
    s_F/s_x, k3 by s_F/s_x³, force by s_F at a displacement scaled by s_x. Tension
    convention: flange_b.f = F, flange_a.f = -F (as :class:`components.mechanical.Spring`).
    Odd and smooth (polynomial; no regularisation). Passive for k1, k3, c >= 0: the
    elastic part stores s_F·s_x·(k1 ξ²/2 + k3 ξ⁴/4), ξ = x/s_x; the viscous part
    dissipates s_F·c·v²/s_x.
    Defaults (assumed; the paper gives only the multipliers): k1 = 1.0e6 N/m
    (1 kN/mm, mid of 0.3–2 kN/mm), k3 = 1.33e10 N/m³ (tangent stiffness doubles at
    5 mm), c = 300 N·s/m (loss angle ≈ 10° at 100 Hz: c = k1·tan δ/ω). No bump stop,
    no Berg friction or Maxwell branches (amplitude and frequency dependence absent).
    """

    k1 = Parameter(1.0e6, unit="N/m", bounds=(0.0, None), description="linear stiffness")
    k3 = Parameter(1.33e10, unit="N/m^3", bounds=(0.0, None), description="cubic stiffness")
    c = Parameter(300.0, unit="N.s/m", bounds=(0.0, None), description="viscous damping")
    x0 = Parameter(0.0, unit="m", description="unloaded length")
    force_multiplier = Parameter(1.0, bounds=(0.1, 10.0), description="s_F (paper x5)")
    displacement_multiplier = Parameter(1.0, bounds=(0.1, 10.0), description="s_x (paper x6)")
    v = Variable(start=0.0, unit="m/s", nominal=1.0, description="deflection rate")

    def reference_force(self, x, v):
        return self.k1 * x + self.k3 * x**3 + self.c * v

    def equations(self):
        x = self.elongation() - self.x0
        s_f, s_x = self.force_multiplier, self.displacement_multiplier
        force = s_f * self.reference_force(x / s_x, self.v / s_x)
        return [
            self.v - der(self.elongation()),
            self.flange_b.f - force,
            self.flange_a.f + force,
        ]
