description: >
  The twin-tube damper on the MTS 858 rig, chosen from the shim, bleed-disc and
  top-mount catalogues (catalogs/twintube_space.yaml) against the paper's
  force-velocity band, with the twin-tube as built as the reference of eps_PSD
  and eps_S. The same study format, optimiser and objectives as paper.yaml.
assembly: ../twintube_on_rig.yaml
design_space: ../../catalogs/twintube_space.yaml
objectives: [eps_DF, eps_PSD, eps_S]
objective_settings: {band: paper_fv_band.yaml}
procedures:
  fv: {}
  nvh: {duration: 26}
  stress: {}
reference: ../../catalogs/twintube_reference.yaml
algorithm: {name: nsga2, population: 40}
budget: 200
seed: 1
