"""Physical domains and their connectors.

A connector has *across* variables, equal at every port joined at a node, and
*through* variables, whose sum over the ports of a node is zero. The through
variable is what flows INTO the component at that port (Modelica's sign rule).

=============  ======================  =====================================
domain         across                  through
=============  ======================  =====================================
hydraulic      p [Pa], absolute        m_flow [kg/s], mass flow into the part
translational  s [m], position         f [N], force on the part
signal         u, causal value         (none)
=============  ======================  =====================================

Mass flow rather than volume flow is the hydraulic through variable because
mass is conserved at a node and across a restriction even where the oil's
density depends on pressure; a component that needs a volume flow computes it
from its own density law.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Quantity:
    """One variable of a connector: its name, unit and a nominal magnitude.

    The nominal magnitude sets the default absolute tolerance of a state of this
    quantity (atol = rtol * nominal), so a pressure in Pa and a position in m get
    tolerances in their own units.
    """

    name: str
    unit: str
    nominal: float
    description: str


@dataclass(frozen=True)
class Domain:
    """A connector type: across and through quantities."""

    name: str
    across: tuple[Quantity, ...]
    through: tuple[Quantity, ...]

    @property
    def quantities(self) -> tuple[Quantity, ...]:
        return self.across + self.through


HYDRAULIC = Domain(
    "hydraulic",
    across=(Quantity("p", "Pa", 1.0e6, "absolute pressure"),),
    through=(Quantity("m_flow", "kg/s", 1.0e-2, "mass flow into the component"),),
)
TRANSLATIONAL = Domain(
    "translational",
    across=(Quantity("s", "m", 1.0e-2, "position"),),
    through=(Quantity("f", "N", 1.0e2, "force on the component"),),
)
SIGNAL = Domain(
    "signal",
    across=(Quantity("u", "1", 1.0, "signal value"),),
    through=(),
)

DOMAINS: dict[str, Domain] = {d.name: d for d in (HYDRAULIC, TRANSLATIONAL, SIGNAL)}
