"""The collocation solver's options (:class:`Options`, the problem file's ``collocation:``
section) and the IPOPT settings every collocation solve fixes (:data:`IPOPT_FIXED`)."""
from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import ConfigDict, Field, field_validator

from ..core.problem import Problem
from .ipopt_interface import IpoptOptions
from .registry import SolverOptions

# IPOPT options fixed for reproducible iteration counts: no time limits, a fixed linear solver
# and its pivoting/scaling, exact Hessians, and a fixed barrier strategy. MUMPS's pivot tolerance
# is raised from IPOPT's default 1e-6 to 1e-3 (pivoting for stability over sparsity): at 1e-6 the
# full-model NLPs with N = 200 crept for thousands of iterations with the inertia correction at
# 1e2-1e8 (an inaccurate factorisation miscounts the inertia); at 1e-3 the correction is not
# needed and the circles converge in 30-170 iterations in all (README, "Full-model solve times").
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


class Options(SolverOptions):
    """Collocation settings.

    scheme, degree, intervals: Legendre or Radau points of degree d on N uniform intervals.
    dynamics: ``implicit`` collocates ``model.implicit`` (Kane's M(q) udot = f), ``explicit``
    the explicit ``model.ode``; ``auto`` takes the model's ``dynamics_form``, the faster measured
    form (implicit on the full model, explicit on the planar ones; see the README). build: how IPOPT's derivatives are made
    (``transcription.collocation.BUILDS``): ``local`` assembles them from each interval's and
    point's own SX derivatives (measured fastest build + solve from a cold cache), ``codegen``
    compiles those to C (gcc, cached on disk: slow the first time, then the fastest), ``auto``
    (the default) takes ``codegen`` when its library is already cached and ``local`` otherwise,
    and then, once the solves of the NLP have spent 0.5 s evaluating the local derivatives (one
    solve of a full-model circle, tens of planar re-solves), compiles them in a background
    process, which later solves, in this process or a new one, load
    (``dynamics.background``; ``SPHERE_OPT_BACKGROUND_COMPILE=0`` turns that off), ``expand`` differentiates the whole NLP expanded to SX, ``mx`` the mapped MX graph (measured
    in ``benchmarks/nlp_builds.py``).
    tol, acceptable_tol, max_iter, mu_strategy, ipopt: IPOPT settings (``ipopt`` adds raw
    options). scale_floor: smallest state scale. regularization: weight of the mean square of
    the scaled control (torque / bound, or rate / slew limit) added to the NLP objective, and
    reported apart from it (``stats.regularization_term``). xi_guard: on the full model, keep
    |xi| <= xi_guard [rad] at every point (None: off). At xi = +-90 deg the point-mass pendulum
    lies along motor 1's axis, lam has no inertia and M(q) is singular; unguarded, IPOPT parks
    the pendulum there and spins lam at tens of rad/s, a motion no open-loop replay reproduces.
    check_points: path constraints (power, angles, path tolerance, peak epigraphs) are also
    enforced at this many points per interval between the collocation points, on the
    collocation polynomial, so that a peak cannot bulge between them.
    warm_up: stages solved first, coarse to fine, each a set of these options that differ (for
    example ``{intervals: 50}``); each stage starts from the previous one's NLP motion and the
    last warm-starts this solve (mesh sequencing). A stage's result is not replayed or checked;
    its status, iterations and times are kept in ``stats.warm_up``.
    tau_bounds: torque bounds (lo, hi) [N m] in place of the problem's, for a warm-up stage only:
    a continuation in the bounds (e.g. ``warm_up: [{tau_bounds: [-6, 6]}]`` before the paper's
    0 <= tau <= 6, a start IPOPT need not find from the path guess); the result is always solved,
    replayed and judged under the problem's own bounds.
    replay_method: the replay's CVODES method, ``bdf`` or ``adams``; ``auto`` (the default) takes the
    model's ``replay_method`` (Adams on the planar models, where it is as accurate at the same
    tolerances and half the cost; BDF on the full model). replay_*: CVODES tolerances of the replay and
    the agreement tolerances (:mod:`sphere_opt.solvers.collocation`): replay_boundary_tol and replay_path_tol [m] are
    absolute, the objective's is replay_objective_atol + replay_objective_rtol * |objective|. output_dt: replay output step [s].
    """

    model_config = ConfigDict(extra="forbid", frozen=True)
    scheme: Literal["radau", "legendre"] = Field("radau", description="collocation points: Radau IIA or Legendre")
    degree: Annotated[int, Field(ge=1, le=9, strict=True)] = Field(3, description="collocation degree d [-]")
    intervals: Annotated[int, Field(ge=2, le=5000, strict=True)] = Field(60, description="uniform mesh intervals "
                                                                                         "N [-]")
    dynamics: Literal["auto", "implicit", "explicit"] = Field(
        "auto", description="implicit: Kane's M(q) udot = f; explicit: the model's ode; auto: the model's "
                            "dynamics_form, implicit on the full model, explicit on planar ones")
    build: Literal["auto", "local", "codegen", "expand", "mx"] = Field(
        "auto", description="how IPOPT's derivatives are made: local (assembled from each interval's and point's "
                            "own), codegen (the same compiled with gcc, cached on disk), auto (codegen when cached, "
                            "else local, compiled in the background once its solves have spent 0.5 s "
                            "evaluating them), expand (AD of the whole NLP in SX), mx (AD of the MX graph)")
    tol: Annotated[float, Field(gt=0, lt=1)] = Field(1e-8, description="IPOPT tol [scaled NLP units]")
    acceptable_tol: Annotated[float, Field(gt=0, lt=1)] = Field(1e-6, description="IPOPT acceptable_tol [scaled NLP "
                                                                                  "units]")
    max_iter: Annotated[int, Field(ge=1, strict=True)] = Field(3000, description="IPOPT iteration limit [-]")
    mu_strategy: Literal["adaptive", "monotone"] = Field("adaptive", description="IPOPT barrier update strategy")
    ipopt: IpoptOptions = Field({}, description="raw IPOPT options, added last (e.g. mu_init, print_level); "
                                                "checked with IPOPT when read")
    scale_floor: Annotated[float, Field(gt=0)] = Field(1.0, description="smallest state scale [state units]")
    regularization: Annotated[float, Field(ge=0)] = Field(
        0.0, description="weight of the mean square of the scaled control (torque / bound, or rate / slew limit) "
                         "added to the NLP objective [objective units]; reported as stats.regularization_term")
    xi_guard: Annotated[float, Field(gt=0, lt=1.5707963)] | None = Field(
        1.3, description="full model: keep |xi| <= xi_guard at every point [rad] (M(q) is singular at 90 deg); "
                         "null: off")
    check_points: Annotated[int, Field(ge=0, le=20, strict=True)] = Field(
        0, description="points per interval between the collocation points where path constraints are also "
                       "enforced [-]")
    replay_rtol: Annotated[float, Field(gt=0, lt=1)] = Field(1e-9, description="CVODES relative tolerance of the "
                                                                               "replay [-]")
    replay_atol: Annotated[float, Field(gt=0, lt=1)] = Field(1e-11, description="CVODES absolute tolerance of the "
                                                                                "replay [state units]")
    replay_method: Literal["auto", "bdf", "adams"] = Field(
        "auto", description="CVODES method of the replay: bdf, adams, or auto (the model's replay_method: adams on "
                            "the planar models, bdf on the full model)")
    replay_boundary_tol: Annotated[float, Field(gt=0)] = Field(
        1e-3, description="largest replayed boundary-condition error accepted [each condition's unit]")
    replay_objective_rtol: Annotated[float, Field(gt=0)] = Field(
        0.02, description="largest relative difference of the replayed objective from the NLP's [-]")
    replay_objective_atol: Annotated[float, Field(ge=0)] = Field(
        1e-3, description="absolute floor of that difference, so that an objective near zero is judged by it "
                          "[the objective's unit]")
    replay_path_tol: Annotated[float, Field(gt=0)] = Field(
        0.02, description="largest difference of the replayed max path error from the NLP's [m]")
    output_dt: Annotated[float, Field(gt=0)] = Field(0.02, description="replay output step [s]")
    tau_bounds: tuple[float, float] | None = Field(
        None, description="warm-up stages only: torque bounds (lo, hi) replacing the problem's [N m] (a continuation "
                          "in the bounds); null: the problem's")
    warm_up: tuple[dict[str, Any], ...] = Field(
        (), description="mesh sequencing: stages solved first, coarse to fine, each a set of changes to these "
                        "options (e.g. {intervals: 50}); each warm-starts the next")

    @field_validator("tau_bounds")
    @classmethod
    def _ordered(cls, b):
        if b is not None and not b[0] < b[1]:
            raise ValueError(f"tau_bounds must be (lo, hi) with lo < hi, got {list(b)}")
        return b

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

    def ipopt_options(self) -> dict:
        return {**IPOPT_FIXED, "tol": self.tol, "acceptable_tol": self.acceptable_tol,
                "max_iter": self.max_iter, "mu_strategy": self.mu_strategy, **self.ipopt}

    def replay_scheme(self, problem: Problem) -> str:
        """The replay's CVODES method (``replay_method``, ``auto`` resolved by the model)."""
        return problem.model.replay_method if self.replay_method == "auto" else self.replay_method

    def dynamics_form(self, problem: Problem) -> str:
        if self.dynamics != "auto":
            return self.dynamics
        return problem.model.dynamics_form
