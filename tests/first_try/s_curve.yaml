# The issue's second new task (#26), written from the docs alone: no solver section. It stalled
# on the first try before the default regulariser of a radial error to a sampled curve (docs/log.md).
kind: optimize
description: >
  Full 3-D model. From rest at the origin, follow an S-curve through five waypoints and arrive at
  the last one within 16 s, minimising the RMS distance to the curve.
choices:
  - "Horizon: free up to 16 s, T_min its default (a tenth), the guess from the distance."
model: {name: full_3d}
horizon: {free: true, T_max: 16.0}
path:
  type: spline
  points: [[0.0, 0.0], [2.0, 1.0], [4.0, 0.0], [6.0, -1.0], [8.0, 0.0]]
  error: radial
terminal: {x: 8.0, y: 0.0}
objective: {path_error: 1.0, path_measure: rms}
