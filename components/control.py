"""Controllers for the servo-hydraulic test rig.

Signals are causal values; what they mean physically (m, mm, normalised valve
command) is stated per block. SI units inside unless a parameter says otherwise.
"""

from __future__ import annotations

import sympy

from acausal.model.component import Component, Parameter, Port, Variable
from acausal.model.domains import SIGNAL
from acausal.model.symbols import der


class PID(Component):
    """PID position controller with feed-forward and a smooth output saturation (FlexTest-style).

    Equations (e is the scaled error, ``error_scale``·(reference - measurement))::

        e            = error_scale·(reference.u - measurement.u)
        der(integrator) = e                                   (integrator state)
        T_f·der(lag) = e - lag                                (derivative filter state)
        u_raw        = P·e + I·integrator + D·(e - lag)/T_f + FF·error_scale·reference.u
        command.u    = mid + half·tanh((u_raw - mid)/half),   mid = (u_max + u_min)/2,
                                                              half = (u_max - u_min)/2

    The derivative term is D·s/(T_f·s + 1) applied to e: a first-order filtered
    derivative, exact as T_f → 0. The saturation is C^∞ (tanh), has slope 1 at
    ``mid`` and never leaves (u_min, u_max); note it already compresses inside the
    range (tanh(0.5) = 0.46), so keep the command well inside the limits in
    closed-loop tuning. There is no anti-windup: the integrator keeps integrating
    while the output saturates.

    Units and assumptions:

    * ``reference`` and ``measurement`` in the same unit (m for a displacement loop).
      ``error_scale`` converts them to the unit the gains are quoted in: 1000 for
      "error in mm" (assumption; the paper does not print the gains' units).
    * Gains: P [command/error unit], I [command/(error unit·s)], D [command·s/error unit].
      Paper Table 2 (MTS 858 model): P = 0.052, I = 0.1, D = 0, FF = 0, taken here as
      error in mm and command normalised to ±1 of valve full scale (assumption).
    * The feed-forward acts on the reference VALUE (``FF·error_scale·reference``),
      not its rate; the paper's FF is 0, so it does not matter for the anchor case.
    * The integrator and filter states start at 0 (override with ``start:``).

    Sources: Czop & Wszołek 2025 (Appl. Sci. 15, 12297) Table 2; Jelali & Kroll,
    *Hydraulic Servo-systems* (Springer 2003).
    """

    reference = Port(SIGNAL, direction="input", description="set point (same unit as measurement)")
    measurement = Port(SIGNAL, direction="input", description="measured value")
    command = Port(SIGNAL, direction="output", description="saturated command (e.g. valve, ±1)")

    proportional = Parameter(0.052, unit="1/[e]", description="proportional gain P")
    integral = Parameter(0.1, unit="1/([e].s)", description="integral gain I")
    derivative = Parameter(0.0, unit="s/[e]", description="derivative gain D")
    feed_forward = Parameter(0.0, unit="1/[e]", description="feed-forward gain on the reference")
    derivative_time_constant = Parameter(
        1.0e-3, unit="s", bounds=(1.0e-9, None), description="derivative filter time constant T_f"
    )
    error_scale = Parameter(
        1000.0,
        unit="[e]/[r]",
        bounds=(0.0, None),
        description="error unit per signal unit (1000: m to mm)",
    )
    output_min = Parameter(-1.0, unit="1", description="lower output limit (smooth)")
    output_max = Parameter(1.0, unit="1", description="upper output limit (smooth)")

    integrator = Variable(start=0.0, unit="[e].s", nominal=1.0, description="integral of the error")
    lag = Variable(start=0.0, unit="[e]", nominal=1.0, description="derivative filter state")
    error = Variable(start=0.0, unit="[e]", nominal=1.0, description="scaled error")
    raw_command = Variable(
        start=0.0, unit="1", nominal=1.0, description="command before saturation"
    )

    def equations(self):
        mid = (self.output_max + self.output_min) / 2
        half = (self.output_max - self.output_min) / 2
        derivative_term = self.derivative * (self.error - self.lag) / self.derivative_time_constant
        return [
            self.error - self.error_scale * (self.reference.u - self.measurement.u),
            der(self.integrator) - self.error,
            self.derivative_time_constant * der(self.lag) - (self.error - self.lag),
            self.raw_command
            - (
                self.proportional * self.error
                + self.integral * self.integrator
                + derivative_term
                + self.feed_forward * self.error_scale * self.reference.u
            ),
            self.command.u - mid - half * sympy.tanh((self.raw_command - mid) / half),
        ]
