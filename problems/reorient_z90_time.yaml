# Reconfiguration in the least time (issue 32): reorient_z90 under caps, the horizon free.
extends: reorient_z90.yaml
description: >
  Full 3-D model. As reorient_z90 (back to the start at rest, the shell turned by +90 degrees
  about the vertical), in the least time, under caps on the torque, its rate and the motor power.
choices:
  - "Least-time variant of reorient_z90: its choices hold, except what follows."
  - "Objective: the final time alone, searched in [2, 12] s from 12 s."
  - "Caps, as the paper's Table 3 sets them for the straight line (the least time has no minimiser without a cap on what the motors deliver): |tau| <= 6 N m, |dtau/dt| <= 10 N m/s and |P_i| <= 10 W on each motor."
horizon: {free: true, T_min: 2.0, T_max: 12.0, guess: 12.0}
bounds:
  tau: [-6.0, 6.0]
  tau_rate: 10.0
  power: 10.0
objective: {effort: 0.0, final_time: 1.0}
