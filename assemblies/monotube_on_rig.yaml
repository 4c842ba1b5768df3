description: >
  The founding paper's coupled model: the monotube damper's rod held through the
  top mount and the load cell to the rig frame, its body on the MTS 858 actuator rod.
  displacement_command [m] is the damper stroke (extension/rebound positive); the
  actuator is commanded to -displacement_command (body down = extension). The
  load-cell force is tension (rebound) positive; it includes the static gas force
  (about -285 N, the gas pushes the rod out and compresses the load cell), which the
  paper's F-v tables subtract.
# Assumptions: top mount = top_mount defaults (k1 1 kN/mm, k3 1.33e10 N/m^3,
# c 300 N s/m, multipliers 1); load cell rigid and massless; frame rigid.
components:
  damper: {type: assembly, file: monotube.yaml}
  rig: {type: assembly, file: mts858.yaml}
  frame: {type: fixed}
  load_cell: {type: force_sensor}     # flange_a on the frame, flange_b on the mount
  mount: {type: top_mount}
  accelerometer: {type: acceleration_sensor}
  stroke_to_actuator: {type: gain, parameters: {gain: -1.0}}
connections:
  - [frame.flange, load_cell.flange_a]
  - [load_cell.flange_b, mount.flange_a]
  - [mount.flange_b, damper.rod, accelerometer.flange]
  - [damper.body, rig.rod]
  - [stroke_to_actuator.output, rig.displacement_command]
inputs:
  displacement_command: {to: stroke_to_actuator.input, default: 0.0, unit: m}
outputs:
  force: load_cell.force.u
  stroke: damper.stroke_meter.stroke
  rod_acceleration: accelerometer.acceleration.u
  shim_stress_rebound: damper.rebound_valve.bending_stress
  shim_stress_compression: damper.compression_valve.bending_stress
  actuator_position: rig.lvdt.position.u
  rebound_pressure: damper.rebound_on_rod.port.p
  compression_pressure: damper.compression_on_rod.port.p
# Calibration ranges for `acausal calibrate` (plausible values, not validity bounds):
# unpublished valve parameters that shape the force-velocity curve per direction.
# C_d scales each valve's opened flow; the compression preload sets that stack's knee;
# the rebound HST gap sets where the rebound stack's second stage engages. Chosen on
# paper case 2 among 4-5-parameter sets by in-sample and held-out scores: with each
# valve's membrane coefficient added (C_d and a stiffness factor, as damper-physics.md
# suggests) the in-sample means rise to 97.8/96.0 % but the alternate-points fit
# overfits compression (89.8 % against 91.5 %).
calibration:
  damper.rebound_valve.discharge_coefficient: {min: 0.5, max: 0.9}
  damper.compression_valve.discharge_coefficient: {min: 0.5, max: 0.9}
  damper.compression_valve.preload_deflection: {min: 0.0, max: 0.2e-3}
  damper.rebound_valve.hst_gap: {min: 0.01e-3, max: 0.1e-3}
