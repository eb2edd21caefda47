# Paper section 10, Example 2 (Figs 16-17): join a circle of radius 4.5 m from off the path. Paper-faithful variant: the paper's torque bounds [0, 6] N m, knot-time genes in [0, 30] s and GA settings.
kind: optimize
description: >
  Full 3-D model. The robot starts at rest at the origin, which lies 1.67 m inside a circle of
  radius 4.5 m centred at (2, -2); it must join the circle and go once around it in 30 s.
  Report the time taken to come within 0.05 m of the circle and the largest radial error after.
choices:
  - "Horizon: 30 s (the paper does not say; it is the horizon of its other circle example)."
  - "Once around: the polar angle swept about the centre (2, -2) must be 2 pi, counter-clockwise, summed from small atan2 increments so it never jumps."
  - "Path error: radial distance to the circle, | |p - c| - r |, with no timing law: the paper's Example 2 only asks the robot to come onto the circle."
  - "Objective: RMS over time of the radial error, which rewards joining quickly and staying on."
  - "Joined: the first time after which the radial error stays within 0.05 m (the tolerance of the paper's section 11)."
  - "Start: at rest, Euler angles zero, pendulum down."
  - "Paper-faithful variant of circle_4p5_offpath: everything above as there, except what follows."
  - "Torque bounds 0 <= tau1, tau2 <= 6 N m (paper eqs 43-44), on the knot values (the GA genes) and, as a constraint, on the torque over the whole RK4 grid; the paper bounds only the knot values, and the spline's quartic middle piece can overshoot between knots."
  - "GA genes as in the paper: [M0, t1, M1, t2, M2, Mf] per motor with t1, t2 in [0, 30] s (eq 44). The spline needs 0 < t1 < t2 < T, so the knot times are repaired on decoding: sorted, then kept 0.5 s apart and 0.5 s from 0 and T."
  - "GA budget as in the paper: population 20, 100 generations, best of 2 runs; SBX crossover and polynomial mutation (pymoo's defaults: the paper names no operators)."
model:
  name: full_3d
horizon: {T: 30.0}
initial_state: {x: 0.0, y: 0.0}
path:
  type: circle
  center: [2.0, -2.0]
  radius: 4.5
  direction: ccw
  laps: 1
  error: radial
  sweep: true
bounds:
  tau: [0.0, 6.0]
objective: {path_error: 1.0, path_measure: rms}
# collocation (with --solver collocation): as circle_4p5_offpath.
collocation: {scheme: radau, degree: 3, intervals: 200, regularization: 0.05, xi_guard: 1.0, tol: 1.0e-6, acceptable_tol: 1.0e-4,
              mu_strategy: monotone, ipopt: {acceptable_iter: 5, mu_init: 1.0e-5, bound_push: 1.0e-6, bound_frac: 1.0e-6},
              warm_up: [{intervals: 50, mu_strategy: adaptive, ipopt: {acceptable_iter: 5}}]}
paper: {figures: "Figs 16-17"}
solver: ga
# solver: ga -- the paper's genes and bounds: torque knots in [0, 6] N m, t1, t2 in [0, 30] s (repaired).
ga: {profile: three_piece, knot_encoding: sorted, knot_time_bounds: [0.0, 30.0], min_knot_gap: 0.5,
     pop_size: 20, n_gen: 100, n_runs: 2}
