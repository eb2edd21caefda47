# Complete reconfiguration (issue 32): to (3, 2) m and a given shell attitude, rest to rest.
kind: optimize
description: >
  Full 3-D model. From rest at the origin to rest at (3, 2) m in 15 s, the shell ending pitched by
  60 degrees about its y axis and then turned by 90 degrees about the vertical (R = Rz(90) Ry(60)),
  with the least effort (the integral of tau^2 dt).
choices:
  - "Attitude: R = Rz(90 deg) Ry(60 deg), given as a rotation matrix: no straight roll gives it (its axis is not horizontal), so the path must bend; the body y axis ends horizontal (along -x), where the pendulum can hang (with body y vertical it would have to lie along motor 1's axis, xi = 90 deg, where the model is singular); error the geodesic angle, either quaternion sign."
  - "At rest at both ends: every rate zero and, at T, the pendulum straight down (pend_dx = pend_dy = 0) with the motors idle; not steady_arrival, whose pendulum rates would repeat the zero rates (redundant equality rows, on which IPOPT crawls)."
  - "Horizon fixed at 15 s (the paper has no such task); |tau| <= 6 N m; least effort, as Bai, Svinin and Yamamoto (2018)."
model:
  name: full_3d
horizon: {T: 15.0}
initial_state: {x: 0.0, y: 0.0}
initial: {tau1: 0.0, tau2: 0.0}
terminal: {x: 3.0, y: 2.0, wx: 0.0, wy: 0.0, wz: 0.0, lam_dot: 0.0, xi_dot: 0.0, pend_dx: 0.0, pend_dy: 0.0, tau1: 0.0, tau2: 0.0}
attitude:
  terminal:
    matrix: [[0.0, -1.0, 0.0], [0.5, 0.0, 0.8660254037844386], [-0.8660254037844386, 0.0, 0.5]]
bounds:
  tau: [-6.0, 6.0]
objective: {effort: 1.0}
collocation: {scheme: radau, degree: 3, intervals: 100}
