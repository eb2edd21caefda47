# Paper section 10, Example 1 (Figs 13-15): once around a circle of radius 3.5 m in 30 s.
kind: optimize
description: >
  Full 3-D model. Start at rest at the origin, on a circle of radius 3.5 m, and go once around
  it in 30 s, minimising the radial distance to the circle; report the largest radial error in
  metres and in % of the radius, as the paper does (3.14 %, at the start of the path).
choices:
  - "Circle: centre (0, 3.5) m, radius 3.5 m, so it passes through the start (the paper's printed centre '(-2, 2.5)' is garbled) and is tangent there to the x axis; travelled counter-clockwise, i.e. the robot sets off along +x."
  - "Path error: the radial distance to the circle, | |p - c| - r |, not the distance to a timed reference point: from rest the robot must trail such a point by a floor the acceleration limit sets, above the paper's 3.14 % (circle_3p5_timed keeps the timed task)."
  - "Once around in 30 s: the polar angle swept about the centre must be 2 pi, counter-clockwise, summed from small atan2 increments so it never jumps; the speed along the circle is free."
  - "Objective: RMS over time of the radial error."
  - "Start: at rest, Euler angles zero, pendulum down."
  - "Torques |tau1|, |tau2| <= 6 N m (the paper's magnitude; its GA used [0, 6], see circle_3p5_paper)."
  - "No slew limit: path error, unlike peak power, has a minimiser without one."
  - "RK4 step of the GA's and the shooting's rollouts: 0.05 s (one rollout for both searches of the spline; the CVODES replay of each result decides)."
  - "GA: one CMA-ES run (4,000 rollouts) from the spline fitted to the reference motion, with the sweep constraint as a penalty of 0.01 m per unit of normalised violation: feasibility first, every searcher stays far off the circle. The weight is narrow and in the objective's units, so it is this file's, not a default (docs/log.md)."
  - "Shooting over the GA's spline starts from the spline fitted to the model's reference motion (the robot at rest) and two Latin-hypercube starts within 10 % of the gene box about it: starts drawn over the whole +-6 N m box diverge or end infeasible."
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
  error: radial
  sweep: true
bounds:
  tau: [-6.0, 6.0]
objective: {path_error: 1.0, path_measure: rms}
# collocation: Radau degree 3 on N = 100 intervals (0.3 s) of the implicit Kane dynamics, from the
# reference point's motion along the circle. LOQO's barrier update (mu_oracle: loqo): the RMS radial
# error is zero on a whole family of motions, and the default oracle idles there (docs/log.md).
collocation: {scheme: radau, degree: 3, intervals: 100, ipopt: {mu_oracle: loqo}}
paper: {max_path_error_pct: 3.14, figures: "Figs 13-15"}
# solver: ga -- the paper's three-piece spline per motor, knot times as gap-respecting fractions;
# the paper's budget of 4,000 rollouts as one CMA-ES run of 20 x 200 from the spline fitted to the
# reference motion, the sweep constraint as a penalty (see choices). RK4 at the shooting section's
# 0.05 s, so GA and shooting search the same family through the same rollout. A polish stops at
# 1e-6 relative gain: it refines a start (docs/log.md).
ga: {profile: three_piece, knot_encoding: fractions, min_knot_gap: 0.5, sweep_tol: 0.05, dt: 0.05,
     algorithm: cmaes, sampling: reference, sigma: 0.05, constraint_handling: penalty, penalty_weight: 0.01,
     pop_size: 20, n_gen: 200, n_runs: 1, polish_options: {tol: 1.0e-6}}
# solver: shooting -- the GA's own family by penalised least squares (the RMS objective is a sum
# of squares), from the reference-motion fit and 2 Latin-hypercube starts within 10 % of the gene
# box about it (whole-box starts diverge); RK4 at 0.05 s, the CVODES replay decides.
shooting: {dt: 0.05, max_iter: 2000, n_starts: 2, start_radius: 0.1}
