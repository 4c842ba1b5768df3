description: Cartesian pendulum, an index-3 DAE written as text equations
components:
  pendulum:
    type: equations
    parameters: {L: 1.0, g: 9.81, m: 1.0}
    variables: {x: 0.6, y: -0.8, vx: 0.0, vy: 0.0, T: 0.0}
    equations:
      - der(x) = vx
      - der(y) = vy
      - m*der(vx) = -T*x/L
      - m*der(vy) = -T*y/L - m*g
      - x**2 + y**2 = L**2
outputs: {x: pendulum.x, y: pendulum.y, T: pendulum.T}
