"""The structure of a collocation NLP: everything that decides its shape, nothing numeric.

Two problems with equal :class:`Structure` share one built NLP (see ``solvers.collocation``);
their numbers (horizon, bounds, caps, boundary values, tolerance, join time, weights, initial
state, scales) enter only as variable bounds, constraint bounds and parameters.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..core import objectives
from ..core.constraints import Constraint, path_constraints, problem_constraints, sweeps
from ..core.problem import Objective, Problem
from .points import depends_on_control


@dataclass(frozen=True)
class Structure:
    model: str
    params: tuple[tuple[str, float], ...]
    scheme: str
    degree: int
    N: int
    dynamics: str  # "implicit" or "explicit"
    extra_points: int  # check points per interval
    build: str  # how the derivatives are made (transcription.collocation.BUILDS)
    free_T: bool
    continuous: bool  # torque carried as a state, its rate the control (slew limit)
    angle_names: tuple[str, ...]
    path_constraints: tuple[Constraint, ...]  # their shapes (no numbers), in row order
    bc0: tuple[str, ...]  # initial conditions that depend on the torque (constraint rows)
    bcT: tuple[str, ...]
    path: object | None  # the Path object (geometry is structural)
    path_error: str | None
    sweep: bool
    terms: tuple[str, ...]  # active objective terms, in registry order (``sphere_opt.core.objectives``)
    objective: Objective  # the terms' options (weights zeroed: they are parameters)
    ipopt: tuple[tuple[str, object], ...]


def effective_angles(problem: Problem, xi_guard: float | None) -> dict[str, tuple[float, float]]:
    """The problem's angle bounds, plus |angle| <= xi_guard on the model's ``guard_angle`` (xi
    on the full model: the transcription's guard against its singularity at xi = +-90 deg; see
    ``solvers.collocation``)."""
    out = dict(problem.bounds.angles)
    g = problem.model.guard_angle
    if xi_guard is not None and g is not None:
        lo, hi = out.get(g, (-np.inf, np.inf))
        out[g] = (max(lo, -xi_guard), min(hi, xi_guard))
    return out


def structure_of(problem: Problem, scheme: str, degree: int, N: int, dynamics: str, build: str,
                 ipopt: dict, xi_guard: float | None = None, extra_points: int = 0) -> Structure:
    """The structure of ``problem`` under the given transcription settings."""
    m, b, spec = problem.model, problem.bounds, problem.path
    active = problem.objective.terms()
    terms = tuple(t.name for t in objectives.TERMS if t.name in active)
    needs = [t for t in terms if objectives.get(t).needs_path]
    if needs and spec is None:
        raise ValueError(f"problem {problem.name!r}: a {needs[0]} objective needs a path")
    angles = effective_angles(problem, xi_guard)
    shapes = tuple(c.shape() for c in path_constraints(problem_constraints(problem, angles)))
    return Structure(
        model=m.name, params=tuple(sorted(m.params.as_dict().items())), scheme=scheme, degree=degree, N=N,
        dynamics=dynamics, extra_points=extra_points, build=build, free_T=problem.horizon.free, continuous=b.tau_rate is not None,
        angle_names=tuple(sorted(angles)), path_constraints=shapes,
        bc0=tuple(n for n in problem.initial if depends_on_control(m, n)),
        bcT=tuple(problem.terminal_conditions()),
        path=None if spec is None else spec.path, path_error=None if spec is None else spec.error,
        sweep=sweeps(problem), terms=terms,
        objective=dataclasses.replace(problem.objective, **{t.name: 0.0 for t in objectives.TERMS}),
        ipopt=tuple(sorted(ipopt.items())),
    )
