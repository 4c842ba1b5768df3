description: >
  The founding paper's study (Czop & Wszolek 2025): the monotube damper on the MTS 858
  rig, the twelve variables of Table 6, the three objectives in per cent, the paper's
  case 2 as the reference of eps_PSD and eps_S. NSGA-II over integer codes; the budget
  counts unique designs simulated (about 1.8 s each on one core).
assembly: ../monotube_on_rig.yaml
design_space: ../../catalogs/paper_table6.yaml
objectives: [eps_DF, eps_PSD, eps_S]
objective_settings: {band: paper_fv_band.yaml}
procedures:
  fv: {}
  nvh: {duration: 26}
  stress: {}
reference: ../../catalogs/paper_case2.yaml
algorithm: {name: nsga2, population: 40}
budget: 200
seed: 1
# The paper's ranking: D = (sum w_j |F_j - F0_j|^p)^(1/p), F0 the front's ideal point.
decision: {exponent: 3, weights: {eps_DF: 1000, eps_PSD: 1, eps_S: 1}, reference: ideal}
