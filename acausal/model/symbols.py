"""The symbolic vocabulary shared by components, text equations and the compiler.

``time`` is the independent variable. ``der(x)`` marks the time derivative of an
expression; it stays unevaluated until the compiler's flatten pass replaces the
derivative of each variable by a symbol of its own and expands ``der`` of
compound expressions by the chain rule.
"""

from __future__ import annotations

import sympy

time = sympy.Symbol("time", real=True)


class der(sympy.Function):  # noqa: N801 - reads as the Modelica operator
    """Time derivative, unevaluated: ``der(x)``, ``der(x**2 + y)``."""

    nargs = 1
