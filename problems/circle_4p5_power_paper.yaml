# Paper section 11, Table 4: least peak power on the circle of radius 4.5 m. Paper-faithful variant: the paper's torque bounds [0, 6] N m, knot-time genes in [0, 30] s and GA settings.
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
  - "Slew limit |dtau/dt| <= 10 N m/s on each motor (without it a peak-power objective has no minimiser, see straight_power)."
  - "Paper-faithful variant of circle_4p5_power: everything above as there, except what follows."
  - "Torque bounds 0 <= tau1, tau2 <= 6 N m (paper eqs 43-44), on the knot values (the GA genes) and, as a constraint, on the torque over the whole RK4 grid; the paper bounds only the knot values, and the spline's quartic middle piece can overshoot between knots."
  - "GA genes as in the paper: [M0, t1, M1, t2, M2, Mf] per motor with t1, t2 in [0, 30] s (eq 44). The spline needs 0 < t1 < t2 < T, so the knot times are repaired on decoding: sorted, then kept 0.5 s apart and 0.5 s from 0 and T."
  - "GA budget as in the paper: population 20, 100 generations, best of 2 runs; SBX crossover and polynomial mutation (pymoo's defaults: the paper names no operators)."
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
  tau: [0.0, 6.0]
  tau_rate: 10.0
objective: {peak_power: 1.0, peak_power_mode: sum}
# collocation (with --solver collocation): as circle_4p5_power.
collocation: {scheme: radau, degree: 3, intervals: 200, check_points: 2, xi_guard: 1.0, regularization: 0.05, mu_strategy: monotone,
              ipopt: {mu_init: 1.0e-5, bound_push: 1.0e-6, bound_frac: 1.0e-6},
              warm_up: [{intervals: 50, check_points: 0, mu_strategy: adaptive, ipopt: {}}]}
paper: {peak_power1_before: 5.3260, peak_power1_after: 5.2535, peak_power2_before: 1.4507, peak_power2_after: 1.3502, table: "Table 4"}
solver: ga
# solver: ga -- two stages as in circle_4p5_power, with the paper's genes and bounds.
ga: {profile: three_piece, two_stage: true, stage2_objectives: [peak_power1, peak_power2], knot_encoding: sorted,
     knot_time_bounds: [0.0, 30.0], min_knot_gap: 0.5, pop_size: 20, n_gen: 100, n_runs: 2}
