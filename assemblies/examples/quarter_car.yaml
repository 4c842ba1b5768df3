description: >
  Quarter car on a road profile given as samples: a wheel (tyre stiffness) under
  the suspension stage, the road moving the tyre's base as an input signal.
components:
  road: {type: position_source}
  tyre: {type: spring, parameters: {c: 2.0e5}}
  wheel: {type: mass, parameters: {m: 35.0}}
  suspension: {type: assembly, file: suspension_stage.yaml, parameters: {body.m: 300.0}}
connections:
  - [road.flange, tyre.flange_a]
  - [tyre.flange_b, wheel.flange, suspension.base]
inputs:
  road_height: {to: road.position, default: 0.0, unit: m}
outputs:
  body_position: suspension.body.flange.s
  wheel_position: wheel.flange.s
  road: road.flange.s
