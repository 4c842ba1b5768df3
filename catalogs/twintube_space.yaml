description: >
  Design space of the twin-tube damper on the MTS 858 rig, chosen from the parts
  catalogues: the piston's rebound and compression shims, the base valve's shims,
  both piston bleed discs and the top mount. The same optimiser, objectives and
  store as the paper's monotube study; nothing here is monotube-specific.
assembly: ../assemblies/twintube_on_rig.yaml
variables:
  rebound_shim:
    description: rebound stack shim (thickness and material)
    slots: {damper.rebound_valve.shim_thickness: thickness,
            damper.rebound_valve.youngs_modulus: youngs_modulus,
            damper.rebound_valve.poisson: poisson}
    values: &piston_shims
      - {catalogue: shims.yaml#0.15mm-51CrV4}
      - {catalogue: shims.yaml#0.20mm-51CrV4}
      - {catalogue: shims.yaml#0.25mm-51CrV4}
      - {catalogue: shims.yaml#0.30mm-51CrV4}
      - {catalogue: shims.yaml#0.20mm-1.4310}
      - {catalogue: shims.yaml#0.25mm-1.4310}
      - {catalogue: shims.yaml#0.30mm-1.4310}
  rebound_shim_count: {slot: damper.rebound_valve.shim_count, unit: '-',
                       values: [1, 2, 3, 4, 5, 6], description: rebound stack shims}
  compression_shim:
    description: piston compression stack shim (thickness and material)
    slots: {damper.compression_valve.shim_thickness: thickness,
            damper.compression_valve.youngs_modulus: youngs_modulus,
            damper.compression_valve.poisson: poisson}
    values: *piston_shims
  compression_shim_count: {slot: damper.compression_valve.shim_count, unit: '-',
                           values: [1, 2, 3, 4, 5, 6], description: piston compression shims}
  base_shim:
    description: base valve shim (thickness and material)
    slots: {damper.base_valve.shim_thickness: thickness,
            damper.base_valve.youngs_modulus: youngs_modulus,
            damper.base_valve.poisson: poisson}
    values:
      - {catalogue: shims.yaml#0.25mm-51CrV4}
      - {catalogue: shims.yaml#0.30mm-51CrV4}
      - {catalogue: shims.yaml#0.35mm-51CrV4}
      - {catalogue: shims.yaml#0.38mm-51CrV4}
      - {catalogue: shims.yaml#0.50mm-51CrV4}
  base_shim_count: {slot: damper.base_valve.shim_count, unit: '-',
                    values: [1, 2, 3, 4, 5], description: base valve shims}
  rebound_bleed:
    description: rebound bleed disc
    slots: {damper.rebound_valve.bleed_area: area}
    values: &bleeds
      - {catalogue: bleed_discs.yaml#B050}
      - {catalogue: bleed_discs.yaml#B070}
      - {catalogue: bleed_discs.yaml#B100}
      - {catalogue: bleed_discs.yaml#B120}
      - {catalogue: bleed_discs.yaml#B150}
      - {catalogue: bleed_discs.yaml#B210}
  compression_bleed:
    description: piston compression bleed disc
    slots: {damper.compression_valve.bleed_area: area}
    values: *bleeds
  top_mount:
    description: top-mount variant
    slots: {mount.force_multiplier: force_multiplier,
            mount.displacement_multiplier: displacement_multiplier}
    values:
      - {catalogue: top_mounts.yaml#TM-soft}
      - {catalogue: top_mounts.yaml#TM-medium}
      - {catalogue: top_mounts.yaml#TM-standard}
      - {catalogue: top_mounts.yaml#TM-firm}
      - {catalogue: top_mounts.yaml#TM-hard}
