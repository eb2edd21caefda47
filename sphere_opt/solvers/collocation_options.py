"""The collocation solver's options (:class:`Options`, the problem file's ``collocation:``
section) and the IPOPT settings every collocation solve fixes (:data:`IPOPT_FIXED`)."""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import ConfigDict, Field, field_validator

from ..core.problem import Problem
from ..nlp.point_functions import signed_error
from .ipopt_interface import IpoptOptions
from .registry import BackOffOptions, Interval

# IPOPT options fixed for reproducible iteration counts: no time limits, a fixed linear solver
# and its pivoting/scaling, exact Hessians, and a fixed barrier strategy. MUMPS's pivot tolerance
# is raised from IPOPT's default 1e-6 to 1e-3 (pivoting for stability over sparsity): at 1e-6 the
# full-model NLPs with N = 200 crept for thousands of iterations with the inertia correction at
# 1e2-1e8 (an inaccurate factorisation miscounts the inertia); at 1e-3 the correction is not
# needed and the circles converge in 30-170 iterations in all (docs/log.md).
IPOPT_FIXED = {
    "linear_solver": "mumps",
    "mumps_pivtol": 1e-3,
    "mumps_pivtolmax": 0.1,
    "mumps_permuting_scaling": 7,
    "mumps_scaling": 77,
    "mumps_mem_percent": 1000,
    "hessian_approximation": "exact",
    "nlp_scaling_method": "gradient-based",
    "bound_push": 1e-2,
    "bound_frac": 1e-2,
    "print_level": 0,
    "sb": "yes",
}


# The default regulariser of a radial error to a sampled curve (polyline, spline, figure-eight, csv):
# that distance is piecewise smooth (a minimum over chords), and on a path followed to within
# micrometres IPOPT stalls on it; the regulariser picks the gentlest of the nearly equal motions.
# On the S-curve task 1e-4 and 1e-3 stall, 0.01 converges (docs/log.md); a circle's is smooth: 0.
RADIAL_TIE_BREAK = 0.01


class Options(BackOffOptions):
    """The collocation solver's options, the problem file's ``collocation:`` section: the mesh,
    the dynamics' form, how IPOPT's derivatives are built, IPOPT's settings, the guards, warm-up
    stages and the replay's tolerances. Each option is described in its field (``sphere-opt
    schema``, or the docs' problem-file reference)."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    scheme: Literal["radau", "legendre"] = Field("radau", description="collocation points: Radau IIA or Legendre")
    degree: Annotated[int, Field(ge=1, le=9, strict=True)] = Field(3, description="collocation degree d [-]")
    intervals: Annotated[int, Field(ge=2, le=5000, strict=True)] | None = Field(
        None,
        description="uniform mesh intervals N; null: from the horizon and the model's fastest mode, "
        "intervals_per_period per period of it over the horizon (a free one's starting value), at least "
        "min_intervals [-]",
    )
    intervals_per_period: Annotated[float, Field(gt=0)] = Field(
        2.0, description="intervals per period of the model's fastest mode when intervals is null [-]"
    )
    min_intervals: Annotated[int, Field(ge=2, le=5000, strict=True)] = Field(
        60, description="the fewest intervals when intervals is null [-]"
    )
    dynamics: Literal["auto", "implicit", "explicit"] = Field(
        "auto",
        description="implicit: collocate the model's implicit form (Kane's M(q) udot = f, no symbolic solve); "
        "explicit: the model's ode; auto: the model's dynamics_form, the faster measured form "
        "(implicit on the full model, explicit on planar ones)",
    )
    build: Literal["auto", "local", "codegen", "expand", "mx"] = Field(
        "auto",
        description="how IPOPT's derivatives are made: local (assembled from each interval's and point's "
        "own SX derivatives; the fastest build + solve from a cold cache), codegen (the same "
        "compiled with gcc and cached on disk: slow the first time, then the fastest), auto "
        "(codegen when its library is cached, else local, compiled in a background process "
        "once the NLP's solves have spent 0.5 s evaluating them, for later solves in this "
        "process or a new one; SPHERE_OPT_BACKGROUND_COMPILE=0 turns that off), expand (AD of "
        "the whole NLP in SX), mx (AD of the mapped MX graph)",
    )
    nlpsol: Literal["ipopt", "fatrop", "auto"] = Field(
        "ipopt",
        description="the NLP solver: ipopt (IPOPT + MUMPS), fatrop (an interior-point method with a Riccati "
        "recursion over the stages, on the stage-ordered NLP: nlp/stages.py; bad input where the NLP has "
        "no stage order), auto (on the planar models, where it was measured to reach IPOPT's optima, fatrop, "
        "or IPOPT on the same NLP where fatrop cannot take it or does not converge; elsewhere IPOPT; saying "
        "so). tol and max_iter apply to both",
    )
    tol: Annotated[float, Field(gt=0, lt=1)] = Field(1e-8, description="IPOPT tol [scaled NLP units]")
    acceptable_tol: Annotated[float, Field(gt=0, lt=1)] = Field(
        1e-6, description="IPOPT acceptable_tol [scaled NLP units]"
    )
    max_iter: Annotated[int, Field(ge=1, strict=True)] = Field(3000, description="IPOPT iteration limit [-]")
    mu_strategy: Literal["adaptive", "monotone"] = Field("adaptive", description="IPOPT barrier update strategy")
    ipopt: IpoptOptions = Field(
        {}, description="raw IPOPT options, added last (e.g. mu_init, print_level); checked with IPOPT when read"
    )
    scale_floor: Annotated[float, Field(gt=0)] = Field(1.0, description="smallest state scale [state units]")
    regularization: Annotated[float, Field(ge=0)] | None = Field(
        None,
        description="weight of the mean square of the scaled control (torque / bound, or rate / slew limit) "
        "added to the NLP objective, reported as stats.regularization_term; null: RADIAL_TIE_BREAK (0.01) "
        "when the objective weighs a radial error to a polyline, spline, figure-eight or csv path (a "
        "distance that is piecewise smooth, a minimum over chords, on which IPOPT stalls near the path), "
        "else 0 [objective units]",
    )
    xi_guard: Annotated[float, Field(gt=0, lt=1.5707963)] | None = Field(
        1.3,
        description="full model: keep |xi| <= xi_guard at every point [rad]; null: off. At xi = +-90 deg the "
        "pendulum lies along motor 1's axis and M(q) is singular: unguarded, IPOPT parks it there "
        "and spins lam, a motion no open-loop replay reproduces",
    )
    check_points: Annotated[int, Field(ge=0, le=20, strict=True)] = Field(
        0,
        description="points per interval between the collocation points where the path constraints (power, "
        "angles, path tolerance, peak epigraphs) are also enforced, on the collocation polynomial, "
        "so that a peak cannot bulge between them [-]",
    )
    replay_rtol: Annotated[float, Field(gt=0, lt=1)] = Field(
        1e-9, description="CVODES relative tolerance of the replay [-]"
    )
    replay_atol: Annotated[float, Field(gt=0, lt=1)] = Field(
        1e-11, description="CVODES absolute tolerance of the replay [state units]"
    )
    replay_method: Literal["auto", "bdf", "adams"] = Field(
        "auto",
        description="CVODES method of the replay: bdf, adams, or auto (the model's replay_method: adams on "
        "the planar models, as accurate there at half the cost; bdf on the full model)",
    )
    replay_boundary_tol: Annotated[float, Field(gt=0)] = Field(
        1e-3, description="largest replayed boundary-condition error accepted [each condition's unit]"
    )
    replay_objective_rtol: Annotated[float, Field(gt=0)] = Field(
        0.02,
        description="largest relative difference of the replayed objective from the NLP's: the replay "
        "agrees when |difference| <= replay_objective_atol + this x |objective| [-]",
    )
    replay_objective_atol: Annotated[float, Field(ge=0)] = Field(
        1e-3,
        description="absolute floor of that difference, so that an objective near zero is judged by it "
        "[the objective's unit]",
    )
    replay_path_tol: Annotated[float, Field(gt=0)] = Field(
        0.02, description="largest difference of the replayed max path error from the NLP's [m]"
    )
    output_dt: Annotated[float, Field(gt=0)] = Field(0.02, description="replay output step [s]")
    tau_bounds: Interval | None = Field(
        None,
        description="warm-up stages only: torque bounds (lo, hi) replacing the problem's [N m] (a continuation "
        "in the bounds, e.g. warm_up: [{tau_bounds: [-6, 6]}] before 0 <= tau <= 6); null: the "
        "problem's. The result is always solved, replayed and judged under the problem's bounds",
    )
    warm_up: tuple[dict[str, Any], ...] = Field(
        (),
        description="mesh sequencing: stages solved first, coarse to fine, each a set of changes to these "
        "options (e.g. {intervals: 50}); each warm-starts the next, the last this solve. A stage's "
        "result is not replayed; its status, iterations and times are in stats.warm_up",
    )
    refine: Annotated[int, Field(ge=0, le=4, strict=True)] = Field(
        2,
        description="mesh refinement: when IPOPT converges but the replay disagrees with the plan, solve again "
        "on twice the intervals, warm-started from the coarser solution, at most this many times "
        "[-] (0: off); each round is in stats.refinements",
    )

    stall_iterations: Annotated[int, Field(ge=1, strict=True)] | None = Field(
        200,
        description="stop IPOPT as stalled when its infeasibility (the largest constraint violation) is above "
        "stall_floor and its best since its highest has not fallen by stall_factor in this many iterations [-]; "
        "null: never. The message names the constraint groups still violated and what to try",
    )
    stall_factor: Annotated[float, Field(gt=1)] = Field(
        10.0, description="the factor the infeasibility must fall by in stall_iterations iterations [-]"
    )
    stall_floor: Annotated[float, Field(gt=0)] = Field(
        1e-6,
        description="an infeasibility at or below this never counts as a stall (the solve is then near "
        "feasible and converging on optimality) [the NLP's constraint units]",
    )

    @field_validator("warm_up")
    @classmethod
    def _stages_are_options(cls, stages):
        for k, stage in enumerate(stages):
            if "warm_up" in stage:
                raise ValueError(f"warm_up stage {k + 1} cannot have warm_up stages of its own")
            Options(**stage)  # same names, types and ranges as the options themselves
        return stages

    def stage(self, k: int) -> Options:
        """The options of warm-up stage ``k``: these options with the stage's changes."""
        return Options(**{**self.model_dump(exclude={"warm_up"}), **self.warm_up[k]})

    def resolved(self, problem: Problem) -> Options:
        """These options with ``intervals`` and ``regularization`` set for ``problem``: their own,
        or (null) ``intervals_per_period`` per period of the model's fastest mode
        (:attr:`Model.fastest_mode_hz`) over the horizon's final time (a free horizon's starting
        value), at least ``min_intervals``; and :data:`RADIAL_TIE_BREAK` for an objective weighing
        a radial error to a sampled curve, else 0."""
        update: dict[str, Any] = {}
        if self.intervals is None:
            periods = problem.horizon.T * problem.model.fastest_mode_hz
            update["intervals"] = min(5000, max(self.min_intervals, math.ceil(self.intervals_per_period * periods)))
        if self.regularization is None:
            chords = problem.path is not None and problem.path.error == "radial" and not signed_error(problem.path)
            weighed = problem.objective.terms().get("path_error", 0.0) > 0
            update["regularization"] = RADIAL_TIE_BREAK if chords and weighed else 0.0
        return self.model_copy(update=update) if update else self

    @property
    def weight(self) -> float:
        """The regulariser's weight of options already :meth:`resolved`."""
        if self.regularization is None:
            raise ValueError("collocation: the options are not resolved (regularization is null)")
        return self.regularization

    @property
    def N(self) -> int:
        """The intervals of options already :meth:`resolved`."""
        if self.intervals is None:
            raise ValueError("collocation: the options are not resolved (intervals is null)")
        return self.intervals

    def refined(self) -> Options:
        """These options on twice the intervals, without warm-up stages (a refinement round)."""
        return Options(**{**self.model_dump(exclude={"warm_up"}), "intervals": min(5000, 2 * self.N)})

    def ipopt_options(self) -> dict:
        return {
            **IPOPT_FIXED,
            "tol": self.tol,
            "acceptable_tol": self.acceptable_tol,
            "max_iter": self.max_iter,
            "mu_strategy": self.mu_strategy,
            **self.ipopt,
        }

    def replay_cvodes_method(self, problem: Problem) -> str:
        """The replay's CVODES method (``replay_method``, ``auto`` resolved by the model)."""
        return problem.model.replay_method if self.replay_method == "auto" else self.replay_method

    def dynamics_form(self, problem: Problem) -> str:
        if self.dynamics != "auto":
            return self.dynamics
        return problem.model.dynamics_form
