description: >
  The founding paper's case 2, the preferable design (Table 8 decoded). x5 = 0.7 is
  code 2 of Table 6; Table 8 prints code #1, a misprint (code 1 decodes to 0.6).
design_space: paper_table6.yaml
codes: {x1: 4, x2: 4, x3: 4, x4: 2, x5: 2, x6: 8, x7: 5, x8: 5, x9: 5, x10: 6, x11: 2, x12: 2}
