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
# collocation: N = 200 with 2 check points per interval: Radau IIA damps the pendulum's 0.92 Hz
# swing on coarser intervals, and the power bulges between collocation points (docs/log.md). The
# torques are states (slew limit), their rates the controls; |xi| <= 1.0 rad, the regulariser,
# mesh sequencing and MUMPS' ordering as in circle_4p5_offpath.
collocation: {scheme: radau, degree: 3, intervals: 200, check_points: 2, xi_guard: 1.0, regularization: 0.05, mu_strategy: monotone,
              ipopt: {mu_init: 1.0e-5, bound_push: 1.0e-6, bound_frac: 1.0e-6, mumps_pivot_order: 0},
              warm_up: [{intervals: 50, check_points: 0, mu_strategy: adaptive, ipopt: {mumps_pivot_order: 0}}]}
paper: {peak_power1_before: 5.3260, peak_power1_after: 5.2535, peak_power2_before: 1.4507, peak_power2_after: 1.3502, table: "Table 4"}
# solver: ga -- the paper's section 11: stage 1 CMA-ES on the path error from the reference fit
# (feasibility first), then NSGA-II from its population on (peak_power1, peak_power2); the least
# peak_power_sum feasible Pareto point is kept. Torque genes in the problem's bounds, each profile
# kept within them between knots; 4,000 rollouts in all: 20 x 100 per stage, one run (docs/log.md).
ga: {profile: three_piece, two_stage: true, stage2_objectives: [peak_power1, peak_power2], algorithm: cmaes,
     sampling: reference, sigma: 0.1, keep_in_bounds: true, sweep_tol: 0.05, pop_size: 20, n_gen: 100,
     stage2_n_gen: 100, n_runs: 1}
