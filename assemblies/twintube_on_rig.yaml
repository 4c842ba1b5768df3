description: >
  The twin-tube damper (twintube.yaml) on the MTS 858 rig, coupled as the monotube in
  monotube_on_rig.yaml: rod through the top mount and the load cell to the frame, body
  on the actuator rod. displacement_command [m] is the damper stroke (extension/rebound
  positive); the actuator is commanded to -displacement_command. The load-cell force is
  tension (rebound) positive and includes the static reserve-gas force (about -24 N,
  p_res*A_r), which the force-velocity procedure subtracts.
# Assumptions: as monotube_on_rig.yaml (top_mount defaults, rigid massless load cell,
# rigid frame).
components:
  damper: {type: assembly, file: twintube.yaml}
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
  shim_stress_base: damper.base_valve.bending_stress
  actuator_position: rig.lvdt.position.u
  rebound_pressure: damper.rebound_on_rod.port.p
  compression_pressure: damper.compression_on_rod.port.p
  reserve_pressure: damper.reserve.port.p
