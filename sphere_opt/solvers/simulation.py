"""The `simulate` solver: prescribed torques, integrated forward (CVODES or RK4)."""

from __future__ import annotations

import time
from typing import Annotated, Literal

from pydantic import ConfigDict, Field

from ..core.problem import Problem
from ..core.result import Result
from ..core.stats import Stats, Status
from ..dynamics.simulate import RK4Rollout, simulate_cvodes
from .registry import Cost, SolverOptions, final_time_bound, values_per_sample

NAME = "simulate"
SECTION = "integrator"
WARM_START = False  # prescribed torques: nothing to warm-start


def applies(problem: Problem) -> bool:
    """Problems with prescribed torques."""
    return problem.law is not None


class Options(SolverOptions):
    """The simulation's options, the problem file's ``integrator:`` section; each is described in
    its field."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    method: Literal["cvodes", "rk4"] = Field(
        "cvodes", description="integrator: CVODES (adaptive BDF/Adams) or fixed-step RK4"
    )
    rtol: Annotated[float, Field(gt=0, lt=1)] = Field(1e-8, description="CVODES relative tolerance [-]")
    atol: Annotated[float, Field(gt=0, lt=1)] = Field(1e-10, description="CVODES absolute tolerance [state units]")
    dt: Annotated[float, Field(gt=0)] = Field(0.02, description="RK4 step [s]")
    compiled: bool = Field(True, description="RK4: compile the rollout with the system C compiler")
    output_dt: Annotated[float, Field(gt=0)] = Field(
        0.02, description="output sampling step [s] (default: the file's output_dt)"
    )


def costs(problem: Problem, options: Options) -> list[Cost]:
    """RK4's grid, held whole (CVODES holds only the output grid)."""
    if options.method != "rk4":
        return []
    steps, per = final_time_bound(problem) / options.dt, values_per_sample(problem.model)
    what = f"{steps:.3g} RK4 steps (dt = {options.dt:g} s) x {per} values"
    return [Cost(what, values=steps * per), Cost(f"{steps:.3g} RK4 steps", steps=steps)]


def solve(problem: Problem, options: Options, guess=None, progress: bool = False) -> Result:
    """Integrate the problem's prescribed torques over [0, T]."""
    if problem.law is None:
        raise ValueError(f"problem {problem.name!r} prescribes no torques: it cannot be simulated")
    T = problem.horizon.T
    t0 = time.perf_counter()
    if options.method == "cvodes":
        traj = simulate_cvodes(
            problem.model, problem.law, problem.law_params, T, problem.x0, options.output_dt, options.rtol, options.atol
        )
    else:
        ro = RK4Rollout(problem.model, problem.law, max(1, round(T / options.dt)), compiled=options.compiled)
        traj = ro(problem.x0, problem.law_params, T)
    wall = time.perf_counter() - t0
    ok = traj.finite
    return Result(
        problem=problem,
        solver="simulate",
        message="integrated to the final time" if ok else "the state became non-finite",
        status=Status.SUCCESS if ok else Status.DIVERGED,
        trajectory=traj,
        control_params=problem.law_params,
        stats=Stats(wall_time_s=wall, solve_time_s=wall, solver={"n_samples": int(traj.t.size)}),
        settings=options.model_dump(),
    )
