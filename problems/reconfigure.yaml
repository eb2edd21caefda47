# Complete reconfiguration (issue 32): to (3, 2) m and a given shell attitude, rest to rest.
kind: optimize
description: >
  Full 3-D model. From rest at the origin to rest at (3, 2) m in 15 s, the shell ending turned by
  120 degrees about the axis (1, 1, 1) (its body axes cycled: x to y, y to z, z to x), with the
  least effort (the integral of tau^2 dt).
choices:
  - "Attitude: 120 deg about (1, 1, 1) / sqrt(3), a rotation no straight roll gives (its axis is not horizontal), so the path must bend; error the geodesic angle, either quaternion sign."
  - "At rest at both ends (every rate zero; at T the pendulum down, the motors idle)."
  - "Horizon fixed at 15 s (the paper has no such task); |tau| <= 6 N m; least effort, as Bai, Svinin and Yamamoto (2018)."
model:
  name: full_3d
horizon: {T: 15.0}
initial_state: {x: 0.0, y: 0.0}
initial: {tau1: 0.0, tau2: 0.0}
terminal: {x: 3.0, y: 2.0, wx: 0.0, wy: 0.0, wz: 0.0, lam_dot: 0.0, xi_dot: 0.0}
steady_arrival: true
attitude:
  terminal: {axis_angle: {axis: [1.0, 1.0, 1.0], angle_deg: 120.0}}
bounds:
  tau: [-6.0, 6.0]
objective: {effort: 1.0}
collocation: {scheme: radau, degree: 3, intervals: 100}
