# The octant maneuver (issue 32): three quarter-circumference rolls turn the shell by pi/2 about z.
kind: optimize
description: >
  Full 3-D model. From rest at the origin, roll a quarter circumference (pi Rs / 2) forward (+x),
  one sideways (+y) and one back (-x), each rest to rest: the contact point closes an octant of
  the shell (area pi Rs^2 / 2), which turns the shell by exactly -pi/2 about the vertical, at
  (0, pi Rs / 2). The target below is that geometry's; tests/test_physics.py checks the model
  reaches it to 1e-6 rad along the three legs, and any solver may be asked for it here.
choices:
  - "Target: at (0, pi Rs / 2) = (0, 0.785398163397448) m for Rs = 0.5 m, the shell turned by -90 deg about world z (the octant's holonomy, A / Rs^2 = pi / 2, clockwise seen from above for a counter-clockwise loop of the contact point on the plane)."
  - "At rest at both ends: every rate zero and, at T, the pendulum straight down (pend_dx = pend_dy = 0) with the motors idle (not steady_arrival: its pendulum rates would repeat the zero rates); 9 s, least effort (the integral of tau1^2 + tau2^2)."
model:
  name: full_3d
horizon: {T: 9.0}
initial_state: {x: 0.0, y: 0.0}
initial: {tau1: 0.0, tau2: 0.0}
terminal: {x: 0.0, y: 0.785398163397448, wx: 0.0, wy: 0.0, wz: 0.0, lam_dot: 0.0, xi_dot: 0.0, pend_dx: 0.0, pend_dy: 0.0, tau1: 0.0, tau2: 0.0}
attitude:
  terminal: {axis_angle: {axis: [0.0, 0.0, 1.0], angle_deg: -90.0}}
bounds:
  tau: [-6.0, 6.0]
objective: {effort: 1.0}
collocation: {scheme: radau, degree: 3, intervals: 100}
