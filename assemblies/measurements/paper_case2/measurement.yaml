# The founding paper's case 2 measured on the real take-apart unit (Czop & Wszolek
# 2025, Appl. Sci. 15, 12297): design of Table 8 (x5 = 0.7 is code 2 of Table 6;
# Table 8 prints #1), peak forces of Tables 9 and 10 (X = 25 mm sine strokes,
# gas-compensated). Case 42 of Table 9 repeats case 2's rebound set-up on the same
# unit, so its rebound row is held out as a validation test.
assembly: monotube_on_rig.yaml            # the installed assemblies/ (or this repository's)
design:
  design_space: paper_table6.yaml          # the installed catalogs/
  codes: {x1: 4, x2: 4, x3: 4, x4: 2, x5: 2, x6: 8, x7: 5, x8: 5, x9: 5, x10: 6, x11: 2, x12: 2}
repeatability: {force_percent: 2.0}    # the paper's force transducer, 2 %
conditions: {oil_temperature_K: 309}
tests:
  - {file: fv_points.csv, procedure: fv_points}
  - {file: case_42_rebound.csv, procedure: fv_points, use: validation}
# Manufacturing tolerances of the unit, ± per cent (the diagnosis's nuisance set,
# 2 sigma = the tolerance): shim thickness 5 %, orifices (bleed notches, ports) 3 %,
# preload 5 %. The compression preload is in the assembly's calibration set instead.
tolerances:
  damper.rebound_valve.shim_thickness: 5
  damper.compression_valve.shim_thickness: 5
  damper.rebound_valve.bleed_area: 3
  damper.compression_valve.bleed_area: 3
  damper.rebound_valve.port_area: 3
  damper.compression_valve.port_area: 3
  damper.rebound_valve.preload_deflection: 5
gains: {force_percent: 2, displacement_percent: 3}
effects: {friction: {between: [damper.rod, damper.body]}}
