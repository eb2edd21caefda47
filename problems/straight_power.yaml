# Paper section 8, Table 2: least peak motor power on the straight line.
kind: optimize
description: >
  Roll from rest at the origin to X = 5 m at t = 7 s, arriving at a steady 1.5 m/s, with the
  least peak motor power |M (alpha_dot - phi_dot)| (paper eq 41), on the small-angle model (eqs 37-38).
choices:
  - "Model: small-angle planar model, eqs (37)-(38), as the paper's section 8 uses."
  - "Boundary conditions (39)-(40): X(0) = 0, Xdot(0) = 0, Xddot(0) = 0 and X(7) = 5 m, Xdot(7) = 1.5 m/s, Xddot(7) = 0."
  - "Start: at rest, pendulum down (alpha = alpha_dot = 0) and M(0) = 0, which makes Xddot(0) = 0."
  - "Steady arrival: alpha = alpha_dot = 0 and M = 0 at T, so the robot keeps 1.5 m/s after T; this implies Xddot(T) = 0, which is therefore not imposed twice (a duplicate equality would make the constraint Jacobian rank deficient)."
  - "Torque bound |M| <= 6 N m (paper eq 43's magnitude)."
  - "Torque slew limit |dM/dt| <= 10 N m/s: without it the least peak power has no minimiser (it keeps falling as the mesh is refined, the torque chattering against the pendulum's swing)."
model:
  name: planar_small_angle
horizon: {T: 7.0}
initial: {tau1: 0.0}
terminal: {x: 5.0, v: 1.5}
steady_arrival: true
bounds:
  tau: [-6.0, 6.0]
  tau_rate: 10.0
objective: {peak_power: 1.0}
# collocation: Radau degree 3 on N = 100 intervals: with the slew limit the peak power settles
# with N, and N = 100 is within 0.2 % of the limit (docs/log.md).
collocation: {scheme: radau, degree: 3, intervals: 100}
paper: {peak_power_polynomial: 6.604, peak_power_ga: 6.11, reduction_pct: 7.7, table: "Table 2"}
# solver: ga -- a natural cubic spline through 10 equally spaced knots, the first and last pinned
# to 0 (M(0) = 0, and M(T) = 0 of steady arrival); each new candidate is first moved onto the
# terminal conditions by 2 Gauss-Newton steps (repair: terminal), so the GA searches along them.
ga: {profile: cubic_spline, n_knots: 10, eq_tol: 0.01, repair: terminal, repair_jacobian: shared, repair_iters: 2,
     pop_size: 20, n_gen: 100, n_runs: 2}
