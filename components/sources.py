"""Signal sources defined by parameters (no sampled data).

Sampled signals (a drive file, band-limited noise for the NVH procedure) are
passed as assembly ``inputs:`` with ``simulate(inputs={name: (times, values)})``;
the framework interpolates them with splines, so no table or noise block is
provided here.
"""

from __future__ import annotations

import sympy

from acausal.model.component import Component, Parameter, Port
from acausal.model.domains import SIGNAL
from acausal.model.symbols import time


class SineSource(Component):
    """Sine signal: output.u = offset + amplitude·sin(2π·frequency·t + phase).

    Units are those of the signal it feeds (m for a displacement command);
    frequency [Hz], phase [rad], t [s] the simulation time.
    """

    output = Port(SIGNAL, direction="output")
    amplitude = Parameter(1.0, unit="[u]", description="amplitude")
    frequency = Parameter(1.0, unit="Hz", bounds=(0.0, None), description="frequency")
    phase = Parameter(0.0, unit="rad", description="phase at t = 0")
    offset = Parameter(0.0, unit="[u]", description="mean value")

    def equations(self):
        angle = 2 * sympy.pi * self.frequency * time + self.phase
        return [self.output.u - self.offset - self.amplitude * sympy.sin(angle)]
