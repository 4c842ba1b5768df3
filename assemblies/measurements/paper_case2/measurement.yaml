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
