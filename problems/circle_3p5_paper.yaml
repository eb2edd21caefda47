# Paper section 10, Example 1 (Figs 13-15), paper-faithful: circle_3p5 with the paper's torque
# bounds [0, 6] N m, knot-time genes in [0, 30] s and GA settings.
extends: circle_3p5.yaml
choices:
  - "Paper-faithful variant of circle_3p5: its choices hold, except what follows."
  - "Torque bounds 0 <= tau1, tau2 <= 6 N m (paper eqs 43-44), on the knot values (the GA genes) and, as a constraint, on the torque over the whole RK4 grid; the paper bounds only the knot values, and the spline's quartic middle piece can overshoot between knots."
  - "GA genes as in the paper: [M0, t1, M1, t2, M2, Mf] per motor with t1, t2 in [0, 30] s (eq 44). The spline needs 0 < t1 < t2 < T, so the knot times are repaired on decoding: sorted, then kept 0.5 s apart and 0.5 s from 0 and T."
  - "GA budget as in the paper: population 20, 100 generations, best of 2 runs; SBX crossover and polynomial mutation (pymoo's defaults: the paper names no operators)."
  - "Placement: the base's circle, centre (0, 3.5) m, travelled clockwise: the robot sets off along -x and turns right. The paper's bounds imply it: under 0 <= tau1, tau2 <= 6 the torques' signs fix where the robot can go. From rest, constant torques (CVODES, 10 s; benchmarks/placements.py, torque_signs in benchmarks/results/placements.json) take it along -x (tau1 = 0.5 N m), along +y (tau2 = 0.5 N m), and with both into x < 0, y > 0, turning right (tau = (0.5, 0.2) and (0.5, 0.5) N m): so it sets off along -x or +y or between, and turns clockwise, as Example 2's circles do (feasible clockwise only, same file). This is the base's optimum mirrored in x (x -> -x, tau1 -> -tau1): its tau1, about -3 N m for 5 s and then near 0, becomes about +3 and then near 0. The paper's figures are not available here; its printed centre '(-2, 2.5)' is garbled, and of it this placement keeps the side y > 0."
  - "Proof that this placement is feasible: collocation under 0 <= tau <= 6 with this file's options, replayed (benchmarks/placements.py --fine-only, record 'centre +y cw' in benchmarks/results/placements.json): IPOPT converges and the CVODES replay agrees (status success), the replayed torques within [0, 6], the largest radial error 0.77 mm (0.022 % of the radius) once around. The file's collocation section adds one warm-up stage, the same placement solved under the base's |tau| <= 6 (a continuation in the bounds): from the path guess alone IPOPT did not find it (placements.json at commit f72ebea: a coarse N = 40 solve from the path guess, restoration failed after 826 iterations). No other placement is shown feasible (same file, iterations capped at 800): centre (0, -3.5) either way, (-3.5, 0) clockwise and the printed centre's ray counter-clockwise stop at the cap; (-3.5, 0) and (0, 3.5) counter-clockwise and the printed centre's ray clockwise converge to bang-bang torques with the pendulum on the 1.3 rad xi guard, and their replays disagree; (3.5, 0) clockwise converges and its replay fails (CVODES, t = 2.2 s); (3.5, 0) counter-clockwise was tried only from a coarse N = 40 solve (iteration limit)."
bounds:
  tau: [0.0, 6.0]
path:
  direction: cw
solver: ga
# solver: ga -- the paper's genes and bounds: torque knots in [0, 6] N m, t1, t2 in [0, 30] s (repaired).
# The paper's GA, not the base's CMA-ES: every base GA setting that departs from the paper is set
# back here (the RK4 step too: 0.02 s, the GA's default, as this file had before the base changed).
ga: {knot_encoding: sorted, knot_time_bounds: [0.0, 30.0], algorithm: ga, sampling: random,
     constraint_handling: feasibility_first, sigma: 0.25, pop_size: 20, n_gen: 100, n_runs: 2, dt: 0.02}
# collocation: the base's mesh; a warm-up stage solves the same placement under the base's bounds
# |tau| <= 6 first and warm-starts the solve under [0, 6] (a continuation in the bounds; from the
# path guess alone IPOPT wanders). The result is solved, replayed and judged under [0, 6].
# IPOPT's barrier oracle back to its default (the base's LOQO was chosen for the base's flat optimum).
collocation: {warm_up: [{tau_bounds: [-6.0, 6.0]}], ipopt: {mu_oracle: quality-function}}
