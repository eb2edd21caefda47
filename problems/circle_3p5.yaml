# Paper section 10, Example 1 (Figs 13-15): once around a circle of radius 3.5 m in 30 s.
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
  - "Torques |tau1|, |tau2| <= 6 N m (the paper's magnitude; its GA used [0, 6], see circle_3p5_paper)."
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
paper: {max_path_error_pct: 3.14, figures: "Figs 13-15"}
