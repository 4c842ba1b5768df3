description: >
  Twin-tube damper with the monotube's pressure tube and piston (bore 36 mm, rod 11 mm):
  piston with a rebound and a compression shim stack, each with its one-way bleed; base
  valve (compression stack + intake check) between the compression chamber and the
  reserve tube (oil under 2.5 bar N2). Usable as a part: exposes the rod (top, with the
  1.5 kg moving mass) and the body (tubes) flanges. Axis +s up; stroke = rod.s - body.s,
  extension (rebound) positive.
# Layout. Rebound and compression chambers are the monotube's pairs of moving-wall
# chambers (see monotube.yaml), same areas and volumes:
#   V_reb  = V_reb0  - (A_p - A_r)*stroke,   V_comp = V_comp0 + A_p*stroke.
# The rod volume A_r*stroke goes to and from the reserve through the base valve
# (the monotube's floating piston and 30 bar gas are gone). The reserve is rigid on
# the body: its pressure acts on the sealed outer tube only, a force internal to the
# body. Pressures are absolute (ambient 0); the static force p_res*A_r is 24 N.
# Why a piston compression STACK and not a soft check: with an 11 mm rod the base
# valve only sees the rod flow A_r*v (1.5e-4 m^3/s at 1.57 m/s); to make the
# compression force alone it would need p_comp = F/A_r = 20 MPa at 2 kN. A classical
# base-valve-only layout gives 150-350 N here. So the piston compression stack makes
# most of the compression force and the base valve keeps the compression chamber
# above the piston stack's pressure drop, which keeps the rebound chamber (refilled
# through that stack) above the reserve pressure: p_reb = p_comp - dp_piston.
# Quasi-static compression force: F = dp_piston*(A_p - A_r) + dp_base*A_r.
#
# ASSUMPTIONS (chosen once from a quasi-static estimate, each stack's law solved for
# dp at its flow, then checked on the rig; not tuned per test; see assemblies/README.md):
# * Piston geometry as the monotube's (same piston, same bore): face shim 34 mm ->
#   23 mm pyramid, clamp 10 mm, seat 33 mm, port throat 160 mm^2, Cd 0.8, HST 20 mm x
#   0.40 mm at 0.025 mm from the flat stack, membrane coefficient 0.488 (large-deflection
#   stiffening, the clamped plate's value; see ShimStackValve).
# * Piston rebound stack: the monotube's (2 x 0.25 mm, preload 0.02 mm, one-way bleed
#   1.2 mm^2).
# * Piston compression stack: 3 x 0.25 mm, preload 0, one-way bleed 1.0 mm^2 (the
#   monotube's 4 x 0.25 mm less one shim and its preload: the base valve adds
#   dp_base*A_r, 100-300 N, and the stack's low-speed drop must stay below the 2.5 bar
#   reserve at the rebound-to-compression reversal, else the rebound chamber empties
#   there; with the old 90 mm^2 geometry and 4 x 0.25 mm / 0.045 mm it fell to 4 kPa at
#   1.57 m/s, with this stack on the new geometry to 1.2 bar).
# * Base compression stack: 3 x 0.35 mm, 26 -> 18 mm pyramid (the base valve sits in
#   the 36 mm tube bottom, smaller than the piston), clamp 12, seat 24, preload
#   0.02 mm (crack 0.88 MPa), HST inert (12 mm = clamp), port throat 1.0e-4 m^2,
#   Cd 0.7, membrane coefficient 0.488 (same physics as the piston stacks), no
#   bleed. Thicker than before (0.25 mm) so that dp_base(A_r*v) stays
#   above dp_piston - p_res up to 2.5 m/s (quasi-static p_reb 11.5-12.5 bar with the
#   former 90 mm^2 piston; not re-estimated, the rig runs below check it).
# * Base intake check: 50 mm^2 open (large intake ports, so the rebound-stroke intake
#   drop stays ~0.2 bar at 1.57 m/s), crack 0.1 bar, open 0.3 bar (reference §2:
#   intake 0.1-0.5 bar), leak 1e-9 m^2.
# * Reserve: 2.5e-4 m^3 total, 1.0e-4 m^3 N2 at 2.5 bar (reference §3/§5: 1-8 bar;
#   e.g. a 52 mm reserve tube over a 40 mm pressure tube, 250 mm of it), n = 1.4.
# * Oil as the monotube's (beta 1.6e9, emulsion gas/oil ratio 1e-8, 309 K).
# * Omitted: seal/guide friction, piston-band and rod-guide leakage, reserve
#   aeration/foaming by the base-valve jet, the hydrostatic head in the reserve.
components:
  rod_mass: {type: mass, parameters: {m: 1.5}}          # top mount + piston rod
  rebound_on_rod:
    type: moving_wall_chamber
    parameters: {volume: 6.46e-5, area: 9.04967e-4, orientation: -1.0, bulk_modulus: 1.6e9}
    start: {port.p: 2.5e5}
  rebound_on_body:
    type: moving_wall_chamber
    parameters: {volume: 6.46e-5, area: 9.04967e-4, orientation: 1.0, bulk_modulus: 1.6e9}
    start: {port.p: 2.5e5}
  compression_on_rod:
    type: moving_wall_chamber
    parameters: {volume: 2.5447e-4, area: 1.0e-3, orientation: 1.0, bulk_modulus: 1.6e9}
    start: {port.p: 2.5e5}
  compression_on_body:
    type: moving_wall_chamber
    parameters: {volume: 2.5447e-4, area: 1.0e-3, orientation: -1.0, bulk_modulus: 1.6e9}
    start: {port.p: 2.5e5}
  rebound_valve:                     # piston: opens rebound -> compression (extension)
    type: shim_stack_valve
    parameters: {shim_thickness: 0.25e-3, shim_count: 2, sealing_diameter: 34.0e-3,
                 minimal_shim_diameter: 23.0e-3, clamp_diameter: 10.0e-3,
                 seat_diameter: 33.0e-3, preload_deflection: 0.02e-3,
                 hst_diameter: 20.0e-3, hst_gap: 0.025e-3, hst_thickness: 0.40e-3,
                 port_area: 1.6e-4, discharge_coefficient: 0.8, membrane_coefficient: 0.488,
                 bleed_area: 1.2e-6}
  compression_valve:                 # piston: opens compression -> rebound (compression)
    type: shim_stack_valve
    parameters: {shim_thickness: 0.25e-3, shim_count: 3, sealing_diameter: 34.0e-3,
                 minimal_shim_diameter: 23.0e-3, clamp_diameter: 10.0e-3,
                 seat_diameter: 33.0e-3, preload_deflection: 0.0,
                 hst_diameter: 20.0e-3, hst_gap: 0.025e-3, hst_thickness: 0.40e-3,
                 port_area: 1.6e-4, discharge_coefficient: 0.8, membrane_coefficient: 0.488,
                 bleed_area: 1.0e-6}
  base_valve:                        # base: opens compression -> reserve (compression)
    type: shim_stack_valve
    parameters: {shim_thickness: 0.35e-3, shim_count: 3, sealing_diameter: 26.0e-3,
                 minimal_shim_diameter: 18.0e-3, clamp_diameter: 12.0e-3,
                 seat_diameter: 24.0e-3, preload_deflection: 0.02e-3,
                 hst_diameter: 12.0e-3, hst_gap: 0.1e-3, hst_thickness: 0.2e-3,
                 port_area: 1.0e-4, leak_area: 1.0e-9, bleed_area: 0.0,
                 discharge_coefficient: 0.7, membrane_coefficient: 0.488}
  base_intake:                       # base: opens reserve -> compression (rebound)
    type: check_valve
    parameters: {open_area: 5.0e-5, leak_area: 1.0e-9, crack_pressure: 1.0e4,
                 open_pressure: 3.0e4, discharge_coefficient: 0.7}
  reserve:
    type: reserve_chamber
    parameters: {volume: 2.5e-4, charge_pressure: 2.5e5, charge_gas_volume: 1.0e-4,
                 polytropic_exponent: 1.4, bulk_modulus: 1.6e9}
    start: {port.p: 2.5e5}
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
  - [compression_on_rod.port, compression_on_body.port, rebound_valve.b, compression_valve.a,
     base_valve.a, base_intake.b]
  - [base_valve.b, base_intake.a, reserve.port]
ports:
  rod: rod_mass.flange
  body: rebound_on_body.flange
outputs:
  stroke: stroke_meter.stroke
  rebound_pressure: rebound_on_rod.port.p
  compression_pressure: compression_on_rod.port.p
  reserve_pressure: reserve.port.p
  shim_stress_rebound: rebound_valve.bending_stress
  shim_stress_compression: compression_valve.bending_stress
  shim_stress_base: base_valve.bending_stress
