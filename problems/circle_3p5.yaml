# Paper section 10, Example 1 (Figs 13-15): once around a circle of radius 3.5 m in 30 s.
kind: optimize
description: >
  Full 3-D model. Start at rest at the origin, on a circle of radius 3.5 m, and go once around
  it in 30 s, minimising the radial distance to the circle; report the largest radial error in
  metres and in % of the radius, as the paper does (3.14 %, at the start of the path).
choices:
  - "Circle: centre (0, 3.5) m, radius 3.5 m, so it passes through the start (the paper's printed centre '(-2, 2.5)' is garbled) and is tangent there to the x axis; travelled counter-clockwise, i.e. the robot sets off along +x."
  - "Path error: the radial distance to the circle, | |p - c| - r |, the distance to the path. Not a timed reference point: from rest the robot must trail a point that leaves at 0.733 m/s, by at least about 9 % of the radius (the floor the acceleration limit sets; collocation's best is 12.6 %), so the paper's 3.14 % cannot be a timed distance (circle_3p5_timed keeps the timed task)."
  - "Once around in 30 s: the polar angle swept about the centre must be 2 pi, counter-clockwise, summed from small atan2 increments so it never jumps; the speed along the circle is free."
  - "Objective: RMS over time of the radial error; the table reports the largest radial error in % of the radius (the paper's measure)."
  - "Start: at rest, Euler angles zero, pendulum down."
  - "Torques |tau1|, |tau2| <= 6 N m (the paper's magnitude; its GA used [0, 6], see circle_3p5_paper)."
  - "No slew limit: path error, unlike peak power, has a minimiser without one."
  - "RK4 step of the GA's and the shooting's rollouts: 0.05 s (one rollout for both searches of the spline; the CVODES replay of each result decides)."
  - "GA: one CMA-ES run (4,000 rollouts) from the spline fitted to the reference motion, with the sweep constraint as a penalty of 0.01 m per unit of normalised violation. Feasibility first, every searcher (the paper's GA operators, CMA-ES, either start) stays far off the circle; the weight is narrow (halved, seed 1 reaches 1.41 %; doubled, 131 %: benchmarks/results/spline_ceiling.json, rows ga_penalty_half and ga_penalty_double), and it is in the objective's units, so it is this file's, not a default (seeds 1-10: ga_seed_spread)."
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
# collocation: Radau degree 3 on N = 100 intervals (0.3 s each) of the implicit Kane dynamics;
# the initial guess follows the uniformly timed reference point along the circle. The pendulum's
# xi is kept within 1.3 rad of down (the solver's xi_guard: the model is singular at xi = +-90 deg).
# IPOPT's adaptive barrier with the LOQO oracle (mu_oracle: loqo): the objective (the RMS radial
# error) is zero on a whole family of motions (the speed along the circle is free), and with the
# default quality-function oracle IPOPT reached that floor within 25 iterations and then spent
# 150 more on step lengths of 1e-3 against the collocation defects (180 in all); LOQO's barrier
# update stops in about 50. benchmarks/collocation.py records the iterations.
collocation: {scheme: radau, degree: 3, intervals: 100, ipopt: {mu_oracle: loqo}}
paper: {max_path_error_pct: 3.14, figures: "Figs 13-15"}
# solver: ga -- the paper's three-piece spline per motor, genes [M0, t1, M1, t2, M2, Mf] with the
# knot times as fractions (0.5 s <= t1, t1 + 0.5 s <= t2 <= T - 0.5 s for every gene value) and the
# torque genes within the torque bounds; once around within sweep_tol = 0.05 rad; the paper's
# budget of 4,000 rollouts, here one CMA-ES run of 20 x 200 (not the paper's GA: see choices).
# CMA-ES (pymoo's CMAES over cma) from the spline fitted to the model's reference motion (the
# start shooting and collocation use; sigma 0.05 of the gene box), on the objective plus
# penalty_weight x the normalised constraint violation (0.01 m per unit). The paper's operators
# on this file (SBX + polynomial mutation from a uniform random population, feasibility first,
# 2 runs) are benchmarks/spline_ceiling.py's ga_paper_operators row; the paper-faithful problem
# is circle_3p5_paper. RK4 at 0.05 s, the shooting section's step, so that the two search the
# same family through the same rollout (benchmarks/ga.py's dt_study measures the step's error
# over candidates drawn across the gene box, against RK4 at 0.005 s; the CVODES replay decides).
# With polish: shooting, least squares from the GA's best stops when a step gains less than 1e-6
# relative (scipy's ftol = xtol = gtol; the shooting section keeps 1e-8): a polish refines a
# start, and at 1e-8 it crept on along the sweep constraint's edge past 5,000 evaluations.
ga: {profile: three_piece, knot_encoding: fractions, min_knot_gap: 0.5, sweep_tol: 0.05, dt: 0.05,
     algorithm: cmaes, sampling: reference, sigma: 0.05, constraint_handling: penalty, penalty_weight: 0.01,
     pop_size: 20, n_gen: 200, n_runs: 1, polish_options: {tol: 1.0e-6}}
# solver: shooting -- the GA's own family (the ga section's spline and knot gap), by penalised
# least squares (the RMS objective is a sum of squares; sphere_opt.nlp.least_squares) from the
# spline fitted to the model's reference motion (collocation's guess: on the full model the robot
# at rest) and 2 Latin-hypercube starts within 10 % of the gene box about it (starts over the
# whole +-6 N m box diverge within the 30 s or end infeasible; benchmarks/spline_ceiling.py's
# shooting_box row); RK4 at 0.05 s inside the NLP (the CVODES replay decides, and must agree:
# at 0.1 s the RK4 objective of one optimum was 4 % off its replay, beyond the 2 % accepted);
# at most 2,000 residual evaluations a start.
shooting: {dt: 0.05, max_iter: 2000, n_starts: 2, start_radius: 0.1}
