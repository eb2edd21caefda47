# Paper section 10, Example 1 (Figs 13-15): once around a circle of radius 3.5 m in 30 s. Paper-faithful variant: the paper's torque bounds [0, 6] N m, knot-time genes in [0, 30] s and GA settings.
kind: optimize
description: >
  Full 3-D model. Start at rest at the origin and go once around a circle of radius 3.5 m in
  30 s, minimising the path error; report the largest error in metres and in % of the radius
  (the paper reports 3.14 %, at the start of the path).
choices:
  - "Circle: centre (0, 3.5) m, radius 3.5 m, so it passes through the start (the paper's printed centre '(-2, 2.5)' is garbled) and is tangent there to the x axis; travelled counter-clockwise, i.e. the robot sets off along +x."
  - "Timing law: a reference point moves uniformly once around in 30 s, starting at the origin; the path error is the distance to that point. This is what makes the largest error sit at the start of the path, as the paper reports: the robot starts from rest while the reference starts at 0.733 m/s."
  - "Objective: RMS over time of the distance to the reference point."
  - "Start: at rest, Euler angles zero, pendulum down."
  - "No slew limit: path error, unlike peak power, has a minimiser without one."
  - "Paper-faithful variant of circle_3p5: everything above as there, except what follows."
  - "Torque bounds 0 <= tau1, tau2 <= 6 N m (paper eqs 43-44), on the knot values (the GA genes) and, as a constraint, on the torque over the whole RK4 grid; the paper bounds only the knot values, and the spline's quartic middle piece can overshoot between knots."
  - "GA genes as in the paper: [M0, t1, M1, t2, M2, Mf] per motor with t1, t2 in [0, 30] s (eq 44). The spline needs 0 < t1 < t2 < T, so the knot times are repaired on decoding: sorted, then kept 0.5 s apart and 0.5 s from 0 and T."
  - "GA budget as in the paper: population 20, 100 generations, best of 2 runs; SBX crossover and polynomial mutation (pymoo's defaults: the paper names no operators)."
model:
  name: full_3d
horizon: {T: 30.0}
initial_state: {x: 0.0, y: 0.0}
path:
  type: circle
  center: [0.0, 3.5]
  radius: 3.5
  direction: ccw
  laps: 1
  error: reference
  sweep: false
bounds:
  tau: [0.0, 6.0]
objective: {path_error: 1.0, path_measure: rms}
# collocation (with --solver collocation): as circle_3p5, Radau degree 3 on N = 100 intervals,
# fine enough for the open-loop CVODES replay to agree over 30 s.
collocation: {scheme: radau, degree: 3, intervals: 100}
paper: {max_path_error_pct: 3.14, figures: "Figs 13-15"}
solver: ga
# solver: ga -- the paper's genes and bounds: torque knots in [0, 6] N m, t1, t2 in [0, 30] s (repaired).
ga: {profile: three_piece, knot_encoding: sorted, knot_time_bounds: [0.0, 30.0], min_knot_gap: 0.5,
     pop_size: 20, n_gen: 100, n_runs: 2}
