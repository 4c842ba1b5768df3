description: A mass on a spring and damper, usable as a part; its base port is exposed
components:
  body: {type: mass, parameters: {m: 250.0}}
  spring: {type: spring, parameters: {c: 2.0e4}}
  damper: {type: damper, parameters: {d: 1.5e3}}
connections:
  - [spring.flange_b, damper.flange_b, body.flange]
  - [spring.flange_a, damper.flange_a]
ports:
  base: spring.flange_a
outputs: {body_position: body.flange.s}
