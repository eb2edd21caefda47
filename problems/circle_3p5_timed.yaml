# Paper section 10, Example 1 (Figs 13-15), timed: the distance to a reference point moving
# uniformly once around in 30 s. Not the paper's measure (circle_3p5 is): kept because it shows
# the floor that the acceleration limit puts under any timed error.
kind: optimize
description: >
  Full 3-D model. Start at rest at the origin and follow a reference point that goes once
  around a circle of radius 3.5 m in 30 s, minimising the distance to it; report the largest
  distance in metres and in % of the radius.
choices:
  - "Circle: centre (0, 3.5) m, radius 3.5 m, so it passes through the start (the paper's printed centre '(-2, 2.5)' is garbled) and is tangent there to the x axis; travelled counter-clockwise, i.e. the robot sets off along +x."
  - "Timing law: a reference point moves uniformly once around in 30 s, starting at the origin; the path error is the distance to that point. The robot starts from rest while the reference starts at 0.733 m/s, so the largest error sits at the start and has a floor near the lag v^2 / (2 a) that the acceleration limit a allows (sphere_opt.core.metrics.timed_lag_floor, printed in the results row): the paper's 3.14 % cannot be a timed distance."
  - "Objective: RMS over time of the distance to the reference point."
  - "Start: at rest, Euler angles zero, pendulum down."
  - "Torques |tau1|, |tau2| <= 6 N m (the paper's magnitude)."
  - "No slew limit: path error, unlike peak power, has a minimiser without one."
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
  tau: [-6.0, 6.0]
objective: {path_error: 1.0, path_measure: rms}
# collocation: Radau degree 3 on N = 100 intervals (0.3 s): a coarser mesh does not survive the
# open-loop replay (docs/log.md). xi_guard keeps the pendulum off the model's singular xi = +-90 deg.
collocation: {scheme: radau, degree: 3, intervals: 100}
paper: {figures: "Figs 13-15"}
# solver: ga -- the paper's three-piece spline per motor, knot times as gap-respecting fractions;
# the paper's budget, 20 x 100, best of 2 runs; SBX + polynomial mutation (pymoo defaults).
ga: {profile: three_piece, knot_encoding: fractions, min_knot_gap: 0.5, pop_size: 20, n_gen: 100, n_runs: 2}
