description: >
  MTS 858-like servo-hydraulic tester (founding paper Table 2): double-acting,
  double-rod actuator with its body on the frame, a four-way servo valve fed from
  21 MPa supply / 0.1 MPa return, and a PID following displacement_command [m]
  (actuator rod position along +s, measured by the LVDT). Exposes the actuator rod.
# Assumptions (see components/rig.py, components/control.py): Table 2 leak rate
# read as a coefficient 1e-11 m^3/(s Pa); PID error in mm (error_scale 1000), command
# normalised to valve full scale; servo valve 63 L/min at 7 MPa, 150 Hz, zeta 0.8
# (values not printed in the paper).
components:
  frame: {type: fixed}
  actuator:
    type: double_acting_actuator
    parameters: {area_a: 3.73e-4, area_b: 3.73e-4, volume_a: 9.32e-5, volume_b: 9.32e-5,
                 bulk_modulus: 1.5e9, leakage: 1.0e-11, piston_mass: 10.0, friction: 10.0}
    start: {port_a.p: 1.05e7, port_b.p: 1.05e7}
  servo: {type: servo_valve}
  supply_level: {type: constant, parameters: {value: 2.1e7}}
  return_level: {type: constant, parameters: {value: 1.0e5}}
  supply: {type: pressure_source}
  return: {type: pressure_source}
  pid:
    type: pid
    parameters: {proportional: 0.052, integral: 0.1, derivative: 0.0, feed_forward: 0.0,
                 error_scale: 1000.0}
  lvdt: {type: position_sensor}
connections:
  - [actuator.body, frame.flange]
  - [supply_level.output, supply.pressure]
  - [return_level.output, return.pressure]
  - [supply.port, servo.supply]
  - [return.port, servo.tank]
  - [servo.port_a, actuator.port_a]
  - [servo.port_b, actuator.port_b]
  - [actuator.rod, lvdt.flange]
  - [lvdt.position, pid.measurement]
  - [pid.command, servo.command]
inputs:
  displacement_command: {to: pid.reference, default: 0.0, unit: m}
ports:
  rod: actuator.rod
outputs:
  position: lvdt.position.u
  pressure_a: actuator.port_a.p
  pressure_b: actuator.port_b.p
