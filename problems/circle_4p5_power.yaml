# Paper section 11, Table 4: least peak power on the circle of radius 4.5 m.
kind: optimize
description: >
  Full 3-D model, the circle of Example 2 (radius 4.5 m, centre (2, -2), start at rest at the
  origin). Once the robot has joined the circle every point stays within 0.05 m of it; minimise
  the peak of |tau1 lam_dot| + |tau2 xi_dot| (paper eq 40, second use), and report each motor's
  peak against Table 4.
choices:
  - "Circle, start, horizon (30 s) and once-around sweep as in circle_4p5_offpath."
  - "Joined by t = 10 s: the 0.05 m radial tolerance is enforced for t >= 10 s (the paper does not say when its tolerance starts; 10 s leaves the robot time to come from 1.67 m inside the circle)."
  - "Objective: peak over t of |tau1 lam_dot| + |tau2 xi_dot| (paper eq 40, second use)."
  - "Torques |tau1|, |tau2| <= 6 N m, slew limit |dtau/dt| <= 10 N m/s on each motor (without it a peak-power objective has no minimiser, see straight_power)."
model:
  name: full_3d
horizon: {T: 30.0}
initial_state: {x: 0.0, y: 0.0}
initial: {tau1: 0.0, tau2: 0.0}
path:
  type: circle
  center: [2.0, -2.0]
  radius: 4.5
  direction: ccw
  laps: 1
  error: radial
  tolerance: 0.05
  join_time: 10.0
  sweep: true
bounds:
  tau: [-6.0, 6.0]
  tau_rate: 10.0
objective: {peak_power: 1.0, peak_power_mode: sum}
# collocation: Radau degree 3 on N = 200 intervals (0.15 s), the torques as states (slew limit)
# and their rates the controls; the peak constraints also hold at 2 check points per interval
# between the collocation points; |xi| <= 1.0 rad keeps IPOPT off the model's singularity at
# xi = +-90 deg; the regulariser of circle_4p5_offpath (0.05 x the mean square of the scaled
# torque rates). Mesh sequencing as in circle_4p5_offpath: a warm-up stage on N = 50, then a
# warm-started monotone-barrier solve. Why N = 200 and the check points (measured, README): the
# pitch pendulum oscillates at 0.92 Hz and Radau IIA (L-stable) damps it on coarse intervals,
# 27 % over 30 s at N = 100 (omega h = 1.7), 1 % at N = 200; the NLP then plans a motion
# steadier than the real one, and at N = 100 the CVODES replay peaks 10 % above the NLP. At
# N = 200 the replay is 1.3 % above, 0.4 % with the check points (the rest was the power
# bulging between collocation points). MUMPS orders the KKT matrix by approximate minimum degree
# (mumps_pivot_order 0, both stages) rather than by its automatic choice (METIS on this matrix):
# measured with the compiled NLP, its factorisations take 15-23 % less time on these banded
# systems, for the same optimum (benchmarks/results/ipopt_breakdown.json, at b7837ef and 5bbb693). On circle_3p5 (N = 100)
# the same ordering took 86 iterations instead of 48, so it is this file's choice, not a default.
collocation: {scheme: radau, degree: 3, intervals: 200, check_points: 2, xi_guard: 1.0, regularization: 0.05, mu_strategy: monotone,
              ipopt: {mu_init: 1.0e-5, bound_push: 1.0e-6, bound_frac: 1.0e-6, mumps_pivot_order: 0},
              warm_up: [{intervals: 50, check_points: 0, mu_strategy: adaptive, ipopt: {mumps_pivot_order: 0}}]}
paper: {peak_power1_before: 5.3260, peak_power1_after: 5.2535, peak_power2_before: 1.4507, peak_power2_after: 1.3502, table: "Table 4"}
# solver: ga -- the paper's section 11 in two stages, each run: stage 1 (GA) minimises the path
# error under all constraints, stage 2 (NSGA-II, seeded with stage 1's final population) minimises
# (peak_power1, peak_power2) with the 0.05 m tolerance after join_time as a constraint; the
# chosen point is the least peak_power_sum among the feasible Pareto points. Three-piece spline
# per motor with M0 pinned to 0 (initial tau = 0), the other torque genes in [-2, 2] N m as in
# circle_4p5_offpath; once around within sweep_tol = 0.05 rad; 20 x 100 per stage, best of 2 runs.
ga: {profile: three_piece, two_stage: true, stage2_objectives: [peak_power1, peak_power2], tau_bounds: [-2.0, 2.0],
     sweep_tol: 0.05, pop_size: 20, n_gen: 100, n_runs: 2}
