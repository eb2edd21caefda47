# Paper section 11, Table 4, paper-faithful: circle_4p5_power with the paper's torque bounds
# [0, 6] N m, knot-time genes in [0, 30] s and GA settings.
extends: circle_4p5_power.yaml
choices:
  - "Paper-faithful variant of circle_4p5_power: its choices hold, except what follows."
  - "Torque bounds 0 <= tau1, tau2 <= 6 N m (paper eqs 43-44), on the knot values (the GA genes) and, as a constraint, on the torque over the whole RK4 grid; the paper bounds only the knot values, and the spline's quartic middle piece can overshoot between knots."
  - "GA genes as in the paper: [M0, t1, M1, t2, M2, Mf] per motor with t1, t2 and the torque knots in the paper's ranges [0, 30] s and [0, 6] N m (eq 44). The spline needs 0 < t1 < t2 < T, so the knot times are repaired on decoding: sorted, then kept 0.5 s apart and 0.5 s from 0 and T."
  - "GA budget as in the paper: 4,000 rollouts in all (population 20; 100 generations per stage, one run, as the paper's 100 x 2); stage 1 searched as the base (CMA-ES from the reference fit, every profile kept within [0, 6] between the knots: the paper names no operators), stage 2 NSGA-II with SBX and polynomial mutation."
  - "Direction: clockwise (the base goes counter-clockwise). The paper gives the centre (2, -2) but not the direction; under 0 <= tau <= 6 collocation finds a motion clockwise, and IPOPT reports the problem infeasible counter-clockwise (benchmarks/placements.py; docs/log.md)."
bounds:
  tau: [0.0, 6.0]
path:
  direction: cw
solver: ga
# solver: ga -- two stages and 4,000 rollouts as in circle_4p5_power, with the paper's genes and
# bounds (torque knots in [0, 6] N m, knot times in [0, 30] s, sorted on decoding).
ga: {knot_encoding: sorted, knot_time_bounds: [0.0, 30.0], min_knot_gap: 0.5, tau_bounds: null}
