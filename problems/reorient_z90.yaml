# Reconfiguration (issue 32): back to the start, the shell turned 90 degrees about the vertical.
kind: optimize
description: >
  Full 3-D model. Start at rest at the origin and come back to it at rest, with the shell turned
  by +90 degrees about the vertical, in 12 s, with the least effort (the integral of tau^2 dt).
  Rolling without slip turns the shell only by moving: the contact point must go round a loop.
choices:
  - "Attitude: the shell's rotation from body to world axes, at T the start's turned by +90 deg about world z; its error is the geodesic angle, either quaternion sign (three equality rows of the relative quaternion's vector part in the NLPs)."
  - "At rest at both ends: every rate zero and, at T, the pendulum straight down (pend_dx = pend_dy = 0) with the motors idle; not steady_arrival, whose pendulum rates would repeat the zero rates (redundant equality rows, on which IPOPT crawls)."
  - "Horizon fixed at 12 s (the paper has no such task): long enough for a loop of a few metres at walking pace under |tau| <= 6 N m."
  - "Objective: least effort, the integral of tau1^2 + tau2^2 over time, as Bai, Svinin and Yamamoto (2018) minimise."
model:
  name: full_3d
horizon: {T: 12.0}
initial_state: {x: 0.0, y: 0.0}
initial: {tau1: 0.0, tau2: 0.0}
terminal: {x: 0.0, y: 0.0, wx: 0.0, wy: 0.0, wz: 0.0, lam_dot: 0.0, xi_dot: 0.0, pend_dx: 0.0, pend_dy: 0.0, tau1: 0.0, tau2: 0.0}
attitude:
  terminal: {axis_angle: {axis: [0.0, 0.0, 1.0], angle_deg: 90.0}}
bounds:
  tau: [-6.0, 6.0]
objective: {effort: 1.0}
collocation: {scheme: radau, degree: 3, intervals: 100}
