description: >
  The twin-tube damper as assemblies/twintube.yaml builds it (its parameters),
  with the standard top mount: the reference of the twin-tube study.
design_space: twintube_space.yaml
codes: {rebound_shim: 3, rebound_shim_count: 2, compression_shim: 3, compression_shim_count: 3,
        base_shim: 3, base_shim_count: 3, rebound_bleed: 4, compression_bleed: 3, top_mount: 3}
