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
# collocation: Radau degree 3 on N = 100 intervals, the torques as states (slew limit) and their
# rates the controls; |xi| <= 1.0 rad keeps IPOPT off the model's singularity at xi = +-90 deg;
# the regulariser of circle_4p5_offpath (0.05 x the mean square of the scaled torque rates).
# Mesh sequencing as in circle_4p5_offpath: a warm-up stage on N = 50, then a warm-started
# monotone-barrier solve on N = 100. It converges to a peak of 0.674 W in 82 + 168 iterations;
# from the interpolated guess with the adaptive barrier it took 748 to 1,356 iterations to the
# same peak. KNOWN LIMIT: the CVODES replay peaks 5 % higher (0.709 W at t = 17.9 s) with the path
# within 1 mm: the pitch pendulum oscillates at 0.92 Hz, which intervals of 0.3 s (omega h = 1.7)
# under-resolve (L-stable Radau damps it), so the replay check flags the result. Legendre points,
# warm-started from these stages, converge in 575 iterations (117 s) with the replay 2.25 % off.
# N = 150, N = 200 and degree 5 did not converge within 10 min each.
collocation: {scheme: radau, degree: 3, intervals: 100, xi_guard: 1.0, regularization: 0.05, mu_strategy: monotone,
              ipopt: {mu_init: 1.0e-5, bound_push: 1.0e-6, bound_frac: 1.0e-6},
              warm_up: [{intervals: 50, mu_strategy: adaptive, ipopt: {}}]}
paper: {peak_power1_before: 5.3260, peak_power1_after: 5.2535, peak_power2_before: 1.4507, peak_power2_after: 1.3502, table: "Table 4"}
# solver: ga -- the paper's section 11 in two stages, each run: stage 1 (GA) minimises the path
# error under all constraints, stage 2 (NSGA-II, seeded with stage 1's final population) minimises
# (peak_power1, peak_power2) with the 0.05 m tolerance after join_time as a constraint; the
# chosen point is the least peak_power_sum among the feasible Pareto points. Three-piece spline
# per motor with M0 pinned to 0 (initial tau = 0), the other torque genes in [-2, 2] N m as in
# circle_4p5_offpath; once around within sweep_tol = 0.05 rad; 20 x 100 per stage, best of 2 runs.
ga: {profile: three_piece, two_stage: true, stage2_objectives: [peak_power1, peak_power2], tau_bounds: [-2.0, 2.0],
     sweep_tol: 0.05, pop_size: 20, n_gen: 100, n_runs: 2}
