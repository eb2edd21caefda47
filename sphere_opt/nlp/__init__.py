"""NLP transcriptions of a Problem, side by side, and what IPOPT needs around them.

Direct collocation (used by ``solvers.collocation``), one concept per module: ``scheme``
(collocation coefficients), ``layout`` (grid and point order), ``structure`` (what decides the
NLP's shape, the cache key), ``points`` (per-point functions), ``terms`` and ``local`` (the NLP as
a sum of local terms and their derivatives), ``collocation`` (the NLP), ``bounds`` (bounds of one
solve), ``scaling``, ``start`` (where IPOPT starts: a guess on the
grid, or an earlier result's primal-dual point), ``solution`` (unscaling, trajectories, replay),
``diagnostics`` (worst-violated constraints by name), ``feasibility`` (which constraint groups
make it infeasible).

Shooting over the GA's torque family (used by ``solvers.shooting``): ``shooting`` (single or
multiple shooting, RK4 or CVODES) and ``least_squares`` (penalised Gauss-Newton for
sum-of-squares objectives).

``iterations``: the one IPOPT iteration callback (user callback, live count, interrupts).
"""
