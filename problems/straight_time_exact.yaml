# Paper section 9, Table 3, on the exact planar model (eqs 34-35 with the phi_ddot typo fixed).
kind: optimize
description: >
  Meet the straight-line boundary conditions (39)-(40) in the least time, on the exact planar
  model (eqs 34-35), with the peak motor power capped at the paper's polynomial peak.
choices:
  - "Model: exact planar model, eqs (34)-(35) with eq (35) corrected to phi_ddot; this departs from the paper, which used the small-angle model."
  - "Boundary conditions (39)-(40) at the free final time T: X(T) = 5 m, Xdot(T) = 1.5 m/s, Xddot(T) = 0, from rest at the origin."
  - "Steady arrival at T (alpha = alpha_dot = 0, M = 0), which implies Xddot(T) = 0; M(0) = 0."
  - "What makes the problem well posed (the paper does not say): peak motor power |M (alpha_dot - phi_dot)| <= 6.604 W, the paper's own polynomial peak (Table 2), plus |M| <= 6 N m and |dM/dt| <= 10 N m/s as in straight_power."
  - "T is searched in [1, 15] s."
model:
  name: planar_exact
horizon: {free: true, T_min: 1.0, T_max: 15.0, guess: 7.0}
initial: {tau1: 0.0}
terminal: {x: 5.0, v: 1.5}
steady_arrival: true
bounds:
  tau: [-6.0, 6.0]
  tau_rate: 10.0
  power: 6.604
objective: {final_time: 1.0}
# collocation: Radau degree 3 on N = 100 intervals, as straight_power; the final time is a
# decision variable in [T_min, T_max].
collocation: {scheme: radau, degree: 3, intervals: 100}
paper: {final_time_polynomial: 7.0, final_time_ga: 5.538, reduction_pct: 20.88, table: "Table 3"}
# solver: ga -- a natural cubic spline through 10 equally spaced knots, the first and last pinned
# to 0 (M(0) = 0, and M(T) = 0 of steady arrival); each new candidate is first moved onto the
# terminal conditions by 2 Gauss-Newton steps (repair: terminal), so the GA searches along them.
# The final time is a gene in [T_min, T_max].
ga: {profile: cubic_spline, n_knots: 10, eq_tol: 0.01, repair: terminal, repair_jacobian: shared, repair_iters: 2,
     pop_size: 20, n_gen: 100, n_runs: 2}
