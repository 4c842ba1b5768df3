description: >
  Founding paper's take-apart monotube damper (Czop & Wszolek 2025, Appl. Sci. 15,
  12297, Table 1): bore 36 mm, rod 11 mm, 30 bar N2. Usable as a part: exposes the
  rod (top, with the 1.5 kg moving mass) and the body (tube) flanges. Axis +s up;
  stroke = rod.s - body.s, extension (rebound) positive.
# Layout. The rebound chamber (annulus A_p - A_r, above the piston) and the
# compression chamber (A_p, below the piston) are each a PAIR of moving-wall
# chambers sharing one oil node: one half on the rod flange (the piston face),
# one half on the body flange (rod guide / tube bottom), so that
#   V_reb  = V_reb0  - (A_p - A_r)*(rod.s - body.s)   (shrinks in extension)
#   V_comp = V_comp0 +  A_p       *(rod.s - body.s)   (grows in extension)
# and the wall forces act on rod and body with the right signs. Pressures act as
# absolute pressures (ambient_pressure 0); the 1 bar atmosphere on the rod end
# (9.5 N) is neglected. The net static force is the gas force p_g*A_r = 285 N
# pushing the rod out.
# The floating piston is the paper's massless, frictionless one: gas_spring with
# its flange left free, so p_comp = p_gas; its position is relative to the tube.
#
# ASSUMPTIONS (the paper prints no valve geometry; chosen once, from a quasi-static
# estimate against the paper's own case-2 model, Tables 9/10 "predicted", and not
# tuned per test; see assemblies/README.md):
# * Shims: paper case 2 (Table 8): rebound 2 x 0.25 mm, compression 4 x 0.25 mm,
#   pyramid from the 34 mm face (sealing) shim down to the 23 mm "minimal" shim
#   (Table 6 x7/x9 read as the smallest shim OD, not the clamp).
# * Both valves: clamp washer 10 mm (piston post of an 11 mm rod), seat land 33 mm,
#   port throat (and pressure-loaded area) 160 mm^2 (e.g. four 7 mm ports), Cd 0.8.
# * Membrane stiffening of the shims past t/2 of deflection: kappa 0.488, the
#   clamped circular plate's large-deflection coefficient (Timoshenko).
# * Preload: rebound 0.02 mm, compression 0.07 mm.
# * HST shim 20 mm (x11/x12), 0.40 mm thick, 0.025 mm behind the flat stack:
#   20 mm > 10 mm clamp, so the stage is active.
# * One-way bleeds in the stacks (notched face shims): rebound 1.2 mm^2 (x10),
#   compression 1.0 mm^2 (x8), Cd as the valve's.
# * Gas volume V_g0 = 1.0e-4 m^3 (not printed), polytropic n = 1.4 (fast strokes).
# * No seal/guide friction, no piston-band leakage in this first version.
components:
  rod_mass: {type: mass, parameters: {m: 1.5}}          # top mount + piston rod (Table 1)
  rebound_on_rod:
    type: moving_wall_chamber
    parameters: {volume: 6.46e-5, area: 9.04967e-4, orientation: -1.0, bulk_modulus: 1.6e9}
    start: {port.p: 3.0e6}
  rebound_on_body:
    type: moving_wall_chamber
    parameters: {volume: 6.46e-5, area: 9.04967e-4, orientation: 1.0, bulk_modulus: 1.6e9}
    start: {port.p: 3.0e6}
  compression_on_rod:
    type: moving_wall_chamber
    parameters: {volume: 2.5447e-4, area: 1.0e-3, orientation: 1.0, bulk_modulus: 1.6e9}
    start: {port.p: 3.0e6}
  compression_on_body:
    type: moving_wall_chamber
    parameters: {volume: 2.5447e-4, area: 1.0e-3, orientation: -1.0, bulk_modulus: 1.6e9}
    start: {port.p: 3.0e6}
  gas:
    type: gas_spring
    parameters: {area: 1.0e-3, gas_volume: 1.0e-4, charge_pressure: 3.0e6,
                 polytropic_exponent: 1.4, oil_volume: 0.0, bulk_modulus: 1.6e9}
    start: {port.p: 3.0e6, gas_pressure: 3.0e6}
  rebound_valve:                     # opens rebound -> compression (extension)
    type: shim_stack_valve
    parameters: {shim_thickness: 0.25e-3, shim_count: 2, sealing_diameter: 34.0e-3,
                 minimal_shim_diameter: 23.0e-3, clamp_diameter: 10.0e-3,
                 seat_diameter: 33.0e-3, preload_deflection: 0.02e-3,
                 hst_diameter: 20.0e-3, hst_gap: 0.025e-3, hst_thickness: 0.40e-3,
                 port_area: 1.6e-4, discharge_coefficient: 0.8, membrane_coefficient: 0.488,
                 bleed_area: 1.2e-6}
  compression_valve:                 # opens compression -> rebound (compression)
    type: shim_stack_valve
    parameters: {shim_thickness: 0.25e-3, shim_count: 4, sealing_diameter: 34.0e-3,
                 minimal_shim_diameter: 23.0e-3, clamp_diameter: 10.0e-3,
                 seat_diameter: 33.0e-3, preload_deflection: 0.07e-3,
                 hst_diameter: 20.0e-3, hst_gap: 0.025e-3, hst_thickness: 0.40e-3,
                 port_area: 1.6e-4, discharge_coefficient: 0.8, membrane_coefficient: 0.488,
                 bleed_area: 1.0e-6}
  stroke_meter:                      # stroke = rod.s - body.s, takes no force
    type: equations
    ports: {rod: translational, body: translational}
    variables: {stroke: 0.0}
    equations:
      - stroke = rod.s - body.s
      - rod.f = 0
      - body.f = 0
connections:
  - [rod_mass.flange, rebound_on_rod.flange, compression_on_rod.flange, stroke_meter.rod]
  - [rebound_on_body.flange, compression_on_body.flange, stroke_meter.body]
  - [rebound_on_rod.port, rebound_on_body.port, rebound_valve.a, compression_valve.b]
  - [compression_on_rod.port, compression_on_body.port, gas.port, rebound_valve.b,
     compression_valve.a]
ports:
  rod: rod_mass.flange
  body: rebound_on_body.flange
outputs:
  stroke: stroke_meter.stroke
  rebound_pressure: rebound_on_rod.port.p
  compression_pressure: compression_on_rod.port.p
  gas_pressure: gas.gas_pressure
  shim_stress_rebound: rebound_valve.bending_stress
  shim_stress_compression: compression_valve.bending_stress
