# Paper section 5, Fig. 4: forward dynamics of the full model.
kind: simulate
description: >
  Both motor torques held at 2 N m for 20 s, starting from rest with the pendulum hanging down
  at the origin; the paper plots the ground path of the shell centre.
choices:
  - "Torques are constant from t = 0 (a step), as the paper states; no ramp."
  - "Initial attitude: Euler angles zero; lam = xi = 0 (pendulum straight down); at rest."
  - "CVODES at rtol 1e-10, atol 1e-12: the paper used MATLAB's Adams-Moulton; this is tighter."
model:
  name: full_3d
torques:
  tau1: {type: constant, value: 2.0}
  tau2: {type: constant, value: 2.0}
final_time: 20.0
initial_state: {x: 0.0, y: 0.0}
integrator: {method: cvodes, rtol: 1.0e-10, atol: 1.0e-12}
output_dt: 0.02
