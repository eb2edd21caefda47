# Paper section 10, Example 2 (Figs 16-17): join a circle of radius 4.5 m from off the path.
kind: optimize
description: >
  Full 3-D model. The robot starts at rest at the origin, which lies 1.67 m inside a circle of
  radius 4.5 m centred at (2, -2); it must join the circle and go once around it in 30 s.
  Report the time taken to come within 0.05 m of the circle and the largest radial error after.
choices:
  - "Horizon: 30 s (the paper does not say; it is the horizon of its other circle example)."
  - "Once around: the polar angle swept about the centre (2, -2) must be 2 pi, counter-clockwise, summed from small atan2 increments so it never jumps."
  - "Path error: radial distance to the circle, | |p - c| - r |, with no timing law: the paper's Example 2 only asks the robot to come onto the circle."
  - "Objective: RMS over time of the radial error, which rewards joining quickly and staying on."
  - "Joined: the first time after which the radial error stays within 0.05 m (the tolerance of the paper's section 11)."
  - "Start: at rest, Euler angles zero, pendulum down. Torques |tau1|, |tau2| <= 6 N m."
model:
  name: full_3d
horizon: {T: 30.0}
initial_state: {x: 0.0, y: 0.0}
path:
  type: circle
  center: [2.0, -2.0]
  radius: 4.5
  direction: ccw
  laps: 1
  error: radial
  sweep: true
bounds:
  tau: [-6.0, 6.0]
objective: {path_error: 1.0, path_measure: rms}
paper: {figures: "Figs 16-17"}
