"""NLP transcriptions of a Problem, side by side, and what IPOPT needs around them.

Direct collocation (used by ``solvers.collocation``), around one immutable NLP value:
``structure`` (the :class:`~.structure.Structure`: everything that decides the NLP's shape, the
cache key, with its scheme's coefficients, time grid and variable order), ``terms`` (the NLP's
local terms and constraint blocks, made from the structure alone), ``assembly`` (an NLP as a sum
of local terms, its derivatives assembled from theirs), ``collocation`` (the
:class:`~.collocation.Transcription`: the NLP, its bounds, parameters and violated rows; and
:class:`~.collocation.IpoptSolver`, IPOPT on it) and ``scaled`` (between the problem's units and
the NLP's: the scales, where IPOPT starts, the unscaled solution and its CVODES replay).
``feasibility``: which constraint groups make a collocation NLP infeasible.

Shooting over the GA's torque family (used by ``solvers.shooting``): ``shooting`` (single or
multiple shooting, RK4 or CVODES) and ``least_squares`` (penalised Gauss-Newton for
sum-of-squares objectives).

Shared: ``point_functions`` (the per-point CasADi functions both NLPs constrain and integrate)
and ``iterations`` (the one IPOPT iteration callback: user callback, live count, interrupts).
"""
