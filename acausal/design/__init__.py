"""Design spaces and catalogues: from integer codes to parameter values.

``load_design(design)`` decodes a design (a mapping ``{design_space: ..., codes: {...}}``
or the path of a design file) into ``{parameter path: SI value}``;
:class:`DesignSpace` is the parsed space (``variables``, ``decode``, ``size``);
:func:`acausal.run_procedure` runs a procedure at a design. What a design's
results score, and the target bands, are :mod:`acausal.objectives`'.
"""

from __future__ import annotations

from acausal.design.space import DesignSpace, DesignVariable, load_design

__all__ = ["DesignSpace", "DesignVariable", "load_design"]
