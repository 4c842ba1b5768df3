"""Translational mechanics: masses, springs, dampers, fixed points, force and position sources.

Sign convention (Modelica's): a flange's force ``f`` is the force acting ON the
component at that flange; positions ``s`` are along one common axis.
"""

from __future__ import annotations

import sympy

from acausal.model.component import Component, Parameter, Port, Variable
from acausal.model.domains import SIGNAL, TRANSLATIONAL
from acausal.model.symbols import der, time


class Mass(Component):
    """Point mass on one flange.

    Equations: der(s) = v, m·der(v) = f, with s = flange.s [m], v [m/s], f = flange.f [N]
    the resultant force on the mass from everything joined at its node.
    """

    flange = Port(TRANSLATIONAL)
    m = Parameter(1.0, unit="kg", bounds=(0.0, None), description="mass")
    v = Variable(start=0.0, unit="m/s", nominal=1.0, description="velocity")

    def equations(self):
        return [der(self.flange.s) - self.v, self.m * der(self.v) - self.flange.f]


class _TwoFlange(Component):
    flange_a = Port(TRANSLATIONAL)
    flange_b = Port(TRANSLATIONAL)

    def elongation(self):
        return self.flange_b.s - self.flange_a.s


class Spring(_TwoFlange):
    """Linear spring between two flanges.

    f = c·(s_b - s_a - s_rel0) [N] is the tension: flange_b.f = f, flange_a.f = -f
    (a stretched spring is pulled outwards at both ends, and pulls the nodes together).
    Stiffness c [N/m], unstretched length s_rel0 [m].
    """

    c = Parameter(1.0e3, unit="N/m", bounds=(0.0, None), description="stiffness")
    s_rel0 = Parameter(0.0, unit="m", description="unstretched length")

    def equations(self):
        force = self.c * (self.elongation() - self.s_rel0)
        return [self.flange_b.f - force, self.flange_a.f + force]


class Damper(_TwoFlange):
    """Linear viscous damper between two flanges: tension f = d·der(s_b - s_a) [N], d [N·s/m].

    flange_b.f = f, flange_a.f = -f, as for the spring.
    """

    d = Parameter(10.0, unit="N.s/m", bounds=(0.0, None), description="damping coefficient")

    def equations(self):
        force = self.d * der(self.elongation())
        return [self.flange_b.f - force, self.flange_a.f + force]


class Fixed(Component):
    """A flange held at a fixed position s0 [m] (the frame)."""

    flange = Port(TRANSLATIONAL)
    s0 = Parameter(0.0, unit="m", description="position")

    def equations(self):
        return [self.flange.s - self.s0]


class ForceSource(Component):
    """Pushes its node with the force of its input signal: flange.f = -force [N]."""

    flange = Port(TRANSLATIONAL)
    force = Port(SIGNAL, direction="input", description="force [N]")

    def equations(self):
        return [self.flange.f + self.force.u]


class SineForce(Component):
    """Pushes its node with F(t) = offset + amplitude·sin(2π·frequency·t) [N]."""

    flange = Port(TRANSLATIONAL)
    amplitude = Parameter(1.0, unit="N")
    frequency = Parameter(1.0, unit="Hz", bounds=(0.0, None))
    offset = Parameter(0.0, unit="N")

    def equations(self):
        force = self.offset + self.amplitude * sympy.sin(2 * sympy.pi * self.frequency * time)
        return [self.flange.f + force]


class PositionSource(Component):
    """Moves its node along the input signal: flange.s = position [m] (any force it takes)."""

    flange = Port(TRANSLATIONAL)
    position = Port(SIGNAL, direction="input", description="position [m]")

    def equations(self):
        return [self.flange.s - self.position.u]
