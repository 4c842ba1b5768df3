"""Ideal sensors: physical ports in, signal out.

Sign convention (Modelica's, as in :mod:`components.mechanical`): a flange's
``f`` is the force ON the component at that flange; ``m_flow`` is the mass flow
INTO the component. Every sensor is ideal (no dynamics, no noise, no mass); the
rig's load-cell and LVDT limits (Table 2: 10 kN, 0.08 % FS; 100 mm stroke) are
not modelled here.
"""

from __future__ import annotations

from acausal.model.component import Component, Port
from acausal.model.domains import HYDRAULIC, SIGNAL, TRANSLATIONAL
from acausal.model.symbols import der


class ForceSensor(Component):
    """Load cell: two flanges joined rigidly, output = force transmitted [N].

    Equations: flange_a.s = flange_b.s, flange_a.f + flange_b.f = 0 (massless),
    force.u = flange_a.f.

    Sign: force.u = flange_a.f, the force ON the sensor at flange_a, i.e. the force
    the a-side node pushes with along +s and the sensor passes on to the b-side
    (flange_b.f = -force.u: the sensor pushes the b-side node with +force.u).
    A force source (flange.f = -F) at flange_a's node and a free mass at flange_b
    read force.u = F. Positive = a pushes b along +s.
    """

    flange_a = Port(TRANSLATIONAL)
    flange_b = Port(TRANSLATIONAL)
    force = Port(SIGNAL, direction="output", description="transmitted force [N]")

    def equations(self):
        return [
            self.flange_a.s - self.flange_b.s,
            self.flange_a.f + self.flange_b.f,
            self.force.u - self.flange_a.f,
        ]


class PositionSensor(Component):
    """LVDT: output = flange.s [m]; takes no force (flange.f = 0)."""

    flange = Port(TRANSLATIONAL)
    position = Port(SIGNAL, direction="output", description="position [m]")

    def equations(self):
        return [self.flange.f, self.position.u - self.flange.s]


class VelocitySensor(Component):
    """Velocity transducer: output = der(flange.s) [m/s]; takes no force.

    On a node with a mass, der(s) is a state's derivative and adds no index. On a
    node whose position an input fixes, index reduction differentiates the input
    (the sampled-input spline supplies the derivative).
    """

    flange = Port(TRANSLATIONAL)
    velocity = Port(SIGNAL, direction="output", description="velocity [m/s]")

    def equations(self):
        return [self.flange.f, self.velocity.u - der(self.flange.s)]


class AccelerationSensor(Component):
    """Accelerometer: output = der(der(flange.s)) [m/s²]; takes no force (flange.f = 0).

    Index note: on a node with dynamics (a mass) the acceleration is an algebraic
    function of the states (F/m) and der(der(s)) is found by the usual index
    reduction. On a node whose position an input fixes (a position source) it is the
    input's second derivative, which the C² input spline supplies (piecewise linear).
    """

    flange = Port(TRANSLATIONAL)
    acceleration = Port(SIGNAL, direction="output", description="acceleration [m/s^2]")

    def equations(self):
        return [self.flange.f, self.acceleration.u - der(der(self.flange.s))]


class PressureSensor(Component):
    """Pressure transducer: output = port.p [Pa, absolute]; draws no flow (port.m_flow = 0)."""

    port = Port(HYDRAULIC)
    pressure = Port(SIGNAL, direction="output", description="absolute pressure [Pa]")

    def equations(self):
        return [self.port.m_flow, self.pressure.u - self.port.p]
