description: Two masses joined rigidly at one node, pushed by a sine force
components:
  m1: {type: mass, parameters: {m: 1.0}}
  m2: {type: mass, parameters: {m: 3.0}}
  push: {type: sine_force, parameters: {amplitude: 4.0, frequency: 1.0}}
connections:
  - [m1.flange, m2.flange, push.flange]
outputs: {position: m1.flange.s, velocity: m1.v, force_on_m2: m2.flange.f}
