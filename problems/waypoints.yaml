# A smooth path through waypoints, timed.
kind: optimize
description: >
  Full 3-D model. Start at rest at the origin and follow a reference point moving at uniform
  speed along a C2 cubic spline through five waypoints (9.8 m) in 20 s, minimising the RMS
  distance to that point; report the largest error.
choices:
  - "Path: CasADi's cubic B-spline interpolant of x and y against the chord length through (0, 0), (2, 1), (4, 0), (6, -1), (8, 0) m: C2, through every waypoint, an S-shaped wave of amplitude about 1 m."
  - "Timing law: the reference point moves at uniform speed along the spline (about 0.49 m/s, end to end in 20 s); the path error is the distance to that point."
  - "Why it is feasible under |tau| <= 6 N m: the spline's tightest bend has a curvature radius of about 1.3 m, so the lateral acceleration is v^2 / r = 0.19 m/s^2 at 0.49 m/s, against about 0.6 m/s^2 available (paper, eq 37)."
  - "Objective: RMS over time of the distance to the reference point; the largest error is at the start (from rest behind a reference already moving)."
  - "Start: at rest, Euler angles zero, pendulum down. Torques |tau1|, |tau2| <= 6 N m, no slew limit."
model:
  name: full_3d
horizon: {T: 20.0}
initial_state: {x: 0.0, y: 0.0}
path:
  type: spline
  points: [[0.0, 0.0], [2.0, 1.0], [4.0, 0.0], [6.0, -1.0], [8.0, 0.0]]
  error: reference
  sweep: false
bounds:
  tau: [-6.0, 6.0]
objective: {path_error: 1.0, path_measure: rms}
# collocation: Radau degree 3 on N = 100 (0.2 s) with a small regulariser that picks the gentle one
# of nearly equal motions; without it, or on N = 70, the open-loop replay disagrees (docs/log.md).
collocation: {scheme: radau, degree: 3, intervals: 100, regularization: 0.05}
