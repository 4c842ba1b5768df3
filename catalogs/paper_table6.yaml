description: >
  Design space of the founding paper (Czop & Wszolek 2025, Appl. Sci. 15, 12297),
  Table 6: twelve variables of the monotube damper on the MTS 858 rig. Codes are
  1-based indices into `values`; values are as printed, in the declared unit.
assembly: ../assemblies/monotube_on_rig.yaml
# x7/x9 are read as the smallest ("minimal") shim OD of a pyramid stack, not the
# clamp (see assemblies/README.md). Table 6 labels x12 "compression": a misprint,
# Table 8 and the text say rebound.
variables:
  x1: {slot: damper.compression_valve.shim_thickness, unit: mm,
       values: [0.10, 0.15, 0.20, 0.25, 0.30, 0.38, 0.50],
       description: compression shim thickness}
  x2: {slot: damper.compression_valve.shim_count, unit: '-',
       values: [1, 2, 3, 4, 5, 6, 7, 8, 9],
       description: number of compression shims}
  x3: {slot: damper.rebound_valve.shim_thickness, unit: mm,
       values: [0.10, 0.15, 0.20, 0.25, 0.30, 0.38, 0.50],
       description: rebound shim thickness}
  x4: {slot: damper.rebound_valve.shim_count, unit: '-',
       values: [1, 2, 3, 4, 5, 6, 7, 8, 9],
       description: number of rebound shims}
  x5: {slot: mount.force_multiplier, unit: '-',
       values: [0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4],
       description: top-mount force multiplying factor}
  x6: {slot: mount.displacement_multiplier, unit: '-',
       values: [0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4],
       description: top-mount displacement multiplying factor}
  x7: {slot: damper.compression_valve.minimal_shim_diameter, unit: mm,
       values: [19, 20, 21, 22, 23, 24, 25, 26, 27, 28],
       description: minimal (clamp) shim diameter compression}
  x8: {slot: damper.compression_valve.bleed_area, unit: mm2,
       values: [0.5, 0.6, 0.7, 0.9, 1.0, 1.2, 1.5, 1.8, 2.1, 2.6, 3.1, 3.7, 4.5],
       description: bleed area compression}
  x9: {slot: damper.rebound_valve.minimal_shim_diameter, unit: mm,
       values: [19, 20, 21, 22, 23, 24, 25, 26, 27, 28],
       description: minimal (clamp) shim diameter rebound}
  x10: {slot: damper.rebound_valve.bleed_area, unit: mm2,
        values: [0.5, 0.6, 0.7, 0.9, 1.0, 1.2, 1.5, 1.8, 2.1, 2.6, 3.1, 3.7, 4.5],
        description: bleed area rebound}
  x11: {slot: damper.compression_valve.hst_diameter, unit: mm,
        values: [19, 20, 21, 22, 23, 24, 25, 26, 27, 28],
        description: HST shim diameter compression}
  x12: {slot: damper.rebound_valve.hst_diameter, unit: mm,
        values: [19, 20, 21, 22, 23, 24, 25, 26, 27, 28],
        description: HST shim diameter rebound}
