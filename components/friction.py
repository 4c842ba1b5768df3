"""Smooth Stribeck friction between two translational flanges (seal, guide, band, rig).

Sources: Armstrong-Hélouvry, Dupont & Canudas de Wit, "A survey of models, analysis
tools and compensation methods for the control of machines with friction",
*Automatica* 30(7):1083–1138 (1994) (the Stribeck map); Canudas de Wit et al., *IEEE
Trans. Autom. Control* 40(3):419–425 (1995) (LuGre, not used here); MathWorks Simscape
"Translational Friction" (the smoothed sign); damper values (approx.) after Dixon,
*The Shock Absorber Handbook*, 2nd ed. (2007).
"""

from __future__ import annotations

import sympy

from acausal.model.component import Parameter, Variable
from acausal.model.smooth import smooth_sign
from acausal.model.symbols import der
from components.mechanical import _TwoFlange


class Friction(_TwoFlange):
    """Viscous + Coulomb + Stribeck (stiction) friction, static map, C¹ in v.

    v = der(flange_b.s - flange_a.s) [m/s] (a Variable, ``v``), and the tension

        F = c_v·v + (F_c + (F_s - F_c)·exp(-(v/v_s)²))·smooth_sign(v, v_w)

    with flange_b.f = F, flange_a.f = -F (as :class:`components.mechanical.Damper`:
    the force on the faster body opposes the relative motion). F is odd in v, and
    F·v >= 0 whenever c_v >= 0 and F_s >= 0, F_c >= 0 (smooth_sign has the sign of v),
    so the element only dissipates.
    Regularisation: smooth_sign is sign(v) for |v| >= v_w, the odd C¹ cubic inside;
    v_w [m/s] should be well below v_s (default 1e-4 m/s vs 5e-3 m/s; usual
    regularisation widths are 1e-4–1e-3 m/s). A static map: it cannot truly stick;
    under a force below F_s the flanges creep at |v| < v_w. No pre-sliding (LuGre) state.
    Defaults (approx., handbook ranges; the paper identifies them from ±5 mm/s loops):
    F_c 50 N, F_s 65 N (F_s/F_c = 1.3), v_s 5 mm/s, c_v 50 N·s/m.
    """

    viscous = Parameter(50.0, unit="N.s/m", bounds=(0.0, None), description="c_v")
    coulomb = Parameter(50.0, unit="N", bounds=(0.0, None), description="F_c")
    static = Parameter(65.0, unit="N", bounds=(0.0, None), description="F_s, breakaway")
    stribeck_velocity = Parameter(5.0e-3, unit="m/s", bounds=(0.0, None), description="v_s")
    velocity_width = Parameter(1.0e-4, unit="m/s", bounds=(0.0, None), description="v_w")
    v = Variable(start=0.0, unit="m/s", nominal=1.0, description="relative velocity")

    def force(self, v):
        stribeck = (self.static - self.coulomb) * sympy.exp(-((v / self.stribeck_velocity) ** 2))
        return self.viscous * v + (self.coulomb + stribeck) * smooth_sign(v, self.velocity_width)

    def equations(self):
        force = self.force(self.v)
        return [
            self.v - der(self.elongation()),
            self.flange_b.f - force,
            self.flange_a.f + force,
        ]
