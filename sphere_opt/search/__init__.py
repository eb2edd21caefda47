"""The genetic-algorithm machinery behind ``solver: ga`` (:mod:`sphere_opt.solvers.ga`).

* :mod:`.encoding`: gene vector <-> torque-profile parameters (and T).
* :mod:`.fitness`: a whole population's objectives and constraints from one batched rollout.
* :mod:`.runner`: pymoo GA / NSGA-II runs with history, progress and clean interrupts.
* :mod:`.two_stage`: the paper's section 11, path error first, then NSGA-II on peak powers.
* :mod:`.sampling`: the initial population (random, LHS, or about the reference fit);
  :mod:`.scalar`: feasibility-first or penalty scalar (CMA-ES, penalised GA).
* :mod:`.cmaes`: CMA-ES (pymoo over ``cma``); :mod:`.repair`: terminal repair; :mod:`.finish`: the
  result. (The GA polished by shooting, the memetic GA, is :mod:`sphere_opt.solvers.polish`.)
"""
