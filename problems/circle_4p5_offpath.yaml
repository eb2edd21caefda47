# Paper section 10, Example 2 (Figs 16-17): join a circle of radius 4.5 m from off the path.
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
  - "Start: at rest, Euler angles zero, pendulum down. Torques |tau1|, |tau2| <= 6 N m."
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
  tau: [-6.0, 6.0]
objective: {path_error: 1.0, path_measure: rms}
# collocation: Radau degree 3 on N = 200 (0.15 s): coarser meshes plan motions the open-loop replay
# cannot follow. The regulariser picks the gentle motion on the flat optimum; |xi| <= 1.0 rad keeps
# IPOPT off the singularity. Mesh sequencing (N = 50, then a warm-started monotone barrier), loose
# tolerances for the flat end game, and MUMPS ordered by approximate minimum degree (docs/log.md).
collocation: {scheme: radau, degree: 3, intervals: 200, regularization: 0.05, xi_guard: 1.0, tol: 1.0e-6, acceptable_tol: 1.0e-4,
              mu_strategy: monotone, ipopt: {acceptable_iter: 5, mu_init: 1.0e-5, bound_push: 1.0e-6, bound_frac: 1.0e-6,
                                             mumps_pivot_order: 0},
              warm_up: [{intervals: 50, mu_strategy: adaptive, ipopt: {acceptable_iter: 5, mumps_pivot_order: 0}}]}
paper: {figures: "Figs 16-17"}
# solver: ga -- the paper's three-piece spline, knot times as fractions, torque genes in [-2, 2] N m:
# a 6 N m knot value spins the robot far off any 4.5 m circle (the +-6 N m bound still holds on the
# whole torque). The paper's budget, 20 x 100, best of 2 runs.
ga: {profile: three_piece, knot_encoding: fractions, min_knot_gap: 0.5, tau_bounds: [-2.0, 2.0], sweep_tol: 0.05,
     pop_size: 20, n_gen: 100, n_runs: 2}
# solver: shooting -- the GA's own family by penalised least squares, starts as circle_3p5's; RK4 at
# 0.05 s inside the NLP, the CVODES replay decides.
shooting: {dt: 0.05, max_iter: 2000, n_starts: 2, start_radius: 0.1}
