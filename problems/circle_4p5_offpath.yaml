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
  - "Shooting over the GA's spline starts from the spline fitted to the model's reference motion (the robot at rest) and two Latin-hypercube starts within 10 % of the gene box about it, as circle_3p5's."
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
# collocation: Radau degree 3 on N = 200 intervals (0.15 s). Once the robot is on the circle the
# RMS radial error has a flat optimum (any speed along the circle is as good), so a small
# regulariser (0.05 x the mean square of tau / 6 N m, reported apart from the objective) picks
# the gentle motion, and |xi| <= 1.0 rad keeps IPOPT away from the model's singularity at
# xi = +-90 deg. Unregularised, or at N = 100 or 140, IPOPT finds motions that an open-loop
# replay cannot follow (at N = 100 the replayed RMS error is 0.56 m against the NLP's 0.32 m).
# Mesh sequencing: a warm-up stage on N = 50 (73 iterations, 3.4 s; its own motion does not
# replay, it is only a guess) starts the N = 200 solve, which then runs as a warm start: monotone
# barrier from mu = 1e-5, bounds pushed in by 1e-6 only; 131 iterations and 12.7 s in all. From
# the interpolated guess directly N = 200 takes 90 iterations to the same optimum (19 s, measured
# beside another job). Measured at MUMPS's older pivot tolerance 1e-6 (the solver now fixes
# 1e-3): 352 iterations from the interpolated guess, and a long end game on the flat optimum
# (1082 iterations at tol 1e-8), hence tol 1e-6 / acceptable 1e-4 (5 iterations), which stop
# within 2 % of the tight objective. MUMPS orders the KKT matrix by approximate minimum degree
# (mumps_pivot_order 0, both stages), as circle_4p5_power does: its factorisations take less time
# than under MUMPS' automatic choice (METIS), for the same optimum.
collocation: {scheme: radau, degree: 3, intervals: 200, regularization: 0.05, xi_guard: 1.0, tol: 1.0e-6, acceptable_tol: 1.0e-4,
              mu_strategy: monotone, ipopt: {acceptable_iter: 5, mu_init: 1.0e-5, bound_push: 1.0e-6, bound_frac: 1.0e-6,
                                             mumps_pivot_order: 0},
              warm_up: [{intervals: 50, mu_strategy: adaptive, ipopt: {acceptable_iter: 5, mumps_pivot_order: 0}}]}
paper: {figures: "Figs 16-17"}
# solver: ga -- the paper's three-piece spline per motor, genes [M0, t1, M1, t2, M2, Mf] with the
# knot times as fractions (0.5 s <= t1, t1 + 0.5 s <= t2 <= T - 0.5 s for every gene value) and the
# torque genes (knot values) in [-2, 2] N m: a 6 N m knot value spins the robot far off any 4.5 m
# circle, and at this budget the wider gene range left the GA in far loops (RMS error 2.5-12 m
# against 1.5-1.8 m over 3 seeds); the +-6 N m bound still holds on the whole torque. Once around
# within sweep_tol = 0.05 rad. The paper's budget, 20 x 100 generations, best of 2 runs (seeds 1,
# 2); SBX + polynomial mutation (pymoo defaults).
ga: {profile: three_piece, knot_encoding: fractions, min_knot_gap: 0.5, tau_bounds: [-2.0, 2.0], sweep_tol: 0.05,
     pop_size: 20, n_gen: 100, n_runs: 2}
# solver: shooting -- the GA's own family (its spline, knot gap and [-2, 2] N m knot values), by
# penalised least squares (the RMS objective is a sum of squares) from the spline fitted to the
# model's reference motion (the robot at rest) and 2 Latin-hypercube starts within 10 % of the
# gene box about it, as circle_3p5's; RK4 at 0.05 s inside the NLP (the CVODES replay decides, and
# must agree); at most 2,000 residual evaluations a start.
shooting: {dt: 0.05, max_iter: 2000, n_starts: 2, start_radius: 0.1}
