description: >
  Valve shims (precision spring-steel discs) by thickness and material, as a
  shim supplier's stock list reads. The thicknesses are the paper's Table 6 set
  plus 0.35 mm; the outer diameter is the monotube's face shim.
# Material constants are nominal data-sheet figures, not measured on these parts:
# 51CrV4 (1.8159) hardened and tempered, and 1.4310 (X10CrNi18-8) spring temper.
# The Woehler (Basquin) constants are the stress procedure's assumed defaults for
# 51CrV4 and typical values for 1.4310: replace them with the supplier's curves.
units:
  thickness: mm
  outer_diameter: mm
  youngs_modulus: GPa
  poisson: '-'
  fatigue_strength_coefficient: MPa
  fatigue_strength_exponent: '-'
  ultimate_strength: MPa
entries:
  0.10mm-51CrV4: &crv {thickness: 0.10, outer_diameter: 34, material: 51CrV4, youngs_modulus: 206,
                       poisson: 0.30, fatigue_strength_coefficient: 2000,
                       fatigue_strength_exponent: -0.10, ultimate_strength: 1800}
  0.15mm-51CrV4: {<<: *crv, thickness: 0.15}
  0.20mm-51CrV4: {<<: *crv, thickness: 0.20}
  0.25mm-51CrV4: {<<: *crv, thickness: 0.25}
  0.30mm-51CrV4: {<<: *crv, thickness: 0.30}
  0.35mm-51CrV4: {<<: *crv, thickness: 0.35}
  0.38mm-51CrV4: {<<: *crv, thickness: 0.38}
  0.50mm-51CrV4: {<<: *crv, thickness: 0.50}
  0.20mm-1.4310: &stainless {thickness: 0.20, outer_diameter: 34, material: '1.4310',
                             youngs_modulus: 190, poisson: 0.30,
                             fatigue_strength_coefficient: 1700,
                             fatigue_strength_exponent: -0.09, ultimate_strength: 1500}
  0.25mm-1.4310: {<<: *stainless, thickness: 0.25}
  0.30mm-1.4310: {<<: *stainless, thickness: 0.30}
