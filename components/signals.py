"""Causal signal blocks."""

from __future__ import annotations

from acausal.model.component import Component, Parameter, Port
from acausal.model.domains import SIGNAL


class Gain(Component):
    """output = gain·input."""

    input = Port(SIGNAL, direction="input")
    output = Port(SIGNAL, direction="output")
    gain = Parameter(1.0)

    def equations(self):
        return [self.output.u - self.gain * self.input.u]


class Constant(Component):
    """output = value."""

    output = Port(SIGNAL, direction="output")
    value = Parameter(0.0)

    def equations(self):
        return [self.output.u - self.value]
