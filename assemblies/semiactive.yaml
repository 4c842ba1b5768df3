description: >
  Semi-active (CDC-type) monotube damper: the monotube's tube, chambers and 30 bar
  floating-piston gas spring (monotube.yaml), with a current-controlled proportional
  valve in the piston as the main restriction, passive blow-off shim stacks in
  parallel with it in each direction, and a 1 mm² two-way bleed. Usable as a part:
  exposes the rod (top, with the 1.5 kg moving mass) and the body flanges, and the
  signal input current [A] (solenoid current). Axis +s up; stroke = rod.s - body.s,
  extension (rebound) positive.
# Layout: the chambers and gas spring are the monotube's (see monotube.yaml):
#   V_reb = V_reb0 - (A_p - A_r)*stroke,  V_comp = V_comp0 + A_p*stroke,  p_comp = p_gas.
# The proportional valve joins the rebound and compression oil nodes (two-way, odd
# law); the piston flow (A_p - A_r)*v passes it in both strokes, so the gas-compensated
# force is about dp*(A_p - A_r) in both directions and rises with the set pressure
# p_set = p_min + k_i*i (a pressure-controlled valve: nearly flat in velocity above
# a few cm/s).
# Why blow-off stacks: a pressure-relief valve alone has no shim stack, so the
# procedures' stress outputs would have nothing to report. A CDC piston carries
# passive stacks that limit the pressure at high speed and high current (and hold
# the damper when the valve saturates). Here they sit on the monotube's piston
# geometry and crack at 1.88 MPa, above the highest set pressure (1.64 MPa at 1.8 A),
# so over the rated current the proportional valve stays the main restriction and the
# stacks lift only at high speed (at the default 1.0 A above 2 m/s) or high
# current; shim_stress_rebound / shim_stress_compression are their real stresses
# (preload stress while shut, rising once they lift), not placeholders.
# Why a separate bleed (kept): the low-speed passive path must be current-independent
# and act alike in both strokes of this symmetric, two-way damper; it is a fixed
# two-way orifice beside the valve, so the blow-offs stay pure blow-offs (no notch,
# bleed_area 0) whose stress comes only from their preload and lift. (One-way notches
# of 1.0 mm^2 in both blow-off face shims would be equivalent.)
#
# ASSUMPTIONS (not from a data sheet; chosen once, see assemblies/README.md):
# * Proportional valve: p_min 0.2 MPa at 0 A, k_i 0.8 MPa/A (0.44 MPa at 0.3 A,
#   1.0 MPa at 1.0 A, 1.64 MPa at 1.8 A: 400-1500 N of pressure force on the 9.05 cm^2
#   annulus, the monotube's range), main stage 60 mm^2 full open at 1 MPa excess
#   (passes the 1.4e-3 m^3/s of 1.57 m/s at ~0.6 MPa excess), its own bleed 0.1 mm^2,
#   Cd 0.7, solenoid lag 7 ms, main-stage lag 1 ms, knee width 0.1 bar. The lagged
#   setting starts at 0 A: a run's first ~35 ms follow the lag up to the input current
#   (inside the procedures' faded-in first cycle).
# * Blow-off stacks (both directions alike) on the monotube's piston: face shim 34 mm
#   -> 23 mm pyramid, clamp 10 mm, seat 33 mm, port 160 mm^2, Cd 0.8, membrane
#   coefficient 0.488; 6 x 0.30 mm, preload 0.24 mm (crack 1.88 MPa, preload stress
#   283 MPa). The former 0.17 mm cracks at only 1.17 MPa on the 160 mm^2 port, below
#   the 1.64 MPa set pressure at 1.8 A, so the stacks cut the current's authority
#   (1.8 A minus 1.0 A at 0.26 m/s: 399 N, the test asks > 400 N); 0.24 mm restores the
#   crack above the highest set pressure. HST inert (10 mm = clamp; gap 0.025 mm and
#   0.40 mm as the monotube's, unused): the monotube's HST sits 0.025 mm behind the
#   flat stack, less than this preload, so it would bear on the stack while shut, and
#   a blow-off needs no degressive stage. No one-way bleed of their own (bleed_area 0).
# * Bleed: separate two-way orifice 1.0 mm^2, Cd 0.7; gas and oil as the monotube's.
# * Omitted: uniflow check valves and the external valve's third tube, friction,
#   piston-band leakage, solenoid force saturation and valve hysteresis.
components:
  rod_mass: {type: mass, parameters: {m: 1.5}}          # top mount + piston rod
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
  proportional_valve:                # piston, two-way: a rebound side, b compression side
    type: proportional_valve
    parameters: {time_constant: 7.0e-3, main_stage_time_constant: 1.0e-3,
                 minimum_set_pressure: 2.0e5, set_pressure_gain: 0.8e6,
                 maximum_area: 6.0e-5, opening_span: 1.0e6, bleed_area: 1.0e-7,
                 discharge_coefficient: 0.7, opening_width: 1.0e4,
                 transition_pressure: 1.0e3}
  rebound_valve:                     # blow-off, opens rebound -> compression
    type: shim_stack_valve
    parameters: {shim_thickness: 0.30e-3, shim_count: 6, sealing_diameter: 34.0e-3,
                 minimal_shim_diameter: 23.0e-3, clamp_diameter: 10.0e-3,
                 seat_diameter: 33.0e-3, preload_deflection: 0.24e-3,
                 hst_diameter: 10.0e-3, hst_gap: 0.025e-3, hst_thickness: 0.40e-3,
                 port_area: 1.6e-4, leak_area: 1.0e-9, bleed_area: 0.0,
                 discharge_coefficient: 0.8, membrane_coefficient: 0.488}
  compression_valve:                 # blow-off, opens compression -> rebound
    type: shim_stack_valve
    parameters: {shim_thickness: 0.30e-3, shim_count: 6, sealing_diameter: 34.0e-3,
                 minimal_shim_diameter: 23.0e-3, clamp_diameter: 10.0e-3,
                 seat_diameter: 33.0e-3, preload_deflection: 0.24e-3,
                 hst_diameter: 10.0e-3, hst_gap: 0.025e-3, hst_thickness: 0.40e-3,
                 port_area: 1.6e-4, leak_area: 1.0e-9, bleed_area: 0.0,
                 discharge_coefficient: 0.8, membrane_coefficient: 0.488}
  bleed: {type: orifice, parameters: {area: 1.0e-6, discharge_coefficient: 0.7}}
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
  - [rebound_on_rod.port, rebound_on_body.port, proportional_valve.a, rebound_valve.a,
     compression_valve.b, bleed.a]
  - [compression_on_rod.port, compression_on_body.port, gas.port, proportional_valve.b,
     rebound_valve.b, compression_valve.a, bleed.b]
inputs:
  current: {to: proportional_valve.current, default: 1.0, unit: A}
ports:
  rod: rod_mass.flange
  body: rebound_on_body.flange
outputs:
  stroke: stroke_meter.stroke
  rebound_pressure: rebound_on_rod.port.p
  compression_pressure: compression_on_rod.port.p
  gas_pressure: gas.gas_pressure
  set_pressure: proportional_valve.set_pressure
  shim_stress_rebound: rebound_valve.bending_stress
  shim_stress_compression: compression_valve.bending_stress
