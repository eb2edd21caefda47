# A figure-eight, timed: the lemniscate of Bernoulli travelled once in 24 s.
kind: optimize
description: >
  Full 3-D model. Start at rest at the origin, the crossing point of a figure-eight (the
  lemniscate of Bernoulli, 4 m by 1.41 m), and follow a reference point going once round it at
  uniform speed in 24 s, minimising the RMS distance to that point; report the largest error.
choices:
  - "Path: the lemniscate of Bernoulli x = a sin s / (1 + cos^2 s), y = -a sin s cos s / (1 + cos^2 s), a = 2 m, crossing point at the start (0, 0), first lobe (x > 0) counter-clockwise; length 10.49 m. Bernoulli's rather than Gerono's: for the same length its tightest turn is about twice as wide (radius a / 3 = 0.67 m at the lobe tips, against 0.21 a for Gerono's)."
  - "Timing law: the reference point moves at uniform speed along the curve (0.437 m/s, once round in 24 s), starting at the crossing; the path error is the distance to that point (a figure-eight sweeps no polar angle about its crossing, so a distance to the curve without timing would be met by standing still)."
  - "Why it is feasible under |tau| <= 6 N m: at 0.437 m/s the lobe tips (radius 0.67 m) ask for a lateral acceleration of v^2 / r = 0.29 m/s^2, and reaching the speed from rest asks for less than that over a second; about 0.6 m/s^2 is available (paper, eq 37)."
  - "Objective: RMS over time of the distance to the reference point; the largest error sits at the start, where the reference sets off at full speed from rest."
  - "Start: at rest, Euler angles zero, pendulum down. Torques |tau1|, |tau2| <= 6 N m, no slew limit (a path error, unlike a peak power, has a minimiser without one)."
model:
  name: full_3d
horizon: {T: 24.0}
initial_state: {x: 0.0, y: 0.0}
path:
  type: figure8
  a: 2.0
  direction: ccw
  error: reference
  sweep: false
bounds:
  tau: [-6.0, 6.0]
objective: {path_error: 1.0, path_measure: rms}
# collocation: Radau degree 3 on N = 160 (0.15 s) with a small regulariser: the open-loop replay
# limits the mesh, since the pendulum's swing is unstable about the plan and the figure-eight turns
# both ways; coarser meshes or other weights do not replay (docs/log.md).
collocation: {scheme: radau, degree: 3, intervals: 160, regularization: 0.05}
