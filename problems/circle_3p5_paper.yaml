# Paper section 10, Example 1 (Figs 13-15), paper-faithful: circle_3p5 with the paper's torque
# bounds [0, 6] N m, knot-time genes in [0, 30] s and GA settings.
extends: circle_3p5.yaml
choices:
  - "Paper-faithful variant of circle_3p5: its choices hold, except what follows."
  - "Torque bounds 0 <= tau1, tau2 <= 6 N m (paper eqs 43-44), on the knot values (the GA genes) and, as a constraint, on the torque over the whole RK4 grid; the paper bounds only the knot values, and the spline's quartic middle piece can overshoot between knots."
  - "GA genes as in the paper: [M0, t1, M1, t2, M2, Mf] per motor with t1, t2 in [0, 30] s (eq 44). The spline needs 0 < t1 < t2 < T, so the knot times are repaired on decoding: sorted, then kept 0.5 s apart and 0.5 s from 0 and T."
  - "GA budget as in the paper: 4,000 rollouts (population 20, one run of 200 generations, as the paper's 100 x 2); the search is the base's (penalised CMA-ES from the reference fit), with every profile kept within [0, 6] between the knots (the paper names no operators; its GA from random genes stays infeasible)."
  - "Placement: the base's circle, centre (0, 3.5) m, travelled clockwise: the robot sets off along -x and turns right, the base's optimum mirrored in x (tau1 -> -tau1). The paper's bounds imply it: under 0 <= tau1, tau2 <= 6 the torques' signs let the robot set off only along -x or +y or between, and turn only clockwise (benchmarks/placements.py; docs/log.md). Of the paper's garbled printed centre '(-2, 2.5)' this keeps the side y > 0."
  - "Collocation first solves the same placement under the base's |tau| <= 6 (a warm-up stage, a continuation in the bounds): from the path guess alone IPOPT does not find it. No other placement of the circle is shown feasible under [0, 6] (docs/log.md)."
bounds:
  tau: [0.0, 6.0]
path:
  direction: cw
solver: ga
# solver: ga -- the paper's genes, bounds and 4,000 rollouts (one run of 20 x 200), RK4 at 0.02 s,
# searched as the base: penalised CMA-ES from the reference fit, each profile kept within [0, 6]
# on the whole horizon (keep_in_bounds: between the knots too). The paper's own GA from random
# genes ends outside its bounds (worst: tau) or at ~400 % (docs/log.md, 2026-12-21).
ga: {knot_encoding: sorted, knot_time_bounds: [0.0, 30.0], keep_in_bounds: true, pop_size: 20, n_gen: 200,
     n_runs: 1, dt: 0.02}
# collocation: a warm-up stage solves the same placement under the base's |tau| <= 6 first (a
# continuation in the bounds; from the path guess alone IPOPT wanders); the result is solved,
# replayed and judged under [0, 6]. The barrier oracle back to its default (LOQO suits the base).
collocation: {warm_up: [{tau_bounds: [-6.0, 6.0]}], ipopt: {mu_oracle: quality-function}}
