# A path given as samples in a CSV file (csv_path.csv beside this file), timed.
kind: optimize
description: >
  Full 3-D model. Start at rest at the origin and follow a reference point moving at uniform
  speed along a path read from samples in csv_path.csv (3 m straight, a quarter turn of radius
  2 m to the left, 2 m straight: 8.1 m) in 18 s, minimising the RMS distance to that point;
  report the largest error.
choices:
  - "Path: the 33 samples of csv_path.csv (columns x, y in m, about 0.25 m apart) joined by straight segments; the arc's samples are 7.5 deg apart, so the polyline's corners turn by 7.5 deg each and its chords lie within 4 mm of the 2 m arc."
  - "Timing law: the reference point moves at uniform speed along the polyline (0.45 m/s, end to end in 18 s); the path error is the distance to that point."
  - "Why it is feasible under |tau| <= 6 N m: the bend's radius is 2 m, so the lateral acceleration is v^2 / r = 0.10 m/s^2 at 0.45 m/s, against about 0.6 m/s^2 available (paper, eq 37)."
  - "Objective: RMS over time of the distance to the reference point; the largest error is at the start (from rest behind a reference already moving)."
  - "Start: at rest, Euler angles zero, pendulum down. Torques |tau1|, |tau2| <= 6 N m, no slew limit."
model:
  name: full_3d
horizon: {T: 18.0}
initial_state: {x: 0.0, y: 0.0}
path:
  type: csv
  csv: csv_path.csv
  error: reference
  sweep: false
bounds:
  tau: [-6.0, 6.0]
objective: {path_error: 1.0, path_measure: rms}
