description: >
  The paper's study on the sub-space x1-x4 (compression and rebound shim thickness
  and count, 7*9*7*9 = 3,969 designs), the other eight variables at the paper's
  case 2: small enough to enumerate, so the search can be measured against the
  true front (bench/search_quality.py). 595 designs is 15 % of the sub-space.
assembly: ../monotube_on_rig.yaml
design_space: ../../catalogs/paper_table6.yaml
free: [x1, x2, x3, x4]
objectives: [eps_DF, eps_PSD, eps_S]
objective_settings: {band: paper_fv_band.yaml}
procedures:
  fv: {}
  nvh: {duration: 26}
  stress: {}
reference: ../../catalogs/paper_case2.yaml
algorithm: {name: nsga2, population: 40}
budget: 595
seed: 1
