"""Studies over solvers: compare, Pareto fronts, the MuJoCo cross-check."""
