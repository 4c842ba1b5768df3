"""Design spaces and target bands: from integer codes to parameter values, and back to targets.

``load_design(design)`` decodes a design (a mapping ``{design_space: ..., codes: {...}}``
or the path of a design file) into ``{parameter path: SI value}``;
:class:`DesignSpace` is the parsed space (``variables``, ``decode``, ``size``);
``load_force_velocity_band(path)`` reads a force–velocity target band.
"""

from __future__ import annotations

from acausal.design.band import BandPoint, ForceVelocityBand, load_force_velocity_band
from acausal.design.space import DesignSpace, DesignVariable, load_design

__all__ = [
    "BandPoint",
    "DesignSpace",
    "DesignVariable",
    "ForceVelocityBand",
    "load_design",
    "load_force_velocity_band",
]
